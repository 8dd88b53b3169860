//! The RRT family's setup: its parameters with the thesis's defaults
//! applied, and its own checks.

use crate::field::FieldError;
use crate::plan::objective::PathCosts;
use crate::plan::request::{Algorithm, Constraints, Extension, PlanRequest, Rewiring, Smoothing};
use crate::plan::zones::Overlay;
use crate::terrain::Grid;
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
/// The derived step is the grid's diagonal over this (`derived_step`): about 10 m
/// on a 1024^2 grid of 0.5 m cells, the best of the steps measured there
/// (`benches/ompl_compare/RESULTS.md`), and at most the thesis's 1 m on its 50 m
/// terrain.
pub const DERIVED_STEP_DIVISOR: f64 = 72.0;
/// Bounds of the derived step in cells: below, an extension that crosses a few
/// cells; above, one trace that stays cheap (theta-rrt's guide caps its segments
/// at the same length).
pub const DERIVED_STEP_MIN_CELLS: f64 = 2.0;
pub const DERIVED_STEP_MAX_CELLS: f64 = 64.0;

/// `step_size_m` of `rrt-star`, `informed-rrt-star` and `theta-rrt` when the request
/// gives none: the diagonal of the grid's extent (cell centres) over
/// [`DERIVED_STEP_DIVISOR`], at most [`DERIVED_STEP_MAX_CELLS`] cells and at least
/// [`DERIVED_STEP_MIN_CELLS`] cells and the thesis's 1 m. OMPL derives its range
/// from the extent the same way (a fifth of it); a fixed 1 m is sound on the
/// thesis's 50 m terrain and starves the tree on a 500 m one.
pub fn derived_step(rows: usize, cols: usize, cell: f64) -> f64 {
    let span = |n: usize| n.saturating_sub(1) as f64 * cell;
    let diag = span(rows).hypot(span(cols));
    (diag / DERIVED_STEP_DIVISOR)
        .min(DERIVED_STEP_MAX_CELLS * cell)
        .max(THESIS_STEP_M.max(DERIVED_STEP_MIN_CELLS * cell))
}

/// OMPL's k-nearest RRT* constant `k_rrt = rewire_factor * e * (1 + 1/d)`, with
/// OMPL's rewire factor 1.1 and d = 2.
pub const K_RRT: f64 = 1.1 * std::f64::consts::E * 1.5;

/// Neighbours RRT* considers (choose-parent and rewiring) in a tree of `n` nodes:
/// `ceil(K_RRT * ln(n + 1))`, as OMPL's `RRTstar` with `useKNearest`.
pub fn k_nearest(n: usize) -> usize {
    (K_RRT * ((n + 1) as f64).ln()).ceil().max(1.0) as usize
}

/// RRT-family parameters with defaults applied and ranges checked.
#[derive(Debug, Clone, PartialEq)]
pub struct SamplingParams {
    pub algorithm: Algorithm,
    pub seed: u64,
    pub max_iterations: u64,
    pub step: f64,
    /// Whether `step` was derived from the grid's extent ([`derived_step`]).
    pub step_derived: bool,
    /// Window of the `max_height_step_m` check, metres: the request's step when it
    /// gives one (the field's documented meaning), the thesis's 1 m when the step is
    /// derived, so that a derived step never changes what is traversable.
    pub height_window: f64,
    /// How RRT* picks the nodes it tries as parents and rewires.
    pub rewiring: Rewiring,
    /// Whether an extension that hits a limit keeps its valid part.
    pub extension: Extension,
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
    /// [`validate`] has passed. Without a grid the step defaults to the thesis's 1 m
    /// (see [`SamplingParams::resolve_on`]).
    pub fn resolve(req: &PlanRequest) -> Option<Self> {
        Self::resolve_with(req, None)
    }

    /// [`SamplingParams::resolve`] on the job's grid: `rrt-star`,
    /// `informed-rrt-star` and `theta-rrt` without `step_size_m` take
    /// [`derived_step`] of its extent; `rrt` keeps the thesis's 1 m.
    pub fn resolve_on(req: &PlanRequest, grid: &Grid) -> Option<Self> {
        Self::resolve_with(req, Some((grid.rows(), grid.cols(), grid.cell_size())))
    }

