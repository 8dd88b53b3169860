//! Who may use each stored terrain: the API keys that uploaded it.
//!
//! Terrains are stored once by content (`terrains.rs`), but access is per key: a key
//! sees, uses and deletes only terrains it uploaded itself, and every other id is a
//! 404 to it, the same answer as for an id that does not exist, so ids leak nothing.
//! Uploading content another key already stored grants the uploader access (it
//! holds the content anyway) and answers 201 as for any first upload by that key.
//! A delete revokes the caller's access; the data goes when no key is left.
//!
//! With a data directory the owners of `<id>` are kept in `<id>.owners` (a JSON
//! array, written through a temporary file and a rename) so access survives
//! restarts. A terrain stored before owners were recorded belongs to the anonymous
//! owner, i.e. to an open server.

use super::owner::ANONYMOUS;
use parking_lot::Mutex;
use std::collections::{BTreeSet, HashMap};
use std::io::Write;
use std::path::PathBuf;

/// What a revocation left behind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Revoked {
    /// The key did not own the terrain.
    NotOwner,
    /// Other keys still own it.
    Shared,
    /// That was the last owner: the terrain itself may go.
    Last,
}

#[derive(Debug, Default)]
pub struct TerrainOwners {
    dir: Option<PathBuf>,
    /// Owners by terrain id, for the ids looked at since start (loaded lazily).
    map: Mutex<HashMap<String, BTreeSet<String>>>,
}

impl TerrainOwners {
    pub fn new(dir: Option<PathBuf>) -> Self {
        Self {
            dir,
            map: Mutex::new(HashMap::new()),
        }
    }

    fn path(&self, id: &str) -> Option<PathBuf> {
        self.dir.as_ref().map(|d| d.join(format!("{id}.owners")))
    }

    /// The owners on record; a terrain file without an owners file predates them and
    /// belongs to the anonymous owner.
    fn load(&self, id: &str) -> BTreeSet<String> {
        let Some(path) = self.path(id) else {
            return BTreeSet::new();
        };
        match std::fs::read(&path) {
            Ok(bytes) => serde_json::from_slice(&bytes).unwrap_or_default(),
            Err(_) if path.with_extension("json").is_file() => {
                BTreeSet::from([ANONYMOUS.to_string()])
            }
            Err(_) => BTreeSet::new(),
        }
    }

    fn save(&self, id: &str, owners: &BTreeSet<String>) -> std::io::Result<()> {
        let Some(path) = self.path(id) else {
            return Ok(());
        };
        if owners.is_empty() {
            return match std::fs::remove_file(&path) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(e),
                _ => Ok(()),
            };
        }
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir)?;
        }
        let tmp = path.with_extension(format!("owners-tmp-{}", std::process::id()));
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(&serde_json::to_vec(owners).expect("names serialize"))?;
        f.sync_all()?;
        std::fs::rename(&tmp, &path)
    }

    /// Runs `f` on the owners of `id` under the lock, loading them on first use
    /// (`fresh`: the terrain was stored just now, so there is nothing to load).
    fn with<T>(&self, id: &str, fresh: bool, f: impl FnOnce(&mut BTreeSet<String>) -> T) -> T {
        let mut map = self.map.lock();
        let owners = map.entry(id.to_string()).or_insert_with(|| {
            if fresh {
                BTreeSet::new()
            } else {
                self.load(id)
            }
        });
        f(owners)
    }

    /// Replaces the owners with `next`, on disk first: an access a crash would
    /// forget is never handed out, and a revoked one never comes back.
    fn update(
        &self,
        id: &str,
        owners: &mut BTreeSet<String>,
        next: BTreeSet<String>,
    ) -> std::io::Result<()> {
        self.save(id, &next)?;
        *owners = next;
        Ok(())
    }

    /// Gives `owner` access; `true` when it did not have it before.
    ///
    /// `fresh`: the terrain was stored just now, so it has no earlier owners to load
    /// (its files would otherwise look like a terrain from before owners existed).
    pub fn grant(&self, id: &str, owner: &str, fresh: bool) -> std::io::Result<bool> {
        self.with(id, fresh, |owners| {
            if owners.contains(owner) {
                return Ok(false);
            }
            let mut next = owners.clone();
            next.insert(owner.to_string());
            self.update(id, owners, next).map(|()| true)
        })
    }

    pub fn owns(&self, id: &str, owner: &str) -> bool {
        self.with(id, false, |o| o.contains(owner))
    }

    /// Takes `owner`'s access away.
    pub fn revoke(&self, id: &str, owner: &str) -> std::io::Result<Revoked> {
        self.with(id, false, |owners| {
            if !owners.contains(owner) {
                return Ok(Revoked::NotOwner);
            }
            let mut next = owners.clone();
            next.remove(owner);
            let last = next.is_empty();
            self.update(id, owners, next)?;
            Ok(if last { Revoked::Last } else { Revoked::Shared })
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn access_is_per_owner_persists_and_ends_with_the_last() {
        let dir = std::env::temp_dir().join(format!("rp-owners-{}", uuid::Uuid::new_v4()));
        let o = TerrainOwners::new(Some(dir.clone()));
        assert!(o.grant("t-1", "alice", true).unwrap());
        assert!(!o.grant("t-1", "alice", false).unwrap());
        assert!(o.grant("t-1", "bob", false).unwrap());
        assert!(o.owns("t-1", "alice") && o.owns("t-1", "bob"));
        assert!(!o.owns("t-1", "carol"));
        assert!(!o.owns("t-2", "alice"));
        // A fresh instance (a restart) reads the same owners back.
        let again = TerrainOwners::new(Some(dir.clone()));
        assert!(again.owns("t-1", "bob") && !again.owns("t-1", "carol"));
        assert_eq!(again.revoke("t-1", "carol").unwrap(), Revoked::NotOwner);
        assert_eq!(again.revoke("t-1", "alice").unwrap(), Revoked::Shared);
        assert_eq!(again.revoke("t-1", "bob").unwrap(), Revoked::Last);
        assert!(!dir.join("t-1.owners").exists());
        // A terrain stored before owners existed belongs to the anonymous owner.
        std::fs::write(dir.join("t-3.json"), b"{}").unwrap();
        assert!(again.owns("t-3", ANONYMOUS));
        assert!(!again.owns("t-3", "alice"));
        let _ = std::fs::remove_dir_all(dir);
    }
}
