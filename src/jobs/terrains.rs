//! The terrain registry: uploaded terrains by content-derived id, layers computed
//! once per terrain and shared by every job on it.

use crate::terrain::{Grid, Terrain, content_id};
use parking_lot::RwLock;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::sync::Arc;
use utoipa::ToSchema;

#[derive(Default)]
pub struct TerrainRegistry {
    terrains: RwLock<HashMap<String, Arc<Terrain>>>,
}

/// What `POST /v1/terrains` and `GET /v1/terrains/{id}` return.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct TerrainInfo {
    /// Content-derived id: the same heights give the same id.
    pub id: String,
    pub rows: usize,
    pub cols: usize,
    /// Metres per cell.
    pub cell_size: f64,
    /// Centre of cell (0, 0) in metres.
    pub origin: [f64; 2],
    /// Lowest and highest height present, metres (absent when every cell is missing).
    pub height_min: Option<f64>,
    pub height_max: Option<f64>,
    /// Cells without a height.
    pub nodata_count: usize,
}

impl TerrainInfo {
    pub fn of(t: &Terrain) -> Self {
        let g = &t.grid;
        let present = g.heights().iter().copied().filter(|h| !h.is_nan());
        let (lo, hi) = present.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), h| {
            (lo.min(h), hi.max(h))
        });
        Self {
            id: t.id.clone(),
            rows: g.rows(),
            cols: g.cols(),
            cell_size: g.cell_size(),
            origin: g.origin(),
            height_min: lo.is_finite().then_some(lo),
            height_max: hi.is_finite().then_some(hi),
            nodata_count: g.missing_count(),
        }
    }
}

impl TerrainRegistry {
    /// Stores a grid's terrain, or returns the one already stored with the same
    /// content; layers are computed only for a grid not seen before.
    pub fn insert(&self, grid: Grid) -> (Arc<Terrain>, bool) {
        let id = content_id(&grid);
        if let Some(t) = self.get(&id) {
            return (t, false);
        }
        let t = Arc::new(Terrain::with_id(id, grid));
        let mut map = self.terrains.write();
        let entry = map.entry(t.id.clone()).or_insert_with(|| t.clone());
        (entry.clone(), Arc::ptr_eq(entry, &t))
    }

    pub fn get(&self, id: &str) -> Option<Arc<Terrain>> {
        self.terrains.read().get(id).cloned()
    }
}
