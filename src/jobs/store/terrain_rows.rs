//! Where stored terrains, their owners and their uploaded layers persist: one
//! trait ([`TerrainStore`]) with three implementations, in memory
//! (`terrain_memory.rs`, no data dir), files under `<data-dir>` (`terrain_files.rs`)
//! and PostgreSQL (`terrain_pg.rs`, shared by every replica on the database).
//! `tests/terrain_store_conformance.rs` checks all three the same way.
//!
//! The store is the authority on access: the registry (`jobs/terrains.rs`) keeps
//! a per-replica cache of terrains, but asks the store whether a key holds one
//! every time, so a revocation through one replica holds on all of them.

use super::rows::StoreError;
use crate::jobs::layer_info::{LayerInfo, StoredLayer};
use crate::terrain::crs::Crs;
use crate::terrain::{Grid, content_id};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// What a revocation left behind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Revoked {
    /// The key did not own the terrain.
    NotOwner,
    /// Other keys still own it.
    Shared,
    /// That was the last owner: the terrain and its layers are gone.
    Last,
}

/// What storing a terrain for an owner did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Put {
    /// The content was not stored before (for any owner).
    pub created: bool,
    /// The owner did not hold it before.
    pub granted: bool,
}

/// Why the terrain store could not do what was asked; the message is for
/// operators (the client hears `terrain storage failed`).
#[derive(Debug, thiserror::Error)]
pub enum TerrainStoreError {
    #[error("cannot {what} {path}: {source}")]
    Io {
        what: &'static str,
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("stored terrain {id} ({place}) is damaged: {why}")]
    Damaged {
        id: String,
        place: String,
        why: String,
    },
    #[error("terrain store: {0}")]
    Database(#[from] StoreError),
    /// Over what the store can hold in one value (PostgreSQL's 1 GB `bytea`).
    #[error("the terrain's heights take {bytes} bytes, over the store's limit of {limit}")]
    TooLarge { bytes: usize, limit: usize },
    /// The owner does not hold the terrain (any more): a layer cannot be put.
    #[error("{owner} does not hold terrain {id}")]
    NotOwner { id: String, owner: String },
}

impl From<tokio_postgres::Error> for TerrainStoreError {
    fn from(e: tokio_postgres::Error) -> Self {
        Self::Database(StoreError::Postgres(e))
    }
}

pub type TerrainResult<T> = Result<T, TerrainStoreError>;

/// Stored terrains (content-addressed grids), who may use each, and each owner's
/// layers on it. Object-safe (the service holds an `Arc<dyn TerrainStore>`);
/// every method blocks until done and may be called from any thread. Ids are
/// content ids (`terrain::is_content_id`) and layer names checked ones
/// (`service::check_layer_name`): callers check both before asking.
pub trait TerrainStore: Send + Sync {
    /// Stores `grid` under `id` (its content id) unless it is there, and gives
    /// `owner` access to it, as one step: a concurrent revocation of the last
    /// other owner cannot delete the terrain between the two.
    fn put_terrain(&self, owner: &str, id: &str, grid: &Grid) -> TerrainResult<Put>;

    /// The stored grid, whoever owns it; its id is derived again from what was
    /// read, and a mismatch is [`TerrainStoreError::Damaged`].
    fn get_terrain(&self, id: &str) -> TerrainResult<Option<Grid>>;

    /// Whether `owner` may use the terrain.
    fn owns(&self, id: &str, owner: &str) -> TerrainResult<bool>;

    /// Takes `owner`'s access away, and its layers on the terrain with it; the
    /// last owner's revocation deletes the terrain, all in one step.
    fn revoke(&self, id: &str, owner: &str) -> TerrainResult<Revoked>;

    /// Stores (or replaces) `owner`'s layer; `true` when it is new.
    fn put_layer(&self, id: &str, owner: &str, layer: &StoredLayer) -> TerrainResult<bool>;

    /// One of `owner`'s layers with its values.
    fn get_layer(&self, id: &str, owner: &str, name: &str) -> TerrainResult<Option<StoredLayer>>;

