//! The result body every planner family returns, and the one assembly of it: a
//! family hands over its path and numbers ([`Draft`]); the waypoint table, the path
//! statistics and the timing are made here, the same way for all.

use super::hybrid::stats::{HybridStats, Pose};
use super::objective::CostParameters;
use super::request::Algorithm;
use super::sampling::stats::SamplingStats;
use super::smooth::SmoothingReport;
use super::trajectory::{self, PathStats, Waypoint};
use crate::terrain::Terrain;
use serde::{Deserialize, Serialize};
use std::time::Instant;
use utoipa::ToSchema;

/// The path itself.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct PathOut {
    /// Grid planners only: the grid cells `[row, col]` from start to goal
    /// (sampling and SE(2) paths run between cells, and have none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cells: Option<Vec<[usize; 2]>>,
    /// The same path as `[x, y, z]` in metres.
    pub points: Vec<[f64; 3]>,
    /// Sum of the objective's move costs (`cost.model`: `reference-v1` by default;
    /// Wh for `energy-v1`, s for `time-v1`).
    pub cost: f64,
    /// Electrical energy of the path under `energy-v1`, Wh (whatever the objective;
    /// parameters in `cost_parameters`).
    #[serde(default)]
    pub energy_wh: f64,
    /// Driving time of the path under `time-v1`, s (whatever the objective).
    #[serde(default)]
    pub time_s: f64,
    /// Horizontal (2-D) length, metres.
    pub length_m: f64,
    /// Length along the ground (3-D), metres.
    pub length_3d_m: f64,
    /// True when the cost is provably optimal on the cost model.
    pub optimal: bool,
    /// Proven bound: cost <= bound x optimal; absent when no bound is known.
    pub suboptimality_bound: Option<f64>,
}

impl PathOut {
    /// The grid cells of the path, empty for a planner that has none.
    pub fn grid_cells(&self) -> &[[usize; 2]] {
        self.cells.as_deref().unwrap_or_default()
    }
}

/// A resolved endpoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Endpoint {
    /// Cell row (row 0 = south).
    pub row: usize,
    /// Cell column.
    pub col: usize,
    /// Cell centre x, m (terrain frame).
    pub x: f64,
    /// Cell centre y, m (terrain frame).
    pub y: f64,
    /// Terrain height at the cell, m.
    pub z: f64,
    /// Longitude of the cell centre, degrees (WGS 84 on the Earth, planetocentric
    /// elsewhere); present when the terrain has a CRS.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lon: Option<f64>,
    /// Latitude of the cell centre, degrees; present with `lon`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lat: Option<f64>,
}

/// One leg of a mission with via points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Leg {
    /// Where the leg starts: the start or a via point.
    pub from: Endpoint,
    /// Where the leg ends: a via point or the goal.
    pub to: Endpoint,
    /// `reference-v1` cost of the leg.
    pub cost: f64,
    /// Nodes expanded by the search for this leg.
    pub expanded: u64,
    /// Number of cells in the leg, both ends included.
    pub cells: usize,
}

/// Search statistics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct PlanStats {
    /// Nodes expanded by the search (all legs).
    pub expanded: u64,
    /// Wall time of the search and trajectory, milliseconds.
    pub plan_ms: f64,
    /// The algorithm that planned the path.
    pub algorithm: Algorithm,
    /// Grid planners only: the grid connectivity used, 4 or 8.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub connectivity: Option<u8>,
    /// The grid search ran from both ends at once (`planner.bidirectional`, where
    /// it applies).
    #[serde(default)]
    pub bidirectional: bool,
}

