//! What a Hybrid-A* plan reports beside the path: its poses and search statistics.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// How the rover moves into a pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "kebab-case")]
pub enum Direction {
    Forward,
    Reverse,
    TurnInPlace,
}

/// One sample of an SE(2) path (at most 0.25 m or half a cell from the next).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Pose {
    /// x of the pose in the terrain's metres (east).
    pub x: f64,
    /// y of the pose in the terrain's metres (north).
    pub y: f64,
    /// Ground height (bilinear), metres.
    pub z: f64,
    /// Where the rover faces, degrees counter-clockwise from +x; in reverse it
    /// travels the opposite way.
    pub heading_deg: f64,
    /// Steering curvature of the motion into this pose, 1/m, positive to the left
    /// (d heading / d signed travel); 0 straight and when turning in place.
    pub curvature: f64,
    /// Motion into this pose (the first pose carries the first motion's).
    pub direction: Direction,
    /// Horizontal distance travelled from the start, metres.
    pub s_m: f64,
    /// Nose-up pitch at this heading, degrees.
    pub pitch_deg: f64,
    /// Roll, degrees; positive when the ground rises to the rover's left.
    pub roll_deg: f64,
}

/// Whether the 2-D heuristic came from the cache.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "kebab-case")]
pub enum CacheUse {
    Hit,
    Miss,
}

/// What the SE(2) search did and the settings it used.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct HybridStats {
    /// Heading bins of the search's state lattice (`planner.heading_bins`, default 72).
    pub heading_bins: u32,
    /// Smallest turning radius of the forward and reverse arcs, metres.
    pub min_turning_radius_m: f64,
    /// Motion primitives per expansion.
    pub primitives: usize,
    /// Cost the search minimised: `reference-v1` times the penalties, plus turns in
    /// place (`path.cost` is the plain `reference-v1` part).
    pub search_cost: f64,
    /// Analytic expansions tried.
    pub analytic_attempts: u64,
    /// Whether the path ends with an analytic Dubins / Reeds-Shepp curve.
    pub ends_with_curve: bool,
    /// `hit` when the 2-D heuristic (terrain, goal region and limits) was cached
    /// from an earlier plan, `miss` when this plan computed it.
    pub heuristic_cache: CacheUse,
    /// Cells the 2-D heuristic's search settled (once per cache key, shared by the
    /// plans that hit it).
    pub heuristic_cells_settled: u64,
    /// States the search gave a cost to.
    pub states_reached: u64,
    /// Changes between forward and reverse.
    pub cusps: usize,
    /// Turns in place on the path.
    pub point_turns: usize,
    /// The rover footprint every pose was checked with, [length, width] metres
    /// (`planner.footprint`; absent: the pose's point alone).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub footprint_m: Option<[f64; 2]>,
}
