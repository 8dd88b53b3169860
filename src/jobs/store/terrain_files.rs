//! The terrain store under a data dir, one process: the layout every release so
//! far has written, so existing data dirs keep working.
//!
//! - `<terrains>/<id>.f64` (the heights, f64 little-endian) and `<id>.json` (the
//!   header, which marks a terrain as present); the grid is persisted rather
//!   than the upload, so the stored file is in one format whatever was uploaded.
//! - `<terrains>/<id>.owners`: a JSON array of the keys that may use it. A
//!   terrain without one predates owners and belongs to the anonymous owner,
//!   i.e. to an open server.
//! - `<layers>/<id>/<owner hex>/<name>.f32` beside a `<name>.json` description.
//!
//! Every file is written through a temporary file and a rename, so a crash leaves
//! the old content or the new, never half of it. Owners are cached in memory
//! after their first read, under one lock that also orders grants and
//! revocations.

use super::terrain_rows::{
    GridHeader, Put, Revoked, TerrainResult, TerrainStore, TerrainStoreError, height_bytes,
    layer_bytes, layer_values,
};
use crate::jobs::layer_info::{LayerInfo, StoredLayer};
use crate::jobs::owner::ANONYMOUS;
use crate::terrain::Grid;
use parking_lot::Mutex;
use std::collections::{BTreeSet, HashMap};
use std::io::Write;
use std::path::{Path, PathBuf};

pub struct FilesTerrainStore {
    terrains: PathBuf,
    layers: PathBuf,
    /// Owners by terrain id, for the ids looked at since start.
    owners: Mutex<HashMap<String, BTreeSet<String>>>,
}

fn io(what: &'static str, path: &Path) -> impl FnOnce(std::io::Error) -> TerrainStoreError {
    let path = path.to_path_buf();
    move |source| TerrainStoreError::Io { what, path, source }
}

fn write_atomic(path: &Path, bytes: &[u8]) -> TerrainResult<()> {
    let tmp = path.with_extension(format!(
        "tmp-{}-{:?}",
        std::process::id(),
        std::thread::current().id()
    ));
    let mut f = std::fs::File::create(&tmp).map_err(io("create", &tmp))?;
    f.write_all(bytes).map_err(io("write", &tmp))?;
    f.sync_all().map_err(io("sync", &tmp))?;
    std::fs::rename(&tmp, path).map_err(io("rename into", path))
}

/// Removes a file; `false` if it was not there.
fn remove(p: &Path) -> TerrainResult<bool> {
    match std::fs::remove_file(p) {
        Ok(()) => Ok(true),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(false),
        Err(e) => Err(io("remove", p)(e)),
    }
}

impl FilesTerrainStore {
    /// Terrains (and their owners) under `terrains`, layers under `layers`
    /// (`<data-dir>/terrains` and `<data-dir>/layers` in the service).
    pub fn new(terrains: PathBuf, layers: PathBuf) -> Self {
        Self {
            terrains,
            layers,
            owners: Mutex::new(HashMap::new()),
        }
    }

    fn header_path(&self, id: &str) -> PathBuf {
        self.terrains.join(format!("{id}.json"))
    }

    fn data_path(&self, id: &str) -> PathBuf {
        self.terrains.join(format!("{id}.f64"))
    }

    fn owners_path(&self, id: &str) -> PathBuf {
        self.terrains.join(format!("{id}.owners"))
    }

    fn on_disk(&self, id: &str) -> bool {
        self.header_path(id).is_file() && self.data_path(id).is_file()
    }

    /// Writes the heights then the header: a crash leaves a complete terrain or
    /// none (the header is what marks one as present).
    fn persist(&self, id: &str, grid: &Grid) -> TerrainResult<()> {
        std::fs::create_dir_all(&self.terrains).map_err(io("create", &self.terrains))?;
        write_atomic(&self.data_path(id), &height_bytes(grid))?;
        let json =
            serde_json::to_vec_pretty(&GridHeader::of(id, grid)).expect("a header serializes");
        write_atomic(&self.header_path(id), &json)
    }

