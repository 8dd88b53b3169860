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

pub mod informed;
pub mod rrt;
pub mod rrt_star;
pub mod smoothing;
pub mod theta_rrt;
pub mod tree;
pub mod validity;

use super::grid::GridProblem;
use super::request::Algorithm;
use super::search::{Budget, StopReason};
use super::{Endpoint, PathOut, PlanError, PlanOutput, PlanRequest, PlanStats, trajectory};
use crate::field::FieldError;
use crate::terrain::Terrain;
use rand::RngCore;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::time::Instant;
use utoipa::ToSchema;
use validity::{Field, Limits, Rejections};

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
            smooth: p.smooth.unwrap_or(true),
            return_tree: p.return_tree.unwrap_or(false),
        })
    }

    /// Cosine of the turn limit.
    pub fn cos_max_turn(&self) -> f64 {
        self.max_turn_deg.to_radians().cos()
    }
}

/// Range checks of the RRT-family fields. A value out of range is refused whatever the
/// algorithm (grid planners ignore these fields but should not be sent nonsense); the
/// iteration cap applies to sampling algorithms only.
pub fn validate(req: &PlanRequest) -> Vec<FieldError> {
    let p = &req.planner;
    let mut errs = Vec::new();
    let mut check = |name: &str, v: Option<f64>, ok: fn(f64) -> bool, what: &str| {
        if let Some(v) = v
            && !(v.is_finite() && ok(v))
        {
            errs.push(FieldError::new(
                format!("planner.{name}"),
                format!("must be {what} (got {v})"),
            ));
        }
    };
    check(
        "step_size_m",
        p.step_size_m,
        |v| v > 0.0 && v <= 1e6,
        "a finite number in (0, 1e6] metres",
    );
    check(
        "goal_bias",
        p.goal_bias,
        |v| (0.0..=1.0).contains(&v),
        "a number in [0, 1]",
    );
    check(
        "max_turn_deg",
        p.max_turn_deg,
        |v| (0.0..=180.0).contains(&v),
        "in [0, 180] degrees",
    );
    check(
        "max_height_step_m",
        p.max_height_step_m,
        |v| v >= 0.0,
        "a finite number >= 0",
    );
    check(
        "min_turning_radius_m",
        // `hybrid-astar` checks its own, narrower range.
        p.min_turning_radius_m
            .filter(|_| p.algorithm != super::Algorithm::HybridAstar),
        |v| (0.0..=1e6).contains(&v),
        "a finite number in [0, 1e6] metres",
    );
    check(
        "goal_tolerance_m",
        p.goal_tolerance_m.filter(|_| p.algorithm.is_sampling()),
        |v| v > 0.0 && v <= 1e6,
        "a finite number in (0, 1e6] metres for the RRT family",
    );
    if let Some(n) = p.max_iterations
        && p.algorithm.is_sampling()
        && n > MAX_SAMPLING_ITERATIONS
    {
        errs.push(FieldError::new(
            "planner.max_iterations",
            format!("must be at most {MAX_SAMPLING_ITERATIONS} for sampling planners (got {n})"),
        ));
    }
    errs
}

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

/// The shared context of one run.
pub struct Run<'a> {
    pub field: Field<'a>,
    pub params: &'a SamplingParams,
    pub start: [f64; 2],
    pub goal: [f64; 2],
    pub rng: ChaCha8Rng,
    pub budget: &'a Budget,
    pub t0: Instant,
    pub max_iterations: u64,
}

/// How often (iterations) the budget is polled and progress published.
const POLL_EVERY: u64 = 256;

