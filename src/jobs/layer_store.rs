//! Layers operators upload for a terrain (`PUT /v1/terrains/{id}/layers/{name}`):
//! one f32 per terrain cell, row 0 = south, NaN = blocked, kept per owner, since a
//! terrain is stored once by content but each key that holds it plans on its own
//! hazard maps.
//!
//! With a data directory a layer is `<dir>/<terrain id>/<owner hex>/<name>.f32`
//! beside a `<name>.json` description, each written through a temporary file and a
//! rename, so a crash leaves the old layer or the new one, never half of one; the
//! values are read from disk for each job that names them, so memory holds no
//! layer between jobs. Without one (tests, `plan`) layers live in memory.

use parking_lot::Mutex;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use utoipa::ToSchema;

/// Where an uploaded layer came from and how it was laid on the terrain.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct LayerSource {
    /// The upload's format: `geotiff`, `asc`, `png` or `f32`.
    pub format: String,
    /// The uploaded raster's rows.
    pub rows: usize,
    /// The uploaded raster's columns.
    pub cols: usize,
    /// Its pixel width and height, in its own units.
    pub pixel_size: [f64; 2],
    /// Its CRS's name, when it had one.
    pub crs: Option<String>,
    /// `none` when its pixels were the terrain's cells, else `bilinear` or `nearest`.
    pub resampling: String,
}

/// What `GET /v1/terrains/{id}` lists for each layer, and a layer upload returns.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct LayerInfo {
    /// The name `cost.layers[].name` uses.
    pub name: String,
    /// `built-in` (slope, step, roughness: derived from the heights) or `uploaded`.
    pub kind: String,
    /// Smallest value present (absent when every cell is NaN, and for built-in
    /// layers).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    /// Largest value present (absent as `min` is).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
    /// Cells that are NaN (blocked wherever the layer is weighted).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nan_count: Option<usize>,
    /// Share of terrain cells whose centre fell on the uploaded raster (the rest
    /// took `outside`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coverage: Option<f64>,
    /// The upload and its resampling (uploaded layers only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<LayerSource>,
    /// When it was uploaded, RFC 3339 (uploaded layers only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uploaded_at: Option<String>,
}

/// An uploaded layer: its description and one value per cell.
#[derive(Debug, Clone)]
pub struct StoredLayer {
    pub info: LayerInfo,
    pub values: Arc<[f32]>,
}

type Key = (String, String);

#[derive(Debug, Default)]
pub struct LayerStore {
    dir: Option<PathBuf>,
    /// Without a data directory: layers by (terrain, owner), then name.
    memory: Mutex<HashMap<Key, BTreeMap<String, StoredLayer>>>,
}

impl LayerStore {
    pub fn new(dir: Option<PathBuf>) -> Self {
        Self {
            dir,
            memory: Mutex::new(HashMap::new()),
        }
    }

    fn folder(&self, terrain: &str, owner: &str) -> Option<PathBuf> {
        // Terrain ids are checked hex by the callers; owners are hex-encoded here.
        self.dir
            .as_ref()
            .map(|d| d.join(terrain).join(hex::encode(owner.as_bytes())))
    }

