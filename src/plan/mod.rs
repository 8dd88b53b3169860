//! How to cross the ground: validated problems, the search engine and its node
//! types, and the trajectory products. Knows terrain; knows nothing of jobs or HTTP.

pub mod grid;
pub mod request;
pub mod sampling;
pub mod search;
pub mod trajectory;

use crate::field::FieldError;
use crate::terrain::Terrain;
use grid::{CellVerdict, Connectivity, GridFailure, GridProblem, cell_verdict};
pub use request::{Algorithm, Constraints, CostSpec, HeuristicKind, Location, PlannerSpec};
pub use search::{Budget, CancelToken, Progress, StopReason};
use serde::{Deserialize, Serialize};
use std::time::Instant;
use trajectory::Waypoint;
use utoipa::ToSchema;

/// Most waypoints a table may ask for.
pub const MAX_WAYPOINTS: usize = 100_000;

/// Everything a planner needs besides the terrain.
#[derive(Debug, Clone, Default)]
pub struct PlanRequest {
    pub start: Option<Location>,
    pub goal: Option<Location>,
    pub planner: PlannerSpec,
    pub constraints: Constraints,
    pub cost: CostSpec,
    pub waypoints: usize,
}

/// Why planning did not produce a path.
#[derive(Debug, Clone, PartialEq)]
pub enum PlanError {
    /// The request does not fit the terrain or its parameters are out of range.
    Invalid(Vec<FieldError>),
    /// No path exists under the constraints.
    NoPath {
        detail: String,
        expanded: u64,
        reachable_cells: u64,
    },
    /// The search stopped before it finished.
    Stopped { reason: StopReason, expanded: u64 },
}

/// The path itself.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct PathOut {
    /// Grid cells `[row, col]` from start to goal.
    pub cells: Vec<[usize; 2]>,
    /// The same path as `[x, y, z]` in metres.
    pub points: Vec<[f64; 3]>,
    /// Sum of `reference-v1` move costs.
    pub cost: f64,
    /// Horizontal (2-D) length, metres.
    pub length_m: f64,
    /// Length along the ground (3-D), metres.
    pub length_3d_m: f64,
    /// True when the cost is provably optimal on the cost model.
    pub optimal: bool,
    /// Proven bound: cost <= bound x optimal; absent when no bound is known.
    pub suboptimality_bound: Option<f64>,
}

/// A resolved endpoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Endpoint {
    pub row: usize,
    pub col: usize,
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// Search statistics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct PlanStats {
    /// Nodes expanded by the search.
    pub expanded: u64,
    /// Wall time of the search and trajectory, milliseconds.
    pub plan_ms: f64,
    pub algorithm: Algorithm,
    pub connectivity: u8,
}

/// A finished plan: the job's result body (without simulation).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct PlanOutput {
    pub path: PathOut,
    /// The path resampled evenly along its 3-D length: the slope table.
    pub waypoints: Vec<Waypoint>,
    pub start: Endpoint,
    pub goal: Endpoint,
    pub stats: PlanStats,
    /// Sampling planners only: iterations, tree, cost history, smoothing.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sampling: Option<sampling::SamplingStats>,
}

/// Checks parameters that do not depend on the terrain.
pub fn validate_params(req: &PlanRequest) -> Vec<FieldError> {
    let mut errs = Vec::new();
    let p = &req.planner;
    if p.connectivity != 4 && p.connectivity != 8 {
        errs.push(FieldError::new(
            "planner.connectivity",
            format!("must be 4 or 8 (got {})", p.connectivity),
        ));
    }
    if !(p.weight.is_finite() && p.weight >= 1.0) {
        errs.push(FieldError::new(
            "planner.weight",
            format!("must be a finite number >= 1 (got {})", p.weight),
        ));
    }
    for (name, v) in [("alpha", p.alpha), ("beta", p.beta), ("gamma", p.gamma)] {
        if !(v.is_finite() && v >= 0.0) {
            errs.push(FieldError::new(
                format!("planner.{name}"),
                format!("must be a finite number >= 0 (got {v})"),
            ));
        }
    }
    if p.max_iterations == Some(0) {
        errs.push(FieldError::new(
            "planner.max_iterations",
            "must be at least 1",
        ));
    }
    if p.time_limit_ms == Some(0) {
        errs.push(FieldError::new(
            "planner.time_limit_ms",
            "must be at least 1",
        ));
    }
    let c = &req.constraints;
    if !(c.max_slope_deg.is_finite() && (0.0..=90.0).contains(&c.max_slope_deg)) {
        errs.push(FieldError::new(
            "constraints.max_slope_deg",
            format!("must lie in [0, 90] degrees (got {})", c.max_slope_deg),
        ));
    }
    if let Some(m) = c.max_step_m
        && !(m.is_finite() && m >= 0.0)
    {
        errs.push(FieldError::new(
            "constraints.max_step_m",
            format!("must be a finite number >= 0 or null (got {m})"),
        ));
    }
    errs.extend(sampling::validate(req));
    let k = req.cost.normal_weight;
    if !(k.is_finite() && k >= 0.0) {
        errs.push(FieldError::new(
            "cost.normal_weight",
            format!("must be a finite number >= 0 (got {k})"),
        ));
    }
    if !(2..=MAX_WAYPOINTS).contains(&req.waypoints) {
        errs.push(FieldError::new(
            "waypoints",
            format!("must lie in [2, {MAX_WAYPOINTS}] (got {})", req.waypoints),
        ));
    }
    errs
}