impl Run<'_> {
    /// A uniform number in [0, 1) from the top 53 bits: defined here, not by `rand`'s
    /// float conversion, so the stream is this crate's to keep stable.
    pub fn unit(&mut self) -> f64 {
        (self.rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A uniform point of the grid's extent.
    pub fn uniform_point(&mut self) -> [f64; 2] {
        let b = self.field.bounds();
        let (u, v) = (self.unit(), self.unit());
        [b[0] + u * (b[1] - b[0]), b[2] + v * (b[3] - b[2])]
    }

    /// Polls cancellation and the deadline; publishes progress.
    pub fn poll(&self, iteration: u64) -> Result<(), StopReason> {
        if !iteration.is_multiple_of(POLL_EVERY) {
            return Ok(());
        }
        self.budget.progress.set(iteration);
        self.budget.interruption().map_or(Ok(()), Err)
    }

    pub fn elapsed_ms(&self) -> f64 {
        self.t0.elapsed().as_secs_f64() * 1e3
    }
}

/// One edge of a found path as a polyline, with its exact end directions (an arc's
/// tangents differ from its first and last chords).
#[derive(Debug, Clone, PartialEq)]
pub struct Piece {
    pub pts: Vec<[f64; 2]>,
    pub start_dir: [f64; 2],
    pub end_dir: [f64; 2],
}

impl Piece {
    pub fn straight(a: [f64; 2], b: [f64; 2]) -> Self {
        let d = sub(b, a);
        Self {
            pts: vec![a, b],
            start_dir: d,
            end_dir: d,
        }
    }

    pub fn is_straight(&self) -> bool {
        self.pts.len() == 2
    }
}

/// What a planner's loop hands back: the tree's path, start to goal.
pub struct Found {
    /// Where the edges meet: `pieces[i]` runs from `vertices[i]` to `vertices[i + 1]`.
    pub vertices: Vec<[f64; 2]>,
    pub pieces: Vec<Piece>,
}

/// The outcome of a planner's loop.
pub struct LoopResult {
    pub found: Option<Found>,
    pub iterations: u64,
    pub stop: Result<SamplingStop, StopReason>,
    /// The tree itself, only when asked for (`return_tree`).
    pub tree: Option<TreeOut>,
    pub rejections: Rejections,
    /// Nodes in the tree.
    pub tree_size: u64,
    pub first_solution: Option<(u64, f64)>,
    pub history: Vec<CostSample>,
    pub guide: Option<Vec<[f64; 2]>>,
}

/// Plans with a sampling algorithm and builds the same result body as the grid.
pub fn solve(
    terrain: &Terrain,
    problem: &GridProblem,
    params: &SamplingParams,
    waypoints: usize,
    budget: &Budget,
) -> Result<PlanOutput, PlanError> {
    let t0 = Instant::now();
    let g = &terrain.grid;
    let start = g.xy(problem.start.0, problem.start.1);
    let goal = g.xy(problem.goal.0, problem.goal.1);
    let field = Field::new(
        terrain,
        Limits {
            max_slope_deg: problem.constraints.max_slope_deg,
            normal_weight: problem.normal_weight,
            height_step: Some((params.step, params.max_height_step)),
            max_step_m: problem.constraints.max_step_m,
        },
    );
    let mut run = Run {
        field,
        params,
        start: [start.0, start.1],
        goal: [goal.0, goal.1],
        rng: ChaCha8Rng::seed_from_u64(params.seed),
        budget,
        t0,
        max_iterations: params
            .max_iterations
            .min(budget.max_expansions.unwrap_or(u64::MAX))
            .max(1),
    };
    let res = match params.algorithm {
        _ if run.start == run.goal => at_goal(&run),
        Algorithm::Rrt => rrt::run(&mut run),
        Algorithm::RrtStar => rrt_star::run(&mut run, false),
        Algorithm::InformedRrtStar => rrt_star::run(&mut run, true),
        Algorithm::ThetaRrt => theta_rrt::run(&mut run),
        _ => unreachable!("plan::solve routes only sampling algorithms here"),
    };
    budget.progress.set(res.iterations);
    let Some(found) = res.found else {
        return Err(failure(problem, params, &res));
    };
    if let Err(StopReason::Cancelled) = res.stop {
        return Err(PlanError::Stopped {
            reason: StopReason::Cancelled,
            expanded: res.iterations,
        });
    }
    let field = &run.field;
    let sm = smoothing::smooth(field, &found, params);
    let densified = densify(field, &sm.vertices);
    let traj = trajectory::from_points(terrain, densified, waypoints);
    let z = |p: [f64; 2]| field.height(p).unwrap_or(f64::NAN);
    let stats = SamplingStats {
        seed: params.seed,
        iterations: res.iterations,
        tree_size: res.tree_size,
        stop: res.stop.unwrap_or(SamplingStop::TimeLimit),
        first_solution_iteration: res.first_solution.map(|f| f.0),
        time_to_first_solution_ms: res.first_solution.map(|f| f.1),
        cost_history: res.history,
        rejections: res.rejections,
        raw_cost: sm.raw_cost,
        smoothing: sm.report,
        vertices: sm.vertices.iter().map(|&p| [p[0], p[1], z(p)]).collect(),
        guide: res
            .guide
            .map(|g| g.iter().map(|&p| [p[0], p[1], z(p)]).collect()),
        tree: res.tree,
    };
    let plan_ms = t0.elapsed().as_secs_f64() * 1e3;
    let path_stats = super::trajectory::path_stats(terrain, &traj.points);
    Ok(PlanOutput {
        path_stats,
        legs: Vec::new(),
        smoothing: None,
        path: PathOut {
            cells: Vec::new(),
            points: traj.points,
            cost: sm.cost,
            length_m: traj.length_2d_m,
            length_3d_m: traj.length_3d_m,
            optimal: false,
            suboptimality_bound: None,
        },
        waypoints: traj.waypoints,
        start: endpoint(terrain, problem.start),
        goal: endpoint(terrain, problem.goal),
        stats: PlanStats {
            expanded: res.iterations,
            plan_ms,
            algorithm: params.algorithm,
            connectivity: match problem.connectivity {
                super::grid::Connectivity::Four => 4,
                super::grid::Connectivity::Eight => 8,
            },
            bidirectional: false,
        },
        sampling: Some(stats),
        poses: None,
        hybrid: None,
    })
}

/// Start and goal are one cell: the path is that point.
fn at_goal(run: &Run) -> LoopResult {
    LoopResult {
        found: Some(Found {
            vertices: vec![run.start],
            pieces: Vec::new(),
        }),
        iterations: 0,
        stop: Ok(SamplingStop::GoalReached),
        tree_size: 1,
        tree: run.params.return_tree.then(|| {
            tree::Tree::<2>::new(run.start, run.start)
                .export(|q| run.field.height(q).unwrap_or(f64::NAN))
        }),
        rejections: Rejections::default(),
        first_solution: Some((0, 0.0)),
        history: Vec::new(),
        guide: None,
    }
}

fn endpoint(terrain: &Terrain, cell: (usize, usize)) -> Endpoint {
    super::endpoint_out(terrain, cell)
}

/// The path on the ground: every vertex, plus points at most half a cell apart.
fn densify(field: &Field, vertices: &[[f64; 2]]) -> Vec<[f64; 3]> {
    let step = field.cell_size() / 2.0;
    let z = |p: [f64; 2]| field.height(p).unwrap_or(f64::NAN);
    let mut out = vec![[vertices[0][0], vertices[0][1], z(vertices[0])]];
    for w in vertices.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        let n = (len / step).ceil().max(1.0) as usize;
        for i in 1..=n {
            let p = if i == n {
                b
            } else {
                let t = i as f64 / n as f64;
                [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
            };
            out.push([p[0], p[1], z(p)]);
        }
    }
    out
}

/// A failure that says which limit rejected most extensions.
fn failure(problem: &GridProblem, params: &SamplingParams, res: &LoopResult) -> PlanError {
    match res.stop {
        Err(reason) => PlanError::Stopped {
            reason,
            expanded: res.iterations,
        },
        Ok(_) => {
            let r = &res.rejections;
            let why = match r.dominant() {
                Some((limit, n)) => format!(
                    "; {limit} rejected most extensions ({n} of {} rejected: outside {}, missing {}, slope {}, height step {}, max step {}, turn {})",
                    r.total(),
                    r.outside,
                    r.missing,
                    r.slope,
                    r.height_step,
                    r.max_step,
                    r.turn
                ),
                None => String::new(),
            };
            let guide = if params.algorithm == Algorithm::ThetaRrt && res.guide.is_none() {
                "; the any-angle Theta* guide found no grid path either".to_string()
            } else {
                String::new()
            };
            PlanError::NoPath {
                detail: format!(
                    "{} found no path from start ({},{}) to goal ({},{}) within {} iterations (seed {}, tree of {} nodes){why}{guide}",
                    algorithm_name(params.algorithm),
                    problem.start.0,
                    problem.start.1,
                    problem.goal.0,
                    problem.goal.1,
                    res.iterations,
                    params.seed,
                    res.tree_size,
                ),
                expanded: res.iterations,
                report: None,
            }
        }
    }
}

fn algorithm_name(a: Algorithm) -> &'static str {
    match a {
        Algorithm::Rrt => "rrt",
        Algorithm::RrtStar => "rrt-star",
        Algorithm::InformedRrtStar => "informed-rrt-star",
        Algorithm::ThetaRrt => "theta-rrt",
        _ => "planner",
    }
}

/// Euclidean distance in the plane.
#[inline]
pub fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt()
}

#[inline]
pub fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}