    /// The owners on record; a terrain without an owners file predates them.
    fn load_owners(&self, id: &str) -> BTreeSet<String> {
        match std::fs::read(self.owners_path(id)) {
            Ok(bytes) => serde_json::from_slice(&bytes).unwrap_or_default(),
            Err(_) if self.header_path(id).is_file() => BTreeSet::from([ANONYMOUS.to_string()]),
            Err(_) => BTreeSet::new(),
        }
    }

    /// Writes the owners, on disk before memory: an access a crash would forget
    /// is never handed out, and a revoked one never comes back.
    fn save_owners(&self, id: &str, owners: &BTreeSet<String>) -> TerrainResult<()> {
        let path = self.owners_path(id);
        if owners.is_empty() {
            return remove(&path).map(|_| ());
        }
        std::fs::create_dir_all(&self.terrains).map_err(io("create", &self.terrains))?;
        write_atomic(&path, &serde_json::to_vec(owners).expect("names serialize"))
    }

    fn layer_folder(&self, id: &str, owner: &str) -> PathBuf {
        // Terrain ids are checked hex by the callers; owners are hex-encoded here.
        self.layers.join(id).join(hex::encode(owner.as_bytes()))
    }

    /// Removes every layer an owner has on a terrain.
    fn delete_layers(&self, id: &str, owner: &str) -> TerrainResult<()> {
        let folder = self.layer_folder(id, owner);
        match std::fs::remove_dir_all(&folder) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(io("remove", &folder)(e)),
            _ => {
                if let Some(parent) = folder.parent() {
                    // Only succeeds once no other owner has layers there.
                    let _ = std::fs::remove_dir(parent);
                }
                Ok(())
            }
        }
    }
}

impl TerrainStore for FilesTerrainStore {
    fn put_terrain(&self, owner: &str, id: &str, grid: &Grid) -> TerrainResult<Put> {
        // The heights are written outside the lock (they may take a while), and
        // again under it in the rare case a revocation removed them meanwhile.
        let mut created = !self.on_disk(id);
        if created {
            self.persist(id, grid)?;
        }
        let mut map = self.owners.lock();
        if !self.on_disk(id) {
            self.persist(id, grid)?;
            created = true;
            map.remove(id);
        }
        // Just stored: no earlier owners to load (its files would otherwise look
        // like a terrain from before owners existed).
        let owners = map.entry(id.to_string()).or_insert_with(|| {
            if created {
                BTreeSet::new()
            } else {
                self.load_owners(id)
            }
        });
        if owners.contains(owner) {
            return Ok(Put {
                created,
                granted: false,
            });
        }
        let mut next = owners.clone();
        next.insert(owner.to_string());
        self.save_owners(id, &next)?;
        *owners = next;
        Ok(Put {
            created,
            granted: true,
        })
    }

    fn get_terrain(&self, id: &str) -> TerrainResult<Option<Grid>> {
        let header_path = self.header_path(id);
        let place = header_path.display().to_string();
        let damaged = |why: String| TerrainStoreError::Damaged {
            id: id.to_string(),
            place: place.clone(),
            why,
        };
        let header = match std::fs::read(&header_path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(damaged(format!("cannot read the header: {e}"))),
        };
        let h: GridHeader =
            serde_json::from_slice(&header).map_err(|e| damaged(format!("header: {e}")))?;
        let data = std::fs::read(self.data_path(id))
            .map_err(|e| damaged(format!("cannot read the heights: {e}")))?;
        h.grid(id, &data, &place).map(Some)
    }

    fn owns(&self, id: &str, owner: &str) -> TerrainResult<bool> {
        let mut map = self.owners.lock();
        Ok(map
            .entry(id.to_string())
            .or_insert_with(|| self.load_owners(id))
            .contains(owner))
    }

