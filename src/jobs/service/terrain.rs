//! Terrain access: storing terrains for an owner, describing, fetching and deleting
//! them, and resolving a request's terrain (stored, or inline through a small
//! cache keyed by the description's digest).

use super::state::Service;
use crate::field::FieldError;
use crate::jobs::problem::Problem;
use crate::jobs::store::terrain_rows::Revoked;
use crate::jobs::terrains::TerrainInfo;
use crate::terrain::io::{Format, ImportOptions};
use crate::terrain::{Grid, Terrain, TerrainError, TerrainSpec};
use std::sync::Arc;

impl Service {
    /// Stores a terrain description for `owner` (blocking: generators and layers take
    /// time); `true` when this owner did not have it before. Errors name fields
    /// relative to the description itself, which is the whole body of
    /// `POST /v1/terrains`.
    pub fn add_terrain(
        &self,
        owner: &str,
        spec: &TerrainSpec,
    ) -> Result<(TerrainInfo, bool), Problem> {
        let grid = spec
            .build(self.inner.config.max_cells)
            .map_err(|e| match e {
                TerrainError::Invalid(f) => Problem::invalid(vec![f]),
                TerrainError::Stored(id) => Problem::invalid(vec![FieldError::new(
                    "id",
                    format!("{id}: a terrain upload is a grid or a generator, not a reference"),
                )]),
            })?;
        self.store_terrain(owner, grid)
    }

    /// Stores an uploaded terrain file for `owner` (blocking): decodes it, refusing
    /// anything over `max_cells` from its header, then stores it as
    /// [`Service::add_terrain`] does.
    pub fn add_terrain_file(
        &self,
        owner: &str,
        format: Format,
        bytes: &[u8],
        options: &ImportOptions,
    ) -> Result<(TerrainInfo, bool), Problem> {
        let grid = crate::terrain::import(format, bytes, options, self.inner.config.max_cells)?;
        self.store_terrain(owner, grid)
    }

    fn store_terrain(&self, owner: &str, grid: Grid) -> Result<(TerrainInfo, bool), Problem> {
        let (_, info, granted) = self.inner.terrains.insert(owner, grid)?;
        let mut info = (*info).clone();
        info.layers = self.layer_list(owner, &info.id)?;
        Ok((info, granted))
    }

    /// A stored terrain's description (blocking: it may be loaded from the
    /// store); 404 unless `owner` uploaded it.
    pub fn terrain_info(&self, owner: &str, id: &str) -> Result<TerrainInfo, Problem> {
        match self.inner.terrains.info(owner, id)? {
            Some(info) => {
                let mut info = (*info).clone();
                info.layers = self.layer_list(owner, id)?;
                Ok(info)
            }
            None => Err(Problem::not_found("terrain", id)),
        }
    }

    /// A stored terrain with its layers (blocking: it may be loaded from the
    /// store); 404 unless `owner` uploaded it.
    pub fn stored_terrain(&self, owner: &str, id: &str) -> Result<Arc<Terrain>, Problem> {
        self.inner
            .terrains
            .get(owner, id)?
            .ok_or_else(|| Problem::not_found("terrain", id))
    }

    /// Takes `owner`'s access to a stored terrain away (404 if it had none); the data
    /// goes with the last owner, and the caller's layers go with its access,
    /// whoever else holds the heights. Running jobs keep their copy.
    pub fn delete_terrain(&self, owner: &str, id: &str) -> Result<(), Problem> {
        match self.inner.terrains.revoke(owner, id)? {
            Revoked::NotOwner => Err(Problem::not_found("terrain", id)),
            Revoked::Shared | Revoked::Last => Ok(()),
        }
    }

    /// A terrain `owner` may draw: a stored one it uploaded, or one recently used
    /// inline (whose content id only a holder of the content can know).
    pub fn terrain_for(&self, owner: &str, id: &str) -> Result<Arc<Terrain>, Problem> {
        if let Some(t) = self.inner.terrains.get(owner, id)? {
            return Ok(t);
        }
        self.inline_terrain(id)
            .ok_or_else(|| Problem::not_found("terrain", id))
    }

    fn inline_terrain(&self, id: &str) -> Option<Arc<Terrain>> {
        self.inner
            .inline
            .lock()
            .iter()
            .find(|(_, t)| t.id == id)
            .map(|(_, t)| t.clone())
    }

    /// A terrain's grid and layers by id: stored ones, then recently used inline
    /// ones (so a job's map can be drawn while its inline terrain is still cached).
    pub fn terrain_grid(&self, id: &str) -> Option<Arc<Terrain>> {
        self.inner
            .terrains
            .get_any(id)
            .ok()
            .flatten()
            .or_else(|| self.inline_terrain(id))
    }

    /// The terrain [`Service::resolve`] would return, if it is in memory and needs
    /// nothing built or loaded: an inline description already cached. (A stored
    /// terrain may need a load from the store, so it gives `None`.)
    pub fn terrain_in_memory(&self, spec: &TerrainSpec) -> Option<Arc<Terrain>> {
        match spec {
            TerrainSpec::Stored(_) => None,
            inline => self.inner.inline.lock().get(&spec_digest(inline)).cloned(),
        }
    }

    /// The terrain of a request by `owner`: a stored one it may use, or an inline one.
    pub(crate) fn resolve(&self, owner: &str, spec: &TerrainSpec) -> Result<Arc<Terrain>, Problem> {
        match spec {
            TerrainSpec::Stored(r) => self.stored_terrain(owner, &r.id),
            inline => {
                let key = spec_digest(inline);
                if let Some(t) = self.inner.inline.lock().get(&key) {
                    return Ok(t.clone());
                }
                let grid = inline.build(self.inner.config.max_cells)?;
                let t = Arc::new(Terrain::new(grid));
                // Only small grids are worth keeping; big inline uploads belong in /v1/terrains.
                if t.grid.len() <= 1 << 20 {
                    self.inner.inline.lock().put(key, t.clone());
                }
                Ok(t)
            }
        }
    }
}

/// The SHA-256 of a terrain description's JSON, streamed into the hasher so that a
/// large inline grid or file is not copied into a key string first.
fn spec_digest(spec: &TerrainSpec) -> [u8; 32] {
    use sha2::Digest;
    struct Hashing(sha2::Sha256);
    impl std::io::Write for Hashing {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            self.0.update(buf);
            Ok(buf.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }
    let mut h = Hashing(sha2::Sha256::new());
    // Serialising plain data into an infallible writer cannot fail.
    let _ = serde_json::to_writer(&mut h, spec);
    h.0.finalize().into()
}