/// Resolves a start or goal to a cell on the terrain and checks it is passable.
fn endpoint(
    terrain: &Terrain,
    loc: Option<&Location>,
    default: (usize, usize),
    name: &str,
    max_slope: f64,
) -> Result<(usize, usize), FieldError> {
    let grid = &terrain.grid;
    let (rows, cols) = (grid.rows(), grid.cols());
    let (r, c) = match loc {
        None => default,
        Some(Location {
            row: Some(r),
            col: Some(c),
            x: None,
            y: None,
        }) => {
            if *r < 0 || *c < 0 || *r as usize >= rows || *c as usize >= cols {
                return Err(FieldError::new(
                    name,
                    format!("{name} ({r},{c}) is outside the grid of {rows} x {cols} cells"),
                ));
            }
            (*r as usize, *c as usize)
        }
        Some(Location {
            row: None,
            col: None,
            x: Some(x),
            y: Some(y),
        }) => {
            if !(x.is_finite() && y.is_finite()) {
                return Err(FieldError::new(
                    name,
                    format!("{name} x and y must be finite"),
                ));
            }
            grid.nearest_cell(*x, *y).ok_or_else(|| {
                let (x0, y0) = (grid.origin()[0], grid.origin()[1]);
                let s = grid.cell_size();
                FieldError::new(
                    name,
                    format!(
                        "{name} ({x}, {y}) m is outside the grid, which spans x [{x0}, {}] and y [{y0}, {}] m",
                        x0 + s * (cols - 1) as f64,
                        y0 + s * (rows - 1) as f64
                    ),
                )
            })?
        }
        Some(_) => {
            return Err(FieldError::new(
                name,
                "give either `row` and `col`, or `x` and `y` (metres)",
            ));
        }
    };
    let verdict = cell_verdict(terrain, max_slope, grid.index(r, c));
    if verdict != CellVerdict::Ok {
        return Err(FieldError::new(
            name,
            format!("{name} ({r},{c}) {}", verdict.describe(max_slope)),
        ));
    }
    Ok((r, c))
}

/// Validates a request against a terrain, producing the grid problem to solve.
pub fn prepare(terrain: &Terrain, req: &PlanRequest) -> Result<GridProblem, PlanError> {
    let mut errs = validate_params(req);
    if !errs.is_empty() {
        return Err(PlanError::Invalid(errs));
    }
    let grid = &terrain.grid;
    let max_slope = req.constraints.max_slope_deg;
    let corner = (grid.rows() - 1, grid.cols() - 1);
    let start = endpoint(terrain, req.start.as_ref(), (0, 0), "start", max_slope);
    let goal = endpoint(terrain, req.goal.as_ref(), corner, "goal", max_slope);
    let (start, goal) = match (start, goal) {
        (Ok(s), Ok(g)) => (s, g),
        (s, g) => {
            errs.extend(s.err());
            errs.extend(g.err());
            return Err(PlanError::Invalid(errs));
        }
    };
    let p = &req.planner;
    Ok(GridProblem {
        start,
        goal,
        algorithm: p.algorithm,
        heuristic: p.heuristic,
        connectivity: if p.connectivity == 4 {
            Connectivity::Four
        } else {
            Connectivity::Eight
        },
        weight: p.weight,
        constraints: req.constraints.clone(),
        normal_weight: req.cost.normal_weight,
        thesis_weights: [p.alpha, p.beta, p.gamma],
        sampling: sampling::SamplingParams::resolve(req),
    })
}

pub(crate) fn endpoint_out(terrain: &Terrain, (row, col): (usize, usize)) -> Endpoint {
    let g = &terrain.grid;
    let (x, y) = g.xy(row, col);
    Endpoint {
        row,
        col,
        x,
        y,
        z: g.heights()[g.index(row, col)],
    }
}

/// Solves a prepared problem and builds the result body.
pub fn solve(
    terrain: &Terrain,
    problem: &GridProblem,
    waypoints: usize,
    budget: &Budget,
) -> Result<PlanOutput, PlanError> {
    if let Some(params) = &problem.sampling {
        return sampling::solve(terrain, problem, params, waypoints, budget);
    }
    let t0 = Instant::now();
    let plan = grid::plan(terrain, problem, budget).map_err(|f| match f {
        GridFailure::NoPath { expanded, reachable_cells } => PlanError::NoPath {
            detail: format!(
                "no path from start ({},{}) to goal ({},{}) under max_slope_deg {}{}: the {} cells reachable from the start do not include the goal",
                problem.start.0,
                problem.start.1,
                problem.goal.0,
                problem.goal.1,
                problem.constraints.max_slope_deg,
                problem
                    .constraints
                    .max_step_m
                    .map(|m| format!(" and max_step_m {m}"))
                    .unwrap_or_default(),
                reachable_cells
            ),
            expanded,
            reachable_cells,
        },
        GridFailure::Stopped { reason, expanded } => PlanError::Stopped { reason, expanded },
    })?;
    let traj = trajectory::from_cells(terrain, &plan.cells, waypoints);
    let plan_ms = t0.elapsed().as_secs_f64() * 1e3;
    Ok(PlanOutput {
        path: PathOut {
            cells: plan.cells.iter().map(|&(r, c)| [r, c]).collect(),
            points: traj.points,
            cost: plan.cost,
            length_m: traj.length_2d_m,
            length_3d_m: traj.length_3d_m,
            optimal: plan.optimal,
            suboptimality_bound: plan.suboptimality_bound,
        },
        waypoints: traj.waypoints,
        start: endpoint_out(terrain, problem.start),
        goal: endpoint_out(terrain, problem.goal),
        stats: PlanStats {
            expanded: plan.expanded,
            plan_ms,
            algorithm: problem.algorithm,
            connectivity: match problem.connectivity {
                Connectivity::Four => 4,
                Connectivity::Eight => 8,
            },
        },
        sampling: None,
    })
}