    fn revoke(&self, id: &str, owner: &str) -> TerrainResult<Revoked> {
        let mut map = self.owners.lock();
        let owners = map
            .entry(id.to_string())
            .or_insert_with(|| self.load_owners(id));
        if !owners.contains(owner) {
            return Ok(Revoked::NotOwner);
        }
        let mut next = owners.clone();
        next.remove(owner);
        if !next.is_empty() {
            self.save_owners(id, &next)?;
            *owners = next;
            self.delete_layers(id, owner)?;
            return Ok(Revoked::Shared);
        }
        // The header goes first: without it the terrain is absent, whatever a
        // crash leaves of the rest.
        remove(&self.header_path(id))?;
        remove(&self.data_path(id))?;
        self.save_owners(id, &next)?;
        map.remove(id);
        self.delete_layers(id, owner)?;
        Ok(Revoked::Last)
    }

    fn put_layer(&self, id: &str, owner: &str, layer: &StoredLayer) -> TerrainResult<bool> {
        if !self.owns(id, owner)? {
            return Err(TerrainStoreError::NotOwner {
                id: id.into(),
                owner: owner.into(),
            });
        }
        let folder = self.layer_folder(id, owner);
        std::fs::create_dir_all(&folder).map_err(io("create", &folder))?;
        let name = &layer.info.name;
        let (meta, data) = (
            folder.join(format!("{name}.json")),
            folder.join(format!("{name}.f32")),
        );
        let new = !meta.is_file();
        // Values first, then the description that marks the layer as present.
        write_atomic(&data, &layer_bytes(&layer.values))?;
        let json = serde_json::to_vec_pretty(&layer.info).expect("a layer info serializes");
        write_atomic(&meta, &json)?;
        Ok(new)
    }

    fn get_layer(&self, id: &str, owner: &str, name: &str) -> TerrainResult<Option<StoredLayer>> {
        let folder = self.layer_folder(id, owner);
        let meta_path = folder.join(format!("{name}.json"));
        let meta = match std::fs::read(&meta_path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(io("read", &meta_path)(e)),
        };
        let damaged = |why: String| TerrainStoreError::Damaged {
            id: id.to_string(),
            place: meta_path.display().to_string(),
            why,
        };
        let info: LayerInfo =
            serde_json::from_slice(&meta).map_err(|e| damaged(format!("layer {name}: {e}")))?;
        let data_path = folder.join(format!("{name}.f32"));
        let bytes = std::fs::read(&data_path).map_err(io("read", &data_path))?;
        let values = layer_values(&bytes)
            .ok_or_else(|| damaged(format!("{} bytes are not whole f32s", bytes.len())))?;
        Ok(Some(StoredLayer { info, values }))
    }

    fn list_layers(&self, id: &str, owner: &str) -> TerrainResult<Vec<LayerInfo>> {
        let Ok(entries) = std::fs::read_dir(self.layer_folder(id, owner)) else {
            return Ok(Vec::new());
        };
        let mut out: Vec<LayerInfo> = entries
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|x| x == "json"))
            .filter_map(|p| std::fs::read(p).ok())
            .filter_map(|b| serde_json::from_slice(&b).ok())
            .collect();
        out.sort_by(|a, b| a.name.cmp(&b.name));
        Ok(out)
    }

    fn delete_layer(&self, id: &str, owner: &str, name: &str) -> TerrainResult<bool> {
        let folder = self.layer_folder(id, owner);
        // The description goes first: without it the layer is absent.
        let found = remove(&folder.join(format!("{name}.json")))?;
        remove(&folder.join(format!("{name}.f32")))?;
        Ok(found)
    }

    fn layer_exists(&self, id: &str, owner: &str, name: &str) -> TerrainResult<bool> {
        Ok(self
            .layer_folder(id, owner)
            .join(format!("{name}.json"))
            .is_file())
    }
}
