//! Sampling planners on the terrain: the thesis's RRT, RRT*, Informed RRT* and
//! Theta*-RRT, in continuous coordinates over the same ground and limits as the grid.
//!
//! - Validity and cost of every edge: [`validity`] (sub-cell sampling, `reference-v1`
//!   integrated along the edge, so costs compare with grid A*).
//! - Nearest neighbours: `kiddo` k-d trees ([`tree`]).
//! - Determinism: one seeded ChaCha8 stream per run, consumed in a fixed order, and
//!   no threads inside; the same request and seed give the same path bit for bit on
//!   any pool. A run that ends on `time_limit_ms` rather than `max_iterations` is as
//!   reproducible as the machine's speed.
//! - Post-processing: [`smoothing`], then the waypoint table of the grid planners.

pub mod extend;
pub mod informed;
pub mod rrt;
pub mod rrt_star;
pub mod run;
pub mod setup;
pub mod smoothing;
pub mod solve;
pub mod stats;
pub mod theta_rrt;
pub mod tree;
pub mod validity;

pub use run::{Found, LoopResult, Piece, Run, dist, sub};
pub use setup::{
    DERIVED_STEP_DIVISOR, DERIVED_STEP_MAX_CELLS, DERIVED_STEP_MIN_CELLS, K_RRT,
    MAX_SAMPLING_ITERATIONS, NO_TURN_LIMIT_DEG, OPTIMISING_GOAL_BIAS, SamplingParams,
    SamplingSetup, THESIS_GOAL_BIAS, THESIS_MAX_HEIGHT_STEP_M, THESIS_MAX_ITERATIONS,
    THESIS_MAX_TURN_DEG, THESIS_SEED, THESIS_STEP_M, THETA_RRT_TURNING_RADIUS_M, derived_step,
    k_nearest, validate,
};
pub use solve::solve;
pub use stats::{CostSample, SamplingStats, SamplingStop, SmoothingReport, TreeOut};
