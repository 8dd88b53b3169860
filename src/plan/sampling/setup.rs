//! The RRT family's setup: its parameters with the thesis's defaults
//! applied, and its own checks.

use crate::field::FieldError;
use crate::plan::objective::PathCosts;
use crate::plan::request::{Algorithm, Constraints, PlanRequest, Smoothing};
use crate::plan::zones::Overlay;
use std::sync::Arc;

/// The thesis's RRT inputs (`thesis.md`), the defaults of every RRT-family planner.
pub const THESIS_SEED: u64 = 42;
pub const THESIS_MAX_ITERATIONS: u64 = 10_000;
pub const THESIS_STEP_M: f64 = 1.0;
pub const THESIS_GOAL_BIAS: f64 = 0.3;
pub const THESIS_MAX_TURN_DEG: f64 = 40.0;
pub const THESIS_MAX_HEIGHT_STEP_M: f64 = 1.5;
/// Goal bias of the optimising planners: they sample the goal only until a first path.
pub const OPTIMISING_GOAL_BIAS: f64 = 0.05;
/// Turn limit of the optimising planners unless asked for: a limit on the angle between
/// edges of arbitrary length bounds no curvature, and it starves rewiring; their
/// curvature bound is smoothing's `min_turning_radius_m`.
pub const NO_TURN_LIMIT_DEG: f64 = 180.0;
/// `theta-rrt`'s default minimum turning radius, metres.
pub const THETA_RRT_TURNING_RADIUS_M: f64 = 1.0;
/// Most iterations a request may ask for: the tree's memory grows with them.
pub const MAX_SAMPLING_ITERATIONS: u64 = 2_000_000;
/// Iteration cap of an optimising planner given only a time limit: time decides.
const TIME_BOUND_ITERATIONS: u64 = MAX_SAMPLING_ITERATIONS;

/// RRT-family parameters with defaults applied and ranges checked.
#[derive(Debug, Clone, PartialEq)]
pub struct SamplingParams {
    pub algorithm: Algorithm,
    pub seed: u64,
    pub max_iterations: u64,
    pub step: f64,
    pub goal_bias: f64,
    pub max_turn_deg: f64,
    pub max_height_step: f64,
    /// `None` (or 0): no curvature bound beyond the turn limit.
    pub min_turning_radius: Option<f64>,
    pub goal_tolerance: f64,
    pub smooth: bool,
    pub return_tree: bool,
}

impl SamplingParams {
    /// Defaults for a sampling request; `None` for grid algorithms. Call after
    /// [`validate`] has passed.
    pub fn resolve(req: &PlanRequest) -> Option<Self> {
        let p = &req.planner;
        if !p.algorithm.is_sampling() {
            return None;
        }
        let optimising = matches!(p.algorithm, Algorithm::RrtStar | Algorithm::InformedRrtStar);
        let step = p.step_size_m.unwrap_or(THESIS_STEP_M);
        let max_iterations =
            p.max_iterations
                .unwrap_or(if optimising && p.time_limit_ms.is_some() {
                    TIME_BOUND_ITERATIONS
                } else {
                    THESIS_MAX_ITERATIONS
                });
        let default_radius =
            (p.algorithm == Algorithm::ThetaRrt).then_some(THETA_RRT_TURNING_RADIUS_M);
        Some(Self {
            algorithm: p.algorithm,
            seed: p.seed.unwrap_or(THESIS_SEED),
            max_iterations,
            step,
            goal_bias: p.goal_bias.unwrap_or(if optimising {
                OPTIMISING_GOAL_BIAS
            } else {
                THESIS_GOAL_BIAS
            }),
            max_turn_deg: p.max_turn_deg.unwrap_or(if optimising {
                NO_TURN_LIMIT_DEG
            } else {
                THESIS_MAX_TURN_DEG
            }),
            max_height_step: p.max_height_step_m.unwrap_or(THESIS_MAX_HEIGHT_STEP_M),
            min_turning_radius: p
                .min_turning_radius_m
                .or(default_radius)
                .filter(|&r| r > 0.0),
            goal_tolerance: p.goal_tolerance_m.unwrap_or(step),
            smooth: p.smoothing_or(Smoothing::AnyAngle) == Smoothing::AnyAngle,
            return_tree: p.return_tree.unwrap_or(false),
        })
    }

    /// Cosine of the turn limit.
    pub fn cos_max_turn(&self) -> f64 {
        self.max_turn_deg.to_radians().cos()
    }
}

/// A validated sampling setup: endpoint cells, limits and resolved parameters.
#[derive(Debug, Clone)]
pub struct SamplingSetup {
    pub start: (usize, usize),
    pub goal: (usize, usize),
    pub constraints: Constraints,
    /// `k` of the cost model.
    pub normal_weight: f64,
    /// The request's grid connectivity, reported in the result's stats.
    pub connectivity: u8,
    pub params: SamplingParams,
    /// What the result's energy and time are measured with.
    pub costs: PathCosts,
    /// The job's keep-outs, clearance, penalty zones and layers (none: plain ground).
    pub overlay: Option<Arc<Overlay>>,
}

impl SamplingSetup {
    /// The sampling setup of a request whose parameters passed validation, with the
    /// overlay [`crate::plan::prepare`] built for it.
    pub fn new(
        req: &PlanRequest,
        start: (usize, usize),
        goal: (usize, usize),
        overlay: Option<Overlay>,
    ) -> Self {
        Self {
            overlay: overlay.map(Arc::new),
            start,
            goal,
            constraints: req.constraints.clone(),
            normal_weight: req.cost.normal_weight,
            connectivity: req.planner.connectivity,
            params: SamplingParams::resolve(req).expect("a sampling algorithm"),
            costs: req.path_costs(),
        }
    }
}

/// The RRT family's own checks; the ranges of its fields, which every request must
/// respect, are [`crate::plan::validate`]'s.
pub fn validate(req: &PlanRequest) -> Vec<FieldError> {
    let p = &req.planner;
    let mut errs = Vec::new();
    if let Some(v) = p.goal_tolerance_m
        && !(v.is_finite() && v > 0.0 && v <= 1e6)
    {
        errs.push(FieldError::new(
            "planner.goal_tolerance_m",
            format!("must be a finite number in (0, 1e6] metres for the RRT family (got {v})"),
        ));
    }
    if let Some(n) = p.max_iterations
        && n > MAX_SAMPLING_ITERATIONS
    {
        errs.push(FieldError::new(
            "planner.max_iterations",
            format!("must be at most {MAX_SAMPLING_ITERATIONS} for sampling planners (got {n})"),
        ));
    }
    errs
}
