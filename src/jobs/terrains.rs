//! The terrain registry: terrains by content-derived id, layers computed once per
//! terrain and shared by every job on it.
//!
//! Memory is bounded: the registry keeps at most `cache_bytes` of terrains (heights
//! plus layers) and evicts the least recently used beyond that. The grids persist
//! in a [`TerrainStore`] (memory, the data dir, or PostgreSQL shared by replicas),
//! from which an evicted terrain, one stored before a restart or one another
//! replica stored is loaded on first use. The cache is this process's own; who
//! may use a terrain is asked of the store on every access, so a revocation
//! anywhere holds here at once.

use super::store::terrain_rows::{Revoked, TerrainResult, TerrainStore};
use crate::jobs::layer_info::LayerInfo;
use crate::terrain::crs::Crs;
use crate::terrain::{Grid, Terrain, TerrainStats, content_id, is_content_id};
use parking_lot::Mutex;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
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
    pub layers: Vec<LayerInfo>,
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

/// Terrains by id, bounded in memory, persisted in a [`TerrainStore`].
pub struct TerrainRegistry {
    cache_bytes: usize,
    store: Arc<dyn TerrainStore>,
    cache: Mutex<Cache>,
}

impl TerrainRegistry {
    /// A cache of at most `cache_bytes` over `store`.
    pub fn new(cache_bytes: usize, store: Arc<dyn TerrainStore>) -> Self {
        Self {
            cache_bytes,
            store,
            cache: Mutex::new(Cache::default()),
        }
    }

    /// Where terrains, owners and layers persist (layers are read from it per
    /// job, never cached).
    pub fn store(&self) -> &dyn TerrainStore {
        &*self.store
    }

    /// Stores a grid's terrain for `owner`, or grants it the one already stored
    /// with the same content; `true` when `owner` did not hold it before. Layers
    /// and statistics are computed only for a grid not in memory.
    pub fn insert(
        &self,
        owner: &str,
        grid: Grid,
    ) -> TerrainResult<(Arc<Terrain>, Arc<TerrainInfo>, bool)> {
        let id = content_id(&grid);
        let put = self.store.put_terrain(owner, &id, &grid)?;
        if let Some((t, info)) = self.cache.lock().touch(&id) {
            return Ok((t, info, put.granted));
        }
        let (t, info) = self.cache_new(Terrain::with_id(id, grid));
        Ok((t, info, put.granted))
    }

    fn cache_new(&self, t: Terrain) -> Found {
        let t = Arc::new(t);
        let info = Arc::new(TerrainInfo::of(&t));
        self.cache.lock().insert(t, info, self.cache_bytes)
    }

    /// The terrain with this id if `owner` may use it, from memory or from the
    /// store.
    pub fn get(&self, owner: &str, id: &str) -> TerrainResult<Option<Arc<Terrain>>> {
        Ok(self.entry(Some(owner), id)?.map(|(t, _)| t))
    }

    /// The description of the terrain with this id, if `owner` may use it.
    pub fn info(&self, owner: &str, id: &str) -> TerrainResult<Option<Arc<TerrainInfo>>> {
        Ok(self.entry(Some(owner), id)?.map(|(_, i)| i))
    }

    /// The terrain with this id whoever owns it, for drawing a finished job's map
    /// (the job's owner was checked when it was submitted).
    pub fn get_any(&self, id: &str) -> TerrainResult<Option<Arc<Terrain>>> {
        Ok(self.entry(None, id)?.map(|(t, _)| t))
    }

    fn entry(&self, owner: Option<&str>, id: &str) -> TerrainResult<Option<Found>> {
        if !is_content_id(id) {
            return Ok(None);
        }
        if let Some(o) = owner
            && !self.store.owns(id, o)?
        {
            return Ok(None);
        }
        if let Some(found) = self.cache.lock().touch(id) {
            return Ok(Some(found));
        }
        let Some(grid) = self.store.get_terrain(id)? else {
            return Ok(None);
        };
        Ok(Some(self.cache_new(Terrain::with_id(id.to_string(), grid))))
    }

