//! Layers operators upload for a terrain (`PUT /v1/terrains/{id}/layers/{name}`):
//! one f32 per terrain cell, row 0 = south, NaN = blocked, kept per owner, since a
//! terrain is stored once by content but each key that holds it plans on its own
//! hazard maps. Where they are kept is the terrain store's business
//! (`store/terrain_rows.rs`); the values are read from it for each job that names
//! them, so memory holds no layer between jobs.

use serde::{Deserialize, Serialize};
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
