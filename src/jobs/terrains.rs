//! The terrain registry: terrains by content-derived id, layers computed once per
//! terrain and shared by every job on it.
//!
//! Memory is bounded: the registry keeps at most `cache_bytes` of terrains (heights
//! plus layers) and evicts the least recently used beyond that. With a data
//! directory every stored grid is also written to `<data_dir>/terrains/` (raw f64
//! and a JSON header), so an evicted terrain, or one stored before a restart, is
//! loaded again on first use: ids survive restarts. Without one (the `plan` command,
//! some tests) eviction forgets.
//!
//! The grid is persisted rather than the upload, so the stored file is in one
//! format whatever was uploaded, and the id can be re-derived from it on load to
//! catch a damaged file.

use crate::terrain::crs::Crs;
use crate::terrain::{Grid, Terrain, TerrainStats, content_id, is_content_id};
use parking_lot::Mutex;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use utoipa::ToSchema;

/// Default memory budget of the terrain cache: room for two 4096 x 4096 terrains
/// (about 800 MiB each with their layers).
pub const DEFAULT_CACHE_BYTES: usize = 2 << 30;

/// What `POST /v1/terrains` and `GET /v1/terrains/{id}` return.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct TerrainInfo {
    /// Content-derived id: the same heights give the same id.
    pub id: String,
    /// Number of rows (y direction; row 0 is the south edge).
    pub rows: usize,
    /// Number of columns (x direction).
    pub cols: usize,
    /// Metres per cell.
    pub cell_size: f64,
    /// Centre of cell (0, 0) in metres (in `crs` when there is one).
    pub origin: [f64; 2],
    /// What x/y mean on a body's surface: `null` for local metres (no georeference).
    /// Degree DEMs are resampled on import onto a local transverse Mercator, which is
    /// then the CRS reported here (see docs/maps.md).
    pub crs: Option<Crs>,
    /// Lowest height present, m (absent when every cell is missing).
    pub height_min: Option<f64>,
    /// Highest height present, m (absent when every cell is missing).
    pub height_max: Option<f64>,
    /// Cells without a height.
    pub nodata_count: usize,
    /// Share of cells traversable at the default limits (slope <= 30 degrees).
    pub traversable_share: f64,
    /// Everything else known about the terrain: extent, mean height, slope
    /// histogram, step and roughness summaries, traversability by reason.
    pub stats: TerrainStats,
    /// The layers `cost.layers` may weight on it: the built-in ones, then those the
    /// caller uploaded (`PUT /v1/terrains/{id}/layers/{name}`).
    #[serde(default)]
    pub layers: Vec<crate::jobs::layer_store::LayerInfo>,
}

impl TerrainInfo {
    pub fn of(t: &Terrain) -> Self {
        Self::with_stats(t, TerrainStats::compute(t))
    }

    fn with_stats(t: &Terrain, stats: TerrainStats) -> Self {
        let g = &t.grid;
        Self {
            id: t.id.clone(),
            rows: g.rows(),
            cols: g.cols(),
            cell_size: g.cell_size(),
            origin: g.origin(),
            crs: g.crs().cloned(),
            height_min: stats.height_min,
            height_max: stats.height_max,
            nodata_count: stats.nodata_count,
            traversable_share: stats.traversability.share,
            stats,
            layers: Vec::new(),
        }
    }
}

/// Why the registry could not do what was asked; the message is for operators.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    #[error("cannot write terrain {id} to {path}: {source}")]
    Write {
        id: String,
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("stored terrain {id} at {path} is damaged: {why}")]
    Damaged {
        id: String,
        path: PathBuf,
        why: String,
    },
}

/// Limits of the registry.
#[derive(Debug, Clone)]
pub struct RegistryConfig {
    /// Memory budget for cached terrains, bytes.
    pub cache_bytes: usize,
    /// Where terrains persist (`<data_dir>/terrains`), if anywhere.
    pub dir: Option<PathBuf>,
}

impl Default for RegistryConfig {
    fn default() -> Self {
        Self {
            cache_bytes: DEFAULT_CACHE_BYTES,
            dir: None,
        }
    }
}

/// A cached terrain and its description.
type Found = (Arc<Terrain>, Arc<TerrainInfo>);

