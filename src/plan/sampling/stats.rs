//! What a sampling run reports beside the path (`result.sampling`).

use super::validity::Rejections;
use crate::plan::request::{Extension, Rewiring};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// One point of the anytime curve: the best cost after an iteration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct CostSample {
    /// Iterations (samples) drawn when the best cost improved.
    pub iteration: u64,
    /// Wall time since planning started, milliseconds (not reproducible).
    pub elapsed_ms: f64,
    /// Best path cost (`reference-v1`, before smoothing).
    pub cost: f64,
}

/// The search tree, for plotting: node `i` is `points[i]`, joined to `parent[i]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct TreeOut {
    /// Node positions `[x, y, z]`, m (terrain frame, z on the ground); node 0 is the
    /// root at the start.
    pub points: Vec<[f64; 3]>,
    /// Index of each node's parent; `null` for the root.
    pub parent: Vec<Option<u32>>,
}

/// Why the sampling loop ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "kebab-case")]
pub enum SamplingStop {
    /// A single-query planner (`rrt`, `theta-rrt`) reached the goal.
    GoalReached,
    /// `max_iterations` were drawn.
    IterationLimit,
    /// The time limit (the request's or the server's) came first.
    TimeLimit,
}

/// What smoothing did.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SmoothingReport {
    /// Whether the smoothed path replaced the raw one.
    pub applied: bool,
    /// Shortcuts taken (each drops at least one vertex).
    pub shortcuts: u32,
    /// Corners rounded to `min_turning_radius_m`.
    pub fillets: u32,
    /// Corners left sharper than `min_turning_radius_m` (no room, invalid or costlier).
    pub unrounded_corners: u32,
    /// Largest turn between consecutive edges of the returned path, degrees.
    pub max_turn_deg: f64,
}

/// Extras of a sampling plan (`result.sampling`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SamplingStats {
    /// The random seed used (`planner.seed`, default 42).
    pub seed: u64,
    // The next five are absent only from results stored by earlier versions.
    /// The extension length used, metres: `planner.step_size_m`, or the default
    /// (1 m for `rrt`, derived from the terrain's extent for the others).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step_size_m: Option<f64>,
    /// Whether `step_size_m` was derived from the terrain's extent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step_size_derived: Option<bool>,
    /// The window of the `max_height_step_m` check, metres (the given step, else 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height_step_window_m: Option<f64>,
    /// `rrt-star`, `informed-rrt-star`: how neighbours were chosen.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rewiring: Option<Rewiring>,
    /// Whether extensions that broke a limit part way kept their valid part.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub extension: Option<Extension>,
    /// Iterations (samples) drawn.
    pub iterations: u64,
    /// Nodes in the tree, root included.
    pub tree_size: u64,
    /// Why the sampling loop ended.
    pub stop: SamplingStop,
    /// Iteration at which a first path to the goal existed.
    pub first_solution_iteration: Option<u64>,
    /// Wall time to the first path, milliseconds.
    pub time_to_first_solution_ms: Option<f64>,
    /// The best cost each time it improved (RRT*: the anytime curve).
    pub cost_history: Vec<CostSample>,
    /// Extensions refused, by the limit that refused them.
    pub rejections: Rejections,
    /// Cost of the tree's path before smoothing (`path.cost` is after).
    pub raw_cost: f64,
    /// What shortcut smoothing and corner rounding did.
    pub smoothing: SmoothingReport,
    /// Vertices of the returned path: its edges join consecutive ones. `path.points`
    /// is the same polyline densified to half a cell, on the ground.
    pub vertices: Vec<[f64; 3]>,
    /// `theta-rrt`: the any-angle Theta* path that biased the sampling.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub guide: Option<Vec<[f64; 3]>>,
    /// The tree, when `planner.return_tree` is true.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tree: Option<TreeOut>,
}