    fn resolve_with(req: &PlanRequest, grid: Option<(usize, usize, f64)>) -> Option<Self> {
        let p = &req.planner;
        if !p.algorithm.is_sampling() {
            return None;
        }
        let optimising = matches!(p.algorithm, Algorithm::RrtStar | Algorithm::InformedRrtStar);
        let derived = match (p.step_size_m, grid) {
            (None, Some((rows, cols, cell))) if p.algorithm != Algorithm::Rrt => {
                Some(derived_step(rows, cols, cell))
            }
            _ => None,
        };
        let step = p.step_size_m.or(derived).unwrap_or(THESIS_STEP_M);
        let height_window = p.step_size_m.unwrap_or(THESIS_STEP_M);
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
            step_derived: derived.is_some(),
            height_window,
            rewiring: p.rewiring.unwrap_or_default(),
            // The thesis's RRT steers all or nothing; so does Theta*-RRT, whose
            // partial arcs pile up against slopes facing away from the goal (on the
            // thesis's terrain it then finds no path in 10,000 iterations).
            extension: p.extension.unwrap_or(if optimising {
                Extension::Partial
            } else {
                Extension::Whole
            }),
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
        grid: &Grid,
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
            params: SamplingParams::resolve_on(req, grid).expect("a sampling algorithm"),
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::request::PlannerSpec;

    #[test]
    fn derived_step_follows_the_extent_within_its_bounds() {
        // 1024^2 cells of 0.5 m: diagonal 723.37 m / 72 = 10.05 m.
        let big = derived_step(1024, 1024, 0.5);
        assert!((big - 511.5 * 2f64.sqrt() / 72.0).abs() < 1e-9, "{big}");
        // The thesis's 50 m terrain (100^2 of 0.5 m): 70.0 / 72 < 1, so 1 m.
        assert_eq!(derived_step(100, 100, 0.5), 1.0);
        // Twice the extent, twice the step (unbounded range).
        assert!((derived_step(2047, 2047, 0.5) / big - 2.0).abs() < 1e-9);
        // Capped at 64 cells, floored at 2 cells (and 1 m).
        assert_eq!(derived_step(100_000, 100_000, 1.0), 64.0);
        assert_eq!(derived_step(10, 10, 5.0), 10.0);
        assert_eq!(derived_step(1, 1, 0.1), 1.0);
        // Non-square: the diagonal.
        assert!((derived_step(361, 1441, 1.0) - 360f64.hypot(1440.0) / 72.0).abs() < 1e-9);
    }

    #[test]
    fn k_matches_ompls_k_nearest_count() {
        assert!((K_RRT - 1.1 * (std::f64::consts::E + std::f64::consts::E / 2.0)).abs() < 1e-12);
        // ceil(4.4849 ln 2) = ceil(3.109) = 4; ln 1 = 0 still tries one.
        assert_eq!(k_nearest(1), 4);
        assert_eq!(k_nearest(0), 1);
        // ceil(4.4849 ln 10001) = ceil(41.31) = 42.
        assert_eq!(k_nearest(10_000), 42);
        assert!((1..5000).all(|n| k_nearest(n) <= k_nearest(n + 1)));
    }

    fn req(alg: Algorithm, step: Option<f64>) -> PlanRequest {
        PlanRequest {
            planner: PlannerSpec {
                algorithm: alg,
                step_size_m: step,
                ..PlannerSpec::default()
            },
            ..PlanRequest::default()
        }
    }

    #[test]
    fn only_the_optimising_and_theta_planners_derive_their_step() {
        let g = Grid::from_fn(1024, 1024, 0.5, [0.0, 0.0], |_, _| 0.0).unwrap();
        for alg in [
            Algorithm::RrtStar,
            Algorithm::InformedRrtStar,
            Algorithm::ThetaRrt,
        ] {
            let p = SamplingParams::resolve_on(&req(alg, None), &g).unwrap();
            assert!(
                p.step_derived && (p.step - 10.046).abs() < 1e-3,
                "{alg:?} {p:?}"
            );
            // The height window stays the thesis's, and so does the goal tolerance's
            // link to the step.
            assert_eq!(p.height_window, THESIS_STEP_M);
            assert_eq!(p.goal_tolerance, p.step);
            let ext = if alg == Algorithm::ThetaRrt {
                Extension::Whole
            } else {
                Extension::Partial
            };
            assert_eq!(p.extension, ext);
            let given = SamplingParams::resolve_on(&req(alg, Some(3.0)), &g).unwrap();
            assert_eq!(
                (given.step, given.height_window, given.step_derived),
                (3.0, 3.0, false)
            );
        }
        let rrt = SamplingParams::resolve_on(&req(Algorithm::Rrt, None), &g).unwrap();
        assert_eq!(
            (rrt.step, rrt.height_window, rrt.step_derived),
            (1.0, 1.0, false)
        );
        assert_eq!(rrt.extension, Extension::Whole);
        assert_eq!(rrt.rewiring, Rewiring::KNearest);
    }
}