    /// Takes `owner`'s access (and its layers) away; with the last owner the
    /// terrain goes from the store and from this cache. Jobs already running on
    /// it keep their copy until they finish. (Other replicas' caches keep theirs
    /// until evicted, unreachable: they ask the store first.)
    pub fn revoke(&self, owner: &str, id: &str) -> TerrainResult<Revoked> {
        if !is_content_id(id) {
            return Ok(Revoked::NotOwner);
        }
        let revoked = self.store.revoke(id, owner)?;
        if revoked == Revoked::Last {
            let mut cache = self.cache.lock();
            if let Some(e) = cache.entries.remove(id) {
                cache.bytes -= e.bytes;
            }
        }
        Ok(revoked)
    }

    /// Bytes of terrains held in memory now.
    pub fn cached_bytes(&self) -> usize {
        self.cache.lock().bytes
    }

    /// Whether a terrain is in memory now (not just in the store).
    pub fn is_cached(&self, id: &str) -> bool {
        self.cache.lock().entries.contains_key(id)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::jobs::store::terrain_memory::MemoryTerrainStore;

    fn grid(k: f64, n: usize) -> Grid {
        Grid::from_fn(n, n, 1.0, [0.0, 0.0], |x, y| k * x + y).unwrap()
    }

    #[test]
    fn evicts_least_recently_used_beyond_the_budget_and_reloads_from_the_store() {
        let one = Terrain::new(grid(0.0, 10)).heap_bytes();
        let reg = TerrainRegistry::new(2 * one, Arc::new(MemoryTerrainStore::new()));
        let (a, _, granted) = reg.insert("alice", grid(1.0, 10)).unwrap();
        assert!(granted);
        let (b, _, _) = reg.insert("alice", grid(2.0, 10)).unwrap();
        // Use a, so b is the least recently used when c arrives.
        assert!(reg.get("alice", &a.id).unwrap().is_some());
        let (c, _, _) = reg.insert("alice", grid(3.0, 10)).unwrap();
        assert!(reg.is_cached(&a.id) && reg.is_cached(&c.id));
        assert!(!reg.is_cached(&b.id));
        assert_eq!(reg.cached_bytes(), 2 * one);
        // An evicted terrain comes back from the store, the same content.
        let again = reg.get("alice", &b.id).unwrap().expect("reloaded");
        assert_eq!(again.id, b.id);
        assert_eq!(again.grid.heights(), b.grid.heights());
        // A terrain bigger than the whole budget is still served.
        let (big, _, _) = reg.insert("alice", grid(4.0, 40)).unwrap();
        assert!(reg.is_cached(&big.id));
        assert_eq!(reg.cached_bytes(), big.heap_bytes());
        // Ids that are not content ids are never looked up.
        assert!(reg.get("alice", "../../etc/passwd").unwrap().is_none());
    }

    /// Two registries over one store are two replicas over one database.
    #[test]
    fn access_is_asked_of_the_store_not_the_cache() {
        let store: Arc<dyn TerrainStore> = Arc::new(MemoryTerrainStore::new());
        let (a, b) = (
            TerrainRegistry::new(DEFAULT_CACHE_BYTES, store.clone()),
            TerrainRegistry::new(DEFAULT_CACHE_BYTES, store),
        );
        let (t, _, granted) = a.insert("alice", grid(1.0, 8)).unwrap();
        assert!(granted);
        assert!(a.is_cached(&t.id) && !b.is_cached(&t.id));
        assert!(b.info("alice", &t.id).unwrap().is_some());
        assert!(a.get("bob", &t.id).unwrap().is_none());
        // The same content uploaded by bob through b: granted, not created again.
        let (_, _, granted) = b.insert("bob", grid(1.0, 8)).unwrap();
        assert!(granted);
        assert_eq!(b.revoke("alice", &t.id).unwrap(), Revoked::Shared);
        // a still holds the terrain in memory, and serves it to bob only.
        assert!(a.is_cached(&t.id));
        assert!(a.get("alice", &t.id).unwrap().is_none());
        assert!(a.get("bob", &t.id).unwrap().is_some());
        assert_eq!(b.revoke("bob", &t.id).unwrap(), Revoked::Last);
        assert!(a.get("bob", &t.id).unwrap().is_none());
        assert!(
            a.get_any(&t.id).unwrap().is_some(),
            "a's cache still has it"
        );
        assert!(b.get_any(&t.id).unwrap().is_none(), "the store does not");
    }
}