    /// The descriptions of `owner`'s layers on a terrain, by name.
    fn list_layers(&self, id: &str, owner: &str) -> TerrainResult<Vec<LayerInfo>>;

    /// Removes one layer; `false` if there was none.
    fn delete_layer(&self, id: &str, owner: &str, name: &str) -> TerrainResult<bool>;

    /// Whether `owner` has that layer (without reading its values).
    fn layer_exists(&self, id: &str, owner: &str, name: &str) -> TerrainResult<bool>;

    /// How many layers `owner` has on a terrain.
    fn layer_count(&self, id: &str, owner: &str) -> TerrainResult<usize> {
        Ok(self.list_layers(id, owner)?.len())
    }
}

/// How the heights of a persisted grid are laid out: f64 little-endian, row 0
/// (south) first. Written in the files' header and the database's rows.
pub const GRID_FORMAT: &str = "rover-planner-grid-f64le-v1";

/// A grid's shape and place: the header file beside its heights, and the
/// non-height columns of its database row.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct GridHeader {
    pub format: String,
    pub id: String,
    pub rows: usize,
    pub cols: usize,
    pub cell_size: f64,
    pub origin: [f64; 2],
    /// Absent for local grids (and in headers written before CRSs were kept).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub crs: Option<Crs>,
}

impl GridHeader {
    pub fn of(id: &str, grid: &Grid) -> Self {
        Self {
            format: GRID_FORMAT.into(),
            id: id.to_string(),
            rows: grid.rows(),
            cols: grid.cols(),
            cell_size: grid.cell_size(),
            origin: grid.origin(),
            crs: grid.crs().cloned(),
        }
    }

    /// The grid from this header and its heights' bytes, checked: the format,
    /// the byte count, and the content id derived again from the result (so a
    /// damaged file or row is reported, never served). `place` says where it was
    /// read, for the error.
    pub fn grid(self, id: &str, data: &[u8], place: &str) -> TerrainResult<Grid> {
        let damaged = |why: String| TerrainStoreError::Damaged {
            id: id.to_string(),
            place: place.to_string(),
            why,
        };
        if self.format != GRID_FORMAT || self.id != id {
            return Err(damaged(format!(
                "header says format {} and id {}",
                self.format, self.id
            )));
        }
        let expected = self
            .rows
            .checked_mul(self.cols)
            .and_then(|n| n.checked_mul(8));
        if expected != Some(data.len()) {
            return Err(damaged(format!(
                "{} bytes of heights for {} x {} cells",
                data.len(),
                self.rows,
                self.cols
            )));
        }
        let heights = data
            .chunks_exact(8)
            .map(|b| f64::from_le_bytes(b.try_into().expect("chunks of 8")))
            .collect();
        let grid = Grid::new(self.rows, self.cols, self.cell_size, self.origin, heights)
            .map_err(|e| damaged(e.to_string()))?
            .with_crs(self.crs);
        let actual = content_id(&grid);
        if actual != id {
            return Err(damaged(format!("its content has id {actual}")));
        }
        Ok(grid)
    }
}

/// A grid's heights as stored: f64 little-endian.
pub fn height_bytes(grid: &Grid) -> Vec<u8> {
    let mut data = Vec::with_capacity(grid.len() * 8);
    for z in grid.heights() {
        data.extend_from_slice(&z.to_le_bytes());
    }
    data
}

/// A layer's values as stored: f32 little-endian.
pub fn layer_bytes(values: &[f32]) -> Vec<u8> {
    let mut bytes = Vec::with_capacity(values.len() * 4);
    for v in values {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    bytes
}

/// A layer's values from their stored bytes; `None` unless whole f32s.
pub fn layer_values(bytes: &[u8]) -> Option<std::sync::Arc<[f32]>> {
    bytes.len().is_multiple_of(4).then(|| {
        bytes
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes(b.try_into().expect("chunks of 4")))
            .collect()
    })
}