    /// Stores (or replaces) a layer; `true` when it is new.
    pub fn put(&self, terrain: &str, owner: &str, layer: StoredLayer) -> std::io::Result<bool> {
        let Some(folder) = self.folder(terrain, owner) else {
            let mut m = self.memory.lock();
            let layers = m.entry((terrain.into(), owner.into())).or_default();
            return Ok(layers.insert(layer.info.name.clone(), layer).is_none());
        };
        std::fs::create_dir_all(&folder)?;
        let name = &layer.info.name;
        let (meta, data) = (
            folder.join(format!("{name}.json")),
            folder.join(format!("{name}.f32")),
        );
        let new = !meta.is_file();
        let mut bytes = Vec::with_capacity(layer.values.len() * 4);
        for v in layer.values.iter() {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        // Values first, then the description that marks the layer as present.
        write_atomic(&data, &bytes)?;
        let json = serde_json::to_vec_pretty(&layer.info).expect("a layer info serializes");
        write_atomic(&meta, &json)?;
        Ok(new)
    }

    /// The descriptions of an owner's layers on a terrain, by name.
    pub fn list(&self, terrain: &str, owner: &str) -> Vec<LayerInfo> {
        let Some(folder) = self.folder(terrain, owner) else {
            return self
                .memory
                .lock()
                .get(&(terrain.into(), owner.into()))
                .map(|l| l.values().map(|s| s.info.clone()).collect())
                .unwrap_or_default();
        };
        let Ok(entries) = std::fs::read_dir(&folder) else {
            return Vec::new();
        };
        let mut out: Vec<LayerInfo> = entries
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|x| x == "json"))
            .filter_map(|p| std::fs::read(p).ok())
            .filter_map(|b| serde_json::from_slice(&b).ok())
            .collect();
        out.sort_by(|a, b| a.name.cmp(&b.name));
        out
    }

    /// One layer with its values, if the owner has it on that terrain.
    pub fn get(
        &self,
        terrain: &str,
        owner: &str,
        name: &str,
    ) -> std::io::Result<Option<StoredLayer>> {
        let Some(folder) = self.folder(terrain, owner) else {
            return Ok(self
                .memory
                .lock()
                .get(&(terrain.into(), owner.into()))
                .and_then(|l| l.get(name).cloned()));
        };
        let meta = match std::fs::read(folder.join(format!("{name}.json"))) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(e),
        };
        let info: LayerInfo = serde_json::from_slice(&meta)
            .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))?;
        let bytes = std::fs::read(folder.join(format!("{name}.f32")))?;
        let values: Arc<[f32]> = bytes
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes(b.try_into().expect("chunks of 4")))
            .collect();
        Ok(Some(StoredLayer { info, values }))
    }

    /// Removes one layer; `false` if there was none.
    pub fn delete(&self, terrain: &str, owner: &str, name: &str) -> std::io::Result<bool> {
        let Some(folder) = self.folder(terrain, owner) else {
            let mut m = self.memory.lock();
            return Ok(m
                .get_mut(&(terrain.into(), owner.into()))
                .is_some_and(|l| l.remove(name).is_some()));
        };
        // The description goes first: without it the layer is absent.
        let found = remove(&folder.join(format!("{name}.json")))?;
        remove(&folder.join(format!("{name}.f32")))?;
        Ok(found)
    }

    /// Removes every layer an owner has on a terrain (the terrain was deleted).
    pub fn delete_all(&self, terrain: &str, owner: &str) -> std::io::Result<()> {
        let Some(folder) = self.folder(terrain, owner) else {
            self.memory.lock().remove(&(terrain.into(), owner.into()));
            return Ok(());
        };
        match std::fs::remove_dir_all(&folder) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(e),
            _ => {
                if let Some(parent) = folder.parent() {
                    // Only succeeds once no other owner has layers there.
                    let _ = std::fs::remove_dir(parent);
                }
                Ok(())
            }
        }
    }

    /// Whether the owner has that layer on the terrain (without reading its values).
    pub fn exists(&self, terrain: &str, owner: &str, name: &str) -> bool {
        match self.folder(terrain, owner) {
            Some(folder) => folder.join(format!("{name}.json")).is_file(),
            None => self
                .memory
                .lock()
                .get(&(terrain.into(), owner.into()))
                .is_some_and(|l| l.contains_key(name)),
        }
    }

    /// How many layers an owner has on a terrain.
    pub fn count(&self, terrain: &str, owner: &str) -> usize {
        self.list(terrain, owner).len()
    }
}

fn remove(p: &Path) -> std::io::Result<bool> {
    match std::fs::remove_file(p) {
        Ok(()) => Ok(true),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(false),
        Err(e) => Err(e),
    }
}

fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = path.with_extension(format!(
        "tmp-{}-{:?}",
        std::process::id(),
        std::thread::current().id()
    ));
    let mut f = std::fs::File::create(&tmp)?;
    f.write_all(bytes)?;
    f.sync_all()?;
    std::fs::rename(&tmp, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layer(name: &str, v: f32) -> StoredLayer {
        StoredLayer {
            info: LayerInfo {
                name: name.into(),
                kind: "uploaded".into(),
                min: Some(f64::from(v)),
                max: Some(f64::from(v)),
                nan_count: Some(1),
                coverage: Some(1.0),
                source: None,
                uploaded_at: None,
            },
            values: vec![v, f32::NAN, v].into(),
        }
    }

    #[test]
    fn layers_are_per_owner_persist_and_go_with_the_terrain() {
        let dir = std::env::temp_dir().join(format!("rover-planner-layers-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        for store in [LayerStore::new(None), LayerStore::new(Some(dir.clone()))] {
            let t = "ab".repeat(32);
            assert!(store.put(&t, "alice", layer("rocks", 2.0)).unwrap());
            assert!(!store.put(&t, "alice", layer("rocks", 3.0)).unwrap());
            assert!(store.put(&t, "alice", layer("dust", 1.0)).unwrap());
            assert!(store.get(&t, "bob", "rocks").unwrap().is_none());
            let got = store.get(&t, "alice", "rocks").unwrap().unwrap();
            assert_eq!(got.values[0], 3.0);
            assert!(got.values[1].is_nan());
            let names: Vec<_> = store
                .list(&t, "alice")
                .into_iter()
                .map(|l| l.name)
                .collect();
            assert_eq!(names, ["dust", "rocks"]);
            assert!(store.exists(&t, "alice", "dust") && !store.exists(&t, "bob", "dust"));
            assert!(store.delete(&t, "alice", "dust").unwrap());
            assert!(!store.exists(&t, "alice", "dust"));
            assert!(!store.delete(&t, "alice", "dust").unwrap());
            store.delete_all(&t, "alice").unwrap();
            assert_eq!(store.count(&t, "alice"), 0);
        }
        // A restart finds what was stored.
        let t = "cd".repeat(32);
        LayerStore::new(Some(dir.clone()))
            .put(&t, "alice", layer("rocks", 5.0))
            .unwrap();
        let again = LayerStore::new(Some(dir.clone()));
        assert_eq!(
            again.get(&t, "alice", "rocks").unwrap().unwrap().values[2],
            5.0
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
