//! Hybrid-A* over terrain in SE(2) (`hybrid-astar`): kinematically feasible paths
//! (curvature <= 1 / `min_turning_radius_m`, optional reverse and turns in place)
//! whose every pose respects slope, step, pitch and roll limits at the rover's own
//! heading. A flat-costmap planner (Nav2 Smac, MATLAB `plannerHybridAStar`) cannot
//! express the last two: they depend on where the rover faces, not only on the cell.
//!
//! The search is the one engine of [`crate::plan::search`] over [`space::HybridSpace`];
//! the heuristic is max(terrain-aware 2-D distance, Dubins / Reeds-Shepp length) as
//! in Nav2, and the first feasible analytic shot at the goal ends it (Dolgov et al.,
//! Nav2), so paths are feasible and good, not optimal (`optimal: false`). Defaults
//! follow Nav2's Smac Hybrid-A* (`anchors.md`) where it has one.
//!
//! A job's zones apply here as on the grid (`docs/zones.md`): closed cells may not
//! be entered, penalty factors and layers are charged per sample
//! ([`space::HybridSpace::drive`]). With `planner.footprint` a pose is valid only
//! when the rover's whole rectangle covers cells that may be entered
//! ([`footprint`]); a job checks its rover preset's by default.
//!
//! Speed: on Nav2's 384 x 384 open case (`benches/hybrid.rs`) a plan takes a few
//! milliseconds (2.5-10 ms of CPU on flat ground, cold or warm heuristic cache). On
//! rolling ground the 2-D distances and the SE(2) costs can differ by tiny amounts in
//! a way that leaves near-flat plateaus of f for the search to fill across 72
//! headings (one bench query: 17k expansions instead of 1-2k, ~50 ms);
//! `planner.weight` 1.02 removes them for a path costlier by well under 1% (~3 ms).

pub mod curve;
pub mod dubins;
pub mod footprint;
pub mod ground;
pub mod heuristic;
pub mod poses;
pub mod primitives;
pub mod reeds_shepp;
pub mod replay;
pub mod search;
pub mod setup;
pub mod solve;
pub mod space;
pub mod stats;

pub use setup::{
    DEFAULT_ANALYTIC_EXPANSION_MAX_LENGTH_M, DEFAULT_ANALYTIC_EXPANSION_RATIO,
    DEFAULT_CHANGE_PENALTY, DEFAULT_HEADING_BINS, DEFAULT_MAX_PITCH_DEG, DEFAULT_MAX_ROLL_DEG,
    DEFAULT_MIN_TURNING_RADIUS_M, DEFAULT_NON_STRAIGHT_PENALTY, DEFAULT_POINT_TURN_PENALTY,
    DEFAULT_REVERSE_PENALTY, HybridSetup, MAX_POSE_SPACING_M, MAX_STATES, prepare, validate,
};
pub use solve::{clear_heuristic_cache, solve};
pub use stats::{CacheUse, Direction, HybridStats, Pose};