struct Entry {
    terrain: Arc<Terrain>,
    info: Arc<TerrainInfo>,
    bytes: usize,
    last_used: u64,
}

#[derive(Default)]
struct Cache {
    entries: HashMap<String, Entry>,
    bytes: usize,
    clock: u64,
}

impl Cache {
    fn touch(&mut self, id: &str) -> Option<Found> {
        self.clock += 1;
        let now = self.clock;
        self.entries.get_mut(id).map(|e| {
            e.last_used = now;
            (e.terrain.clone(), e.info.clone())
        })
    }

    /// Inserts (or keeps the entry already there) and evicts the least recently
    /// used others until the budget holds; the entry just used always stays, so a
    /// terrain larger than the whole budget can still be served.
    fn insert(&mut self, terrain: Arc<Terrain>, info: Arc<TerrainInfo>, budget: usize) -> Found {
        if let Some(found) = self.touch(&terrain.id) {
            return found;
        }
        let bytes = terrain.heap_bytes();
        self.clock += 1;
        let id = terrain.id.clone();
        self.entries.insert(
            id.clone(),
            Entry {
                terrain: terrain.clone(),
                info: info.clone(),
                bytes,
                last_used: self.clock,
            },
        );
        self.bytes += bytes;
        while self.bytes > budget && self.entries.len() > 1 {
            let Some(victim) = self
                .entries
                .iter()
                .filter(|(k, _)| **k != id)
                .min_by_key(|(_, e)| e.last_used)
                .map(|(k, _)| k.clone())
            else {
                break;
            };
            if let Some(e) = self.entries.remove(&victim) {
                self.bytes -= e.bytes;
                tracing::debug!(id = %victim, bytes = e.bytes, "evicted terrain from the cache");
            }
        }
        (terrain, info)
    }
}

/// Terrains by id, bounded in memory, optionally persistent.
#[derive(Default)]
pub struct TerrainRegistry {
    config: RegistryConfig,
    cache: Mutex<Cache>,
}

/// The header written beside a persisted grid.
#[derive(Debug, Serialize, Deserialize)]
struct StoredHeader {
    format: String,
    id: String,
    rows: usize,
    cols: usize,
    cell_size: f64,
    origin: [f64; 2],
    /// Absent for local grids (and in headers written before CRSs were kept).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    crs: Option<Crs>,
}

const STORED_FORMAT: &str = "rover-planner-grid-f64le-v1";

impl TerrainRegistry {
    pub fn new(config: RegistryConfig) -> Self {
        Self {
            config,
            cache: Mutex::new(Cache::default()),
        }
    }

    fn paths(&self, id: &str) -> Option<(PathBuf, PathBuf)> {
        let dir = self.config.dir.as_ref()?;
        Some((
            dir.join(format!("{id}.json")),
            dir.join(format!("{id}.f64")),
        ))
    }

    fn on_disk(&self, id: &str) -> bool {
        self.paths(id)
            .is_some_and(|(h, d)| h.is_file() && d.is_file())
    }

    /// Stores a grid's terrain, or returns the one already stored with the same
    /// content; `true` when it was not stored before. Layers and statistics are
    /// computed only for a grid not in memory.
    pub fn insert(&self, grid: Grid) -> Result<(Arc<Terrain>, Arc<TerrainInfo>, bool), StoreError> {
        let id = content_id(&grid);
        if let Some((t, info)) = self.cache.lock().touch(&id) {
            return Ok((t, info, false));
        }
        let created = !self.on_disk(&id);
        if created {
            self.persist(&id, &grid)?;
        }
        let t = Arc::new(Terrain::with_id(id, grid));
        let info = Arc::new(TerrainInfo::of(&t));
        let (t, info) = self.cache.lock().insert(t, info, self.config.cache_bytes);
        Ok((t, info, created))
    }

    /// The terrain with this id, from memory or (after eviction or a restart) from
    /// the data directory.
    pub fn get(&self, id: &str) -> Result<Option<Arc<Terrain>>, StoreError> {
        Ok(self.entry(id)?.map(|(t, _)| t))
    }

    /// The description of the terrain with this id.
    pub fn info(&self, id: &str) -> Result<Option<Arc<TerrainInfo>>, StoreError> {
        Ok(self.entry(id)?.map(|(_, i)| i))
    }

