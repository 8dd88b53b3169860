//! The terrain store without a data dir (tests, a service built without one):
//! everything in one map under one lock, so each call is atomic. Stored grids
//! stay until their last owner lets go, as they would on disk.

use super::terrain_rows::{Put, Revoked, TerrainResult, TerrainStore};
use crate::jobs::layer_info::{LayerInfo, StoredLayer};
use crate::terrain::Grid;
use parking_lot::Mutex;
use std::collections::{BTreeMap, BTreeSet, HashMap};

#[derive(Default)]
struct Stored {
    grid: Option<Grid>,
    owners: BTreeSet<String>,
    /// Layers by owner, then name.
    layers: HashMap<String, BTreeMap<String, StoredLayer>>,
}

#[derive(Default)]
pub struct MemoryTerrainStore {
    terrains: Mutex<HashMap<String, Stored>>,
}

impl MemoryTerrainStore {
    pub fn new() -> Self {
        Self::default()
    }

    fn layers<T>(
        &self,
        id: &str,
        owner: &str,
        f: impl FnOnce(Option<&mut BTreeMap<String, StoredLayer>>) -> T,
    ) -> T {
        let mut map = self.terrains.lock();
        f(map.get_mut(id).and_then(|t| t.layers.get_mut(owner)))
    }
}

impl TerrainStore for MemoryTerrainStore {
    fn put_terrain(&self, owner: &str, id: &str, grid: &Grid) -> TerrainResult<Put> {
        let mut map = self.terrains.lock();
        let t = map.entry(id.to_string()).or_default();
        let created = t.grid.is_none();
        if created {
            t.grid = Some(grid.clone());
        }
        let granted = t.owners.insert(owner.to_string());
        Ok(Put { created, granted })
    }

    fn get_terrain(&self, id: &str) -> TerrainResult<Option<Grid>> {
        Ok(self.terrains.lock().get(id).and_then(|t| t.grid.clone()))
    }

    fn owns(&self, id: &str, owner: &str) -> TerrainResult<bool> {
        Ok(self
            .terrains
            .lock()
            .get(id)
            .is_some_and(|t| t.owners.contains(owner)))
    }

    fn revoke(&self, id: &str, owner: &str) -> TerrainResult<Revoked> {
        let mut map = self.terrains.lock();
        let Some(t) = map.get_mut(id) else {
            return Ok(Revoked::NotOwner);
        };
        if !t.owners.remove(owner) {
            return Ok(Revoked::NotOwner);
        }
        t.layers.remove(owner);
        if t.owners.is_empty() {
            map.remove(id);
            return Ok(Revoked::Last);
        }
        Ok(Revoked::Shared)
    }

    fn put_layer(&self, id: &str, owner: &str, layer: &StoredLayer) -> TerrainResult<bool> {
        let mut map = self.terrains.lock();
        let Some(t) = map.get_mut(id).filter(|t| t.owners.contains(owner)) else {
            return Err(super::terrain_rows::TerrainStoreError::NotOwner {
                id: id.into(),
                owner: owner.into(),
            });
        };
        let layers = t.layers.entry(owner.to_string()).or_default();
        Ok(layers
            .insert(layer.info.name.clone(), layer.clone())
            .is_none())
    }

    fn get_layer(&self, id: &str, owner: &str, name: &str) -> TerrainResult<Option<StoredLayer>> {
        Ok(self.layers(id, owner, |l| l.and_then(|l| l.get(name).cloned())))
    }

    fn list_layers(&self, id: &str, owner: &str) -> TerrainResult<Vec<LayerInfo>> {
        Ok(self.layers(id, owner, |l| {
            l.map(|l| l.values().map(|s| s.info.clone()).collect())
                .unwrap_or_default()
        }))
    }

    fn delete_layer(&self, id: &str, owner: &str, name: &str) -> TerrainResult<bool> {
        Ok(self.layers(id, owner, |l| l.is_some_and(|l| l.remove(name).is_some())))
    }

    fn layer_exists(&self, id: &str, owner: &str, name: &str) -> TerrainResult<bool> {
        Ok(self.layers(id, owner, |l| l.is_some_and(|l| l.contains_key(name))))
    }
}