/// A finished plan: the job's result body (without simulation).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct PlanOutput {
    /// The path: cells, points, cost and length.
    pub path: PathOut,
    /// The path resampled evenly along its 3-D length: the slope table.
    pub waypoints: Vec<Waypoint>,
    /// The resolved start cell.
    pub start: Endpoint,
    /// Where the path ends (within `goal_tolerance_m` of the requested goal).
    pub goal: Endpoint,
    /// Geometry and vehicle demands of the path.
    pub path_stats: PathStats,
    /// Search statistics.
    pub stats: PlanStats,
    /// Legs between start, via points and goal (present when via points were given).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub legs: Vec<Leg>,
    /// What any-angle smoothing did (present when it was asked for).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub smoothing: Option<SmoothingReport>,
    /// Sampling planners only: iterations, tree, cost history, smoothing.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sampling: Option<SamplingStats>,
    /// `hybrid-astar` only: the path as SE(2) poses (heading, curvature, direction,
    /// pitch and roll), at most 0.25 m apart.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poses: Option<Vec<Pose>>,
    /// `hybrid-astar` only: what the SE(2) search did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hybrid: Option<HybridStats>,
    /// The rover preset and the `energy-v1` / `time-v1` parameters that
    /// `path.energy_wh` and `path.time_s` (and an energy or time objective) used.
    #[serde(default)]
    pub cost_parameters: CostParameters,
}

/// The cell's centre and height as a result endpoint (the centre's lon/lat too
/// when the terrain has a CRS).
pub fn endpoint_at(terrain: &Terrain, (row, col): (usize, usize)) -> Endpoint {
    let g = &terrain.grid;
    let (x, y) = g.xy(row, col);
    endpoint_point(terrain, (row, col), [x, y, g.heights()[g.index(row, col)]])
}

/// An endpoint at an exact point (SE(2) planners end off cell centres), echoed in
/// lon/lat too when the terrain has a CRS.
pub fn endpoint_point(
    terrain: &Terrain,
    (row, col): (usize, usize),
    [x, y, z]: [f64; 3],
) -> Endpoint {
    let lonlat = terrain
        .grid
        .crs()
        .and_then(|c| c.lonlat().ok())
        .and_then(|t| t.to_lonlat(x, y).ok());
    Endpoint {
        row,
        col,
        x,
        y,
        z,
        lon: lonlat.map(|l| l.0),
        lat: lonlat.map(|l| l.1),
    }
}

/// What a planner family found, before the shared products are made from it.
pub struct Draft {
    /// The path as a polyline on the ground, start to goal.
    pub points: Vec<[f64; 3]>,
    /// Grid cells of the path (grid planners; `None` for the others).
    pub cells: Option<Vec<[usize; 2]>>,
    pub cost: f64,
    pub optimal: bool,
    pub suboptimality_bound: Option<f64>,
    pub start: Endpoint,
    pub goal: Endpoint,
    pub expanded: u64,
    pub algorithm: Algorithm,
    /// Grid planners only.
    pub connectivity: Option<u8>,
    pub bidirectional: bool,
    pub extras: Extras,
}

/// The parts of the result only some families fill.
#[derive(Default)]
pub struct Extras {
    pub legs: Vec<Leg>,
    pub smoothing: Option<SmoothingReport>,
    pub sampling: Option<SamplingStats>,
    pub poses: Option<Vec<Pose>>,
    pub hybrid: Option<HybridStats>,
}

impl Draft {
    /// The result body: the path resampled into `waypoints` rows, its statistics,
    /// and the wall time since `t0` (the family's start).
    pub fn assemble(self, terrain: &Terrain, waypoints: usize, t0: Instant) -> PlanOutput {
        let traj = trajectory::from_points(terrain, self.points, waypoints);
        let path_stats = trajectory::path_stats(terrain, &traj.points);
        let Extras {
            legs,
            smoothing,
            sampling,
            poses,
            hybrid,
        } = self.extras;
        PlanOutput {
            path: PathOut {
                cells: self.cells,
                points: traj.points,
                cost: self.cost,
                // Filled by `plan::solve`, which knows the parameters.
                energy_wh: 0.0,
                time_s: 0.0,
                length_m: traj.length_2d_m,
                length_3d_m: traj.length_3d_m,
                optimal: self.optimal,
                suboptimality_bound: self.suboptimality_bound,
            },
            waypoints: traj.waypoints,
            start: self.start,
            goal: self.goal,
            path_stats,
            stats: PlanStats {
                expanded: self.expanded,
                plan_ms: t0.elapsed().as_secs_f64() * 1e3,
                algorithm: self.algorithm,
                connectivity: self.connectivity,
                bidirectional: self.bidirectional,
            },
            legs,
            smoothing,
            sampling,
            poses,
            hybrid,
            cost_parameters: CostParameters::default(),
        }
    }
}