    fn entry(&self, id: &str) -> Result<Option<Found>, StoreError> {
        if !is_content_id(id) {
            return Ok(None);
        }
        if let Some(found) = self.cache.lock().touch(id) {
            return Ok(Some(found));
        }
        let Some(grid) = self.load(id)? else {
            return Ok(None);
        };
        let t = Arc::new(Terrain::with_id(id.to_string(), grid));
        let info = Arc::new(TerrainInfo::of(&t));
        Ok(Some(self.cache.lock().insert(
            t,
            info,
            self.config.cache_bytes,
        )))
    }

    /// Forgets a terrain, in memory and on disk; `false` if it was not known.
    /// Jobs already running on it keep their copy until they finish.
    pub fn delete(&self, id: &str) -> Result<bool, StoreError> {
        if !is_content_id(id) {
            return Ok(false);
        }
        let mut found = false;
        {
            let mut cache = self.cache.lock();
            if let Some(e) = cache.entries.remove(id) {
                cache.bytes -= e.bytes;
                found = true;
            }
        }
        if let Some((h, d)) = self.paths(id) {
            for p in [h, d] {
                match std::fs::remove_file(&p) {
                    Ok(()) => found = true,
                    Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                    Err(source) => {
                        return Err(StoreError::Write {
                            id: id.to_string(),
                            path: p,
                            source,
                        });
                    }
                }
            }
        }
        Ok(found)
    }

    /// Bytes of terrains held in memory now.
    pub fn cached_bytes(&self) -> usize {
        self.cache.lock().bytes
    }

    /// Whether a terrain is in memory now (not just on disk).
    pub fn is_cached(&self, id: &str) -> bool {
        self.cache.lock().entries.contains_key(id)
    }

    /// Writes the heights then the header, each through a temporary file renamed
    /// into place, so a crash leaves either a complete terrain or none (the header
    /// is what marks a terrain as present).
    fn persist(&self, id: &str, grid: &Grid) -> Result<(), StoreError> {
        let Some((header_path, data_path)) = self.paths(id) else {
            return Ok(());
        };
        let err = |path: &Path, source| StoreError::Write {
            id: id.to_string(),
            path: path.to_path_buf(),
            source,
        };
        let dir = self.config.dir.as_ref().expect("paths() implies a dir");
        std::fs::create_dir_all(dir).map_err(|e| err(dir, e))?;
        let write = |path: &Path, bytes: &[u8]| -> Result<(), StoreError> {
            let tmp = path.with_extension(format!(
                "tmp-{}-{:?}",
                std::process::id(),
                std::thread::current().id()
            ));
            let mut f = std::fs::File::create(&tmp).map_err(|e| err(&tmp, e))?;
            f.write_all(bytes).map_err(|e| err(&tmp, e))?;
            f.sync_all().map_err(|e| err(&tmp, e))?;
            std::fs::rename(&tmp, path).map_err(|e| err(path, e))
        };
        let mut data = Vec::with_capacity(grid.len() * 8);
        for z in grid.heights() {
            data.extend_from_slice(&z.to_le_bytes());
        }
        write(&data_path, &data)?;
        let header = StoredHeader {
            format: STORED_FORMAT.into(),
            id: id.to_string(),
            rows: grid.rows(),
            cols: grid.cols(),
            cell_size: grid.cell_size(),
            origin: grid.origin(),
            crs: grid.crs().cloned(),
        };
        let json = serde_json::to_vec_pretty(&header).expect("a header serializes");
        write(&header_path, &json)
    }

