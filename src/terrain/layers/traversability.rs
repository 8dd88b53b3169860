//! Traversability: the limits a cell is judged by, the first reason it fails,
//! and the counts over a terrain.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// Limits a cell is judged by. The slope limit is the cost model's; a step or
/// roughness limit here is per cell (the largest step to any neighbour), so a cell
/// refused for its step may still be entered by a planner from its lower side; the
/// summary is deliberately conservative.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Limits {
    /// Largest slope, degrees (default 30, as `cost-model.md`).
    pub max_slope_deg: f64,
    /// Largest step to a neighbour, metres (default: no limit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_step_m: Option<f64>,
    /// Largest roughness, metres (default: no limit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_roughness_m: Option<f64>,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_slope_deg: 30.0,
            max_step_m: None,
            max_roughness_m: None,
        }
    }
}

/// The first reason a cell fails, or `Ok`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    Ok = 0,
    Missing = 1,
    NoNormal = 2,
    TooSteep = 3,
    StepTooHigh = 4,
    TooRough = 5,
}

/// How much of a terrain a rover may enter under some limits; every cell is counted
/// once, under the first reason it fails.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Traversability {
    /// The limits the cells were judged by.
    pub limits: Limits,
    /// Cells in the grid (rows x cols).
    pub cells: usize,
    /// Cells that pass every limit.
    pub traversable: usize,
    /// `traversable / cells`.
    pub share: f64,
    /// Cells without a height (nodata or obstacles).
    pub missing: usize,
    /// Cells with a height but no neighbour along x or y, so no slope.
    pub no_normal: usize,
    /// Cells steeper than `limits.max_slope_deg`.
    pub too_steep: usize,
    /// Cells whose largest step to a neighbour exceeds `limits.max_step_m`.
    pub step_too_high: usize,
    /// Cells rougher than `limits.max_roughness_m`.
    pub too_rough: usize,
}
