//! How to cross the ground: validated problems, the search engine and its node
//! types, and the trajectory products. Knows terrain; knows nothing of jobs or HTTP.

pub mod grid;
pub mod hybrid;
pub mod memory;
pub mod request;
pub mod sampling;
pub mod search;
pub mod smooth;
pub mod trajectory;

use crate::field::FieldError;
use crate::terrain::Terrain;
use grid::{
    CellVerdict, Connectivity, GridFailure, GridProblem, NoPathReport, Smoothing, cell_verdict,
};
pub use request::{Algorithm, Constraints, CostSpec, HeuristicKind, Location, PlannerSpec};
pub use search::{Budget, CancelToken, Progress, StopReason};
use serde::{Deserialize, Serialize};
use smooth::SmoothingReport;
use std::time::Instant;
use trajectory::{PathStats, Waypoint};
use utoipa::ToSchema;

/// Most waypoints a table may ask for.
pub const MAX_WAYPOINTS: usize = 100_000;
/// Most via points in one mission.
pub const MAX_VIA: usize = 64;

/// Everything a planner needs besides the terrain.
#[derive(Debug, Clone, Default)]
pub struct PlanRequest {
    pub start: Option<Location>,
    pub goal: Option<Location>,
    /// Points to pass through, in order.
    pub via: Vec<Location>,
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
        /// What the grid search saw at the edge of the reachable region (grid
        /// planners; sampling planners explain themselves in `detail`).
        report: Option<Box<NoPathReport>>,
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
    /// Grid connectivity used, 4 or 8.
    pub connectivity: u8,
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
    pub sampling: Option<sampling::SamplingStats>,
    /// `hybrid-astar` only: the path as SE(2) poses (heading, curvature, direction,
    /// pitch and roll), at most 0.25 m apart.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poses: Option<Vec<hybrid::Pose>>,
    /// `hybrid-astar` only: what the SE(2) search did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hybrid: Option<hybrid::HybridStats>,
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
    if let Some(t) = p.goal_tolerance_m
        && !(t.is_finite() && t >= 0.0)
    {
        errs.push(FieldError::new(
            "planner.goal_tolerance_m",
            format!("must be a finite number >= 0 (got {t})"),
        ));
    }
    if req.via.len() > MAX_VIA {
        errs.push(FieldError::new(
            "via",
            format!("at most {MAX_VIA} via points (got {})", req.via.len()),
        ));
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
    errs.extend(hybrid::validate_params(req));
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
    let mut via = Vec::with_capacity(req.via.len());
    for (i, v) in req.via.iter().enumerate() {
        match endpoint(terrain, Some(v), (0, 0), &format!("via[{i}]"), max_slope) {
            Ok(c) => via.push(c),
            Err(e) => errs.push(e),
        }
    }
    let (start, goal) = match (start, goal) {
        (Ok(s), Ok(g)) if errs.is_empty() => (s, g),
        (s, g) => {
            errs.extend(s.err());
            errs.extend(g.err());
            return Err(PlanError::Invalid(errs));
        }
    };
    let p = &req.planner;
    let hybrid = match p.algorithm {
        Algorithm::HybridAstar => {
            Some(hybrid::prepare(terrain, req, start, goal).map_err(PlanError::Invalid)?)
        }
        _ => None,
    };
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
        goal_tolerance_m: if p.algorithm.is_sampling() {
            0.0
        } else {
            p.goal_tolerance_m.unwrap_or(0.0)
        },
        via,
        smoothing: p.smoothing,
        bidirectional: p.bidirectional,
        sampling: sampling::SamplingParams::resolve(req),
        hybrid,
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

fn no_path(
    problem: &GridProblem,
    from: (usize, usize),
    to: (usize, usize),
    expanded: u64,
    report: NoPathReport,
) -> PlanError {
    let limits = format!(
        "max_slope_deg {}{}",
        problem.constraints.max_slope_deg,
        problem
            .constraints
            .max_step_m
            .map(|m| format!(", max_step_m {m}"))
            .unwrap_or_default()
    );
    let b = &report.blocked_by;
    PlanError::NoPath {
        detail: format!(
            "no path from ({},{}) to ({},{}) under {limits}: {} cells are reachable; the nearest to the goal is ({},{}) at {:.2} m. Moves out of the reachable region were refused by slope {} times, step {} times, nodata/obstacles {} times, missing normals {} times and corner cutting {} times",
            from.0,
            from.1,
            to.0,
            to.1,
            report.reachable_cells,
            report.nearest_cell[0],
            report.nearest_cell[1],
            report.nearest_distance_m,
            b.slope,
            b.step,
            b.nodata,
            b.no_normal,
            b.corner
        ),
        expanded,
        report: Some(Box::new(report)),
    }
}

/// Densifies a polyline of grid vertices so each piece is at most one cell long,
/// with heights read off the ground (bilinear) rather than interpolated in the air.
fn densify(terrain: &Terrain, vertices: &[[f64; 3]]) -> Vec<[f64; 3]> {
    let s = terrain.grid.cell_size();
    let mut out = vec![vertices[0]];
    for w in vertices.windows(2) {
        let len = ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt();
        let n = ((len / s).ceil() as usize).max(1);
        for i in 1..n {
            let t = i as f64 / n as f64;
            let (x, y) = (
                w[0][0] + t * (w[1][0] - w[0][0]),
                w[0][1] + t * (w[1][1] - w[0][1]),
            );
            let z = smooth::height_at(terrain, x, y).unwrap_or(w[0][2] + t * (w[1][2] - w[0][2]));
            out.push([x, y, z]);
        }
        out.push(w[1]);
    }
    out
}

/// Solves a prepared problem (all legs) and builds the result body.
pub fn solve(
    terrain: &Terrain,
    problem: &GridProblem,
    waypoints: usize,
    budget: &Budget,
) -> Result<PlanOutput, PlanError> {
    if let Some(params) = &problem.sampling {
        return sampling::solve(terrain, problem, params, waypoints, budget);
    }
    if let Some(h) = &problem.hybrid {
        return hybrid::solve(terrain, h, waypoints, budget);
    }
    let t0 = Instant::now();
    let mut stops = vec![problem.start];
    stops.extend(problem.via.iter().copied());
    stops.push(problem.goal);
    let mut cells: Vec<(usize, usize)> = Vec::new();
    let mut legs = Vec::new();
    let (mut cost, mut expanded) = (0.0, 0u64);
    let (mut optimal, mut bound) = (true, Some(1.0f64));
    let mut bidirectional = false;
    let nlegs = stops.len() - 1;
    for (i, w) in stops.windows(2).enumerate() {
        let last = i + 1 == nlegs;
        let leg = GridProblem {
            start: w[0],
            goal: w[1],
            // Via points are exact; the tolerance applies to the final goal.
            goal_tolerance_m: if last { problem.goal_tolerance_m } else { 0.0 },
            via: Vec::new(),
            ..problem.clone()
        };
        let plan = grid::plan(terrain, &leg, budget).map_err(|f| match f {
            GridFailure::NoPath {
                expanded: e,
                report,
            } => no_path(problem, w[0], w[1], expanded + e, report),
            GridFailure::Stopped {
                reason,
                expanded: e,
            } => PlanError::Stopped {
                reason,
                expanded: expanded + e,
            },
        })?;
        cost += plan.cost;
        expanded += plan.expanded;
        optimal &= plan.optimal;
        bidirectional |= plan.bidirectional;
        bound = bound.zip(plan.suboptimality_bound).map(|(a, b)| a.max(b));
        let reached = *plan.cells.last().expect("a path has cells");
        if nlegs > 1 {
            legs.push(Leg {
                from: endpoint_out(terrain, w[0]),
                to: endpoint_out(terrain, reached),
                cost: plan.cost,
                expanded: plan.expanded,
                cells: plan.cells.len(),
            });
        }
        let skip = usize::from(!cells.is_empty());
        cells.extend(plan.cells.into_iter().skip(skip));
        if !last {
            // The next leg starts where this one ended (the via cell itself).
            debug_assert_eq!(reached, w[1]);
        }
    }
    let grid_points: Vec<[f64; 3]> = cells
        .iter()
        .map(|&(r, c)| {
            let (x, y) = terrain.grid.xy(r, c);
            [x, y, terrain.grid.heights()[terrain.grid.index(r, c)]]
        })
        .collect();
    let (points, smoothing) = match problem.smoothing {
        Smoothing::None => (grid_points, None),
        Smoothing::AnyAngle => {
            let rules = smooth::SegmentRules {
                terrain,
                max_slope_deg: problem.constraints.max_slope_deg,
                max_step_m: problem.constraints.max_step_m,
                k: problem.normal_weight,
            };
            let (vertices, report) = smooth::smooth(&rules, &grid_points);
            let pts = if report.applied {
                densify(terrain, &vertices)
            } else {
                grid_points
            };
            (pts, Some(report))
        }
    };
    let applied = smoothing.as_ref().is_some_and(|r| r.applied);
    let traj = trajectory::from_points(terrain, points, waypoints);
    let path_stats = trajectory::path_stats(terrain, &traj.points);
    let plan_ms = t0.elapsed().as_secs_f64() * 1e3;
    Ok(PlanOutput {
        path: PathOut {
            cells: cells.iter().map(|&(r, c)| [r, c]).collect(),
            cost: if applied {
                smoothing.as_ref().map_or(cost, |r| r.cost_after)
            } else {
                cost
            },
            points: traj.points,
            length_m: traj.length_2d_m,
            length_3d_m: traj.length_3d_m,
            // A smoothed path leaves the graph on which optimality is proven.
            optimal: optimal && !applied,
            suboptimality_bound: if applied { None } else { bound },
        },
        waypoints: traj.waypoints,
        start: endpoint_out(terrain, problem.start),
        goal: endpoint_out(terrain, *cells.last().expect("a path has cells")),
        path_stats,
        stats: PlanStats {
            expanded,
            plan_ms,
            algorithm: problem.algorithm,
            connectivity: match problem.connectivity {
                Connectivity::Four => 4,
                Connectivity::Eight => 8,
            },
            bidirectional,
        },
        legs,
        smoothing,
        sampling: None,
        poses: None,
        hybrid: None,
    })
}