    fn load(&self, id: &str) -> Result<Option<Grid>, StoreError> {
        let Some((header_path, data_path)) = self.paths(id) else {
            return Ok(None);
        };
        let damaged = |why: String| StoreError::Damaged {
            id: id.to_string(),
            path: header_path.clone(),
            why,
        };
        let header = match std::fs::read(&header_path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(damaged(format!("cannot read the header: {e}"))),
        };
        let h: StoredHeader =
            serde_json::from_slice(&header).map_err(|e| damaged(format!("header: {e}")))?;
        if h.format != STORED_FORMAT || h.id != id {
            return Err(damaged(format!(
                "header says format {} and id {}",
                h.format, h.id
            )));
        }
        let data = std::fs::read(&data_path)
            .map_err(|e| damaged(format!("cannot read the heights: {e}")))?;
        let expected = h.rows.checked_mul(h.cols).and_then(|n| n.checked_mul(8));
        if expected != Some(data.len()) {
            return Err(damaged(format!(
                "{} bytes of heights for {} x {} cells",
                data.len(),
                h.rows,
                h.cols
            )));
        }
        let heights = data
            .chunks_exact(8)
            .map(|b| f64::from_le_bytes(b.try_into().expect("chunks of 8")))
            .collect();
        let grid = Grid::new(h.rows, h.cols, h.cell_size, h.origin, heights)
            .map_err(|e| damaged(e.to_string()))?
            .with_crs(h.crs);
        let actual = content_id(&grid);
        if actual != id {
            return Err(damaged(format!("its content has id {actual}")));
        }
        Ok(Some(grid))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(k: f64, n: usize) -> Grid {
        Grid::from_fn(n, n, 1.0, [0.0, 0.0], |x, y| k * x + y).unwrap()
    }

    fn temp_dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!(
            "rover-planner-registry-{name}-{}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn evicts_least_recently_used_beyond_the_budget() {
        let one = Terrain::new(grid(0.0, 10)).heap_bytes();
        let reg = TerrainRegistry::new(RegistryConfig {
            cache_bytes: 2 * one,
            dir: None,
        });
        let (a, _, created) = reg.insert(grid(1.0, 10)).unwrap();
        assert!(created);
        let (b, _, _) = reg.insert(grid(2.0, 10)).unwrap();
        // Use a, so b is the least recently used when c arrives.
        assert!(reg.get(&a.id).unwrap().is_some());
        let (c, _, _) = reg.insert(grid(3.0, 10)).unwrap();
        assert!(reg.is_cached(&a.id) && reg.is_cached(&c.id));
        assert!(!reg.is_cached(&b.id));
        assert_eq!(reg.cached_bytes(), 2 * one);
        // Without a data dir an evicted terrain is gone.
        assert!(reg.get(&b.id).unwrap().is_none());
        // A terrain bigger than the whole budget is still served.
        let (big, _, _) = reg.insert(grid(4.0, 40)).unwrap();
        assert!(reg.is_cached(&big.id));
        assert_eq!(reg.cached_bytes(), big.heap_bytes());
    }

    #[test]
    fn persists_reloads_after_restart_detects_damage_and_deletes() {
        let dir = temp_dir("persist");
        let config = RegistryConfig {
            cache_bytes: DEFAULT_CACHE_BYTES,
            dir: Some(dir.clone()),
        };
        let mut g = grid(0.5, 12);
        g.set_missing(5);
        let id = {
            let reg = TerrainRegistry::new(config.clone());
            let (t, _, created) = reg.insert(g.clone()).unwrap();
            assert!(created);
            t.id.clone()
        };
        // A new registry (a restart) finds it on disk, and knows it is not new.
        let reg = TerrainRegistry::new(config.clone());
        assert!(!reg.is_cached(&id));
        let t = reg.get(&id).unwrap().expect("reloaded");
        assert_same_grid(&g, &t.grid);
        let (_, _, created) = TerrainRegistry::new(config.clone())
            .insert(g.clone())
            .unwrap();
        assert!(!created);
        // Ids that are not content ids never reach the file system.
        assert!(reg.get("../../etc/passwd").unwrap().is_none());
        // A damaged file is reported, not served.
        std::fs::write(dir.join(format!("{id}.f64")), vec![0u8; 12 * 12 * 8]).unwrap();
        let fresh = TerrainRegistry::new(config.clone());
        assert!(matches!(fresh.get(&id), Err(StoreError::Damaged { .. })));
        assert!(fresh.delete(&id).unwrap());
        assert!(!fresh.delete(&id).unwrap());
        assert!(TerrainRegistry::new(config).get(&id).unwrap().is_none());
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// `Grid` compares NaN as unequal, so heights are compared bit for bit.
    fn assert_same_grid(a: &Grid, b: &Grid) {
        assert_eq!(
            (a.rows(), a.cols(), a.cell_size(), a.origin()),
            (b.rows(), b.cols(), b.cell_size(), b.origin())
        );
        for (x, y) in a.heights().iter().zip(b.heights()) {
            assert!(x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()));
        }
    }
}
