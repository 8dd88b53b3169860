//! Hybrid-A*'s setup: the SE(2) parameters with Nav2's defaults
//! applied, checked, and the start and goal poses checked against the terrain.

use super::curve::wrap_2pi;
use super::footprint::{self, FootprintTable};
use super::ground::{Ground, Limits, tilt};
use crate::field::FieldError;
use crate::plan::objective::PathCosts;
use crate::plan::request::{GoalHeading, Location, PlanRequest, Smoothing};
use crate::plan::zones::Overlay;
use crate::terrain::Terrain;
use std::f64::consts::{PI, TAU};
use std::sync::Arc;

/// Defaults (Nav2 Smac Hybrid-A* where it has the parameter).
pub const DEFAULT_MIN_TURNING_RADIUS_M: f64 = 0.4;
pub const DEFAULT_HEADING_BINS: u32 = 72;
pub const DEFAULT_NON_STRAIGHT_PENALTY: f64 = 1.2;
pub const DEFAULT_CHANGE_PENALTY: f64 = 0.0;
pub const DEFAULT_REVERSE_PENALTY: f64 = 2.0;
/// Cost of turning in place, per radian (a half turn costs as much as ~3.1 m of
/// flat ground): not in Nav2's Hybrid-A*, which cannot turn in place.
pub const DEFAULT_POINT_TURN_PENALTY: f64 = 1.0;
pub const DEFAULT_ANALYTIC_EXPANSION_RATIO: f64 = 3.5;
pub const DEFAULT_ANALYTIC_EXPANSION_MAX_LENGTH_M: f64 = 3.0;
/// Tilt limits: 30 deg is Perseverance's software tilt limit; roll is kept lower,
/// as tip-over sideways comes first for a rover wider than it is long per unit height.
pub const DEFAULT_MAX_PITCH_DEG: f64 = 30.0;
pub const DEFAULT_MAX_ROLL_DEG: f64 = 25.0;
/// Largest SE(2) state space (cells x heading bins + the terminal): states are the
/// engine's `u32` indices. Memory grows with the states a search reaches, not with
/// this number (the engine's sparse layout).
pub const MAX_STATES: u64 = u32::MAX as u64;
/// Farthest apart two reported poses are, metres (also at most half a cell).
pub const MAX_POSE_SPACING_M: f64 = 0.25;
/// Longest side of `planner.footprint`, metres.
pub const MAX_FOOTPRINT_M: f64 = 100.0;

/// A validated SE(2) setup.
#[derive(Debug, Clone, PartialEq)]
pub struct HybridSetup {
    /// The cells the request's start and goal resolved to.
    pub start_cell: (usize, usize),
    pub goal_cell: (usize, usize),
    /// x, y (m) and heading (rad).
    pub start: [f64; 3],
    pub goal_xy: [f64; 2],
    pub goal_mode: GoalHeading,
    /// rad; used unless the mode is `any`.
    pub goal_heading: f64,
    pub pos_tol: f64,
    pub head_tol: f64,
    pub radius: f64,
    pub bins: u32,
    pub allow_reverse: bool,
    pub allow_point_turn: bool,
    pub penalties: [f64; 4],
    pub ratio: f64,
    pub max_len: f64,
    pub limits: Limits,
    pub normal_weight: f64,
    pub weight: f64,
    /// What the result's energy and time are measured with.
    pub costs: PathCosts,
    /// The job's keep-outs, clearance, penalty zones and layers (none: plain ground).
    pub overlay: Option<Arc<Overlay>>,
    /// The rover's rectangle checked at every pose (none: the point alone).
    pub footprint: Option<FootprintTable>,
}

/// Checks the SE(2) parameters that do not depend on the terrain.
pub fn validate(req: &PlanRequest) -> Vec<FieldError> {
    let p = &req.planner;
    let c = &req.constraints;
    let mut errs = Vec::new();
    if !req.via.is_empty() {
        errs.push(FieldError::new(
            "via",
            "via points are not supported by hybrid-astar (plan each leg as its own request)",
        ));
    }
    // `goal_tolerance_m` is shared: `plan::validate_params` checks it is finite and
    // >= 0; hybrid-astar also bounds it, as it sizes the goal region.
    if let Some(t) = p.goal_tolerance_m
        && t.is_finite()
        && t > 1e6
    {
        errs.push(FieldError::new(
            "planner.goal_tolerance_m",
            format!("must be at most 1e6 metres for hybrid-astar (got {t})"),
        ));
    }
    if p.smoothing_or(Smoothing::None) != Smoothing::None {
        errs.push(FieldError::new(
            "planner.smoothing",
            "applies only to grid and RRT-family planners; hybrid-astar paths are already curvature-bounded",
        ));
    }
    if let Some(b) = p.heading_bins
        && !(4..=360).contains(&b)
    {
        errs.push(FieldError::new(
            "planner.heading_bins",
            format!("must lie in [4, 360] (got {b})"),
        ));
    }
    match (p.goal_heading, p.goal_heading_deg) {
        (Some(GoalHeading::Forward | GoalHeading::Bidirectional), None) => {
            errs.push(FieldError::new(
                "planner.goal_heading_deg",
                "is required when goal_heading is forward or bidirectional",
            ))
        }
        (Some(GoalHeading::Any), Some(_)) => errs.push(FieldError::new(
            "planner.goal_heading_deg",
            "must be left out when goal_heading is any",
        )),
        _ => {}
    }
    // (field, value, lowest, highest, what a valid value is)
    #[rustfmt::skip]
    let ranges: [(&str, Option<f64>, f64, f64, &str); 12] = [
        ("planner.min_turning_radius_m", p.min_turning_radius_m, 0.01, 1000.0, "a finite number in [0.01, 1000] metres"),
        ("planner.start_heading_deg", p.start_heading_deg, -1e6, 1e6, "a finite angle in degrees"),
        ("planner.goal_heading_deg", p.goal_heading_deg, -1e6, 1e6, "a finite angle in degrees"),
        ("planner.goal_heading_tolerance_deg", p.goal_heading_tolerance_deg, 0.0, 180.0, "in [0, 180] degrees"),
        ("planner.non_straight_penalty", p.non_straight_penalty, 1.0, 1e6, "a finite number >= 1"),
        ("planner.change_penalty", p.change_penalty, 0.0, 1e6, "a finite number >= 0"),
        ("planner.reverse_penalty", p.reverse_penalty, 1.0, 1e6, "a finite number >= 1"),
        ("planner.point_turn_penalty", p.point_turn_penalty, 0.0, 1e6, "a finite number >= 0 (cost per radian)"),
        ("planner.analytic_expansion_ratio", p.analytic_expansion_ratio, f64::MIN_POSITIVE, 1e6, "a finite number > 0"),
        ("planner.analytic_expansion_max_length_m", p.analytic_expansion_max_length_m, 0.0, 1e6, "a finite number >= 0 metres (0 turns analytic expansion off)"),
        ("constraints.max_pitch_deg", c.max_pitch_deg, 0.0, 90.0, "in [0, 90] degrees"),
        ("constraints.max_roll_deg", c.max_roll_deg, 0.0, 90.0, "in [0, 90] degrees"),
    ];
    for (field, v, lo, hi, what) in ranges {
        if let Some(v) = v
            && !(v.is_finite() && (lo..=hi).contains(&v))
        {
            errs.push(FieldError::new(field, format!("must be {what} (got {v})")));
        }
    }
    if let Some(f) = p.footprint {
        let ok = |v: f64| v.is_finite() && (0.0..=MAX_FOOTPRINT_M).contains(&v);
        for (name, v) in [("length_m", f.length_m), ("width_m", f.width_m)] {
            if !ok(v) {
                errs.push(FieldError::new(
                    format!("planner.footprint.{name}"),
                    format!("must be a finite number in [0, {MAX_FOOTPRINT_M}] metres (got {v})"),
                ));
            }
        }
        if ok(f.length_m) && ok(f.width_m) && (f.length_m == 0.0) != (f.width_m == 0.0) {
            errs.push(FieldError::new(
                "planner.footprint",
                "give both sides > 0 for a body, or both 0 for a point",
            ));
        }
    }
    errs
}

/// The exact point of a start or goal: `{x, y}` as given, a cell's centre otherwise.
fn point_of(terrain: &Terrain, loc: Option<&Location>, cell: (usize, usize)) -> [f64; 2] {
    match loc {
        Some(Location {
            x: Some(x),
            y: Some(y),
            ..
        }) => [*x, *y],
        _ => {
            let (x, y) = terrain.grid.xy(cell.0, cell.1);
            [x, y]
        }
    }
}

/// Validates the SE(2) setup against the terrain; `start` and `goal` are the cells
/// [`crate::plan::prepare`] resolved (already checked traversable and open under
/// `overlay`, the job's zones).
pub fn prepare(
    terrain: &Terrain,
    req: &PlanRequest,
    start: (usize, usize),
    goal: (usize, usize),
    overlay: Option<Overlay>,
) -> Result<HybridSetup, Vec<FieldError>> {
    let p = &req.planner;
    let c = &req.constraints;
    let grid = &terrain.grid;
    let bins = p.heading_bins.unwrap_or(DEFAULT_HEADING_BINS);
    let states = grid.len() as u64 * bins as u64 + 1;
    let mut errs = Vec::new();
    if states > MAX_STATES {
        errs.push(FieldError::new(
            "planner.heading_bins",
            format!(
                "{} cells x {bins} heading bins = {states} states exceeds the limit of {MAX_STATES}; use fewer bins or a smaller terrain",
                grid.len()
            ),
        ));
        return Err(errs);
    }
    let body = match p.footprint.filter(|f| !f.is_point()) {
        None => None,
        Some(f) => match FootprintTable::new(f.length_m, f.width_m, grid.cell_size(), bins) {
            Ok(t) => Some(t),
            Err(n) => {
                errs.push(FieldError::new(
                    "planner.footprint",
                    format!(
                        "{} x {} m on cells of {} m with {bins} heading bins needs {n} cell offsets, over the limit of {}; use fewer heading bins or a coarser terrain",
                        f.length_m,
                        f.width_m,
                        grid.cell_size(),
                        footprint::MAX_ENTRIES
                    ),
                ));
                return Err(errs);
            }
        },
    };
    let [sx, sy] = point_of(terrain, req.start.as_ref(), start);
    let [gx, gy] = point_of(terrain, req.goal.as_ref(), goal);
    let start_heading = match p.start_heading_deg {
        Some(d) => wrap_2pi(d.to_radians()),
        None if (gx - sx).hypot(gy - sy) > 0.0 => wrap_2pi((gy - sy).atan2(gx - sx)),
        None => 0.0,
    };
    let goal_mode = p.goal_heading.unwrap_or(if p.goal_heading_deg.is_some() {
        GoalHeading::Forward
    } else {
        GoalHeading::Any
    });
    let goal_heading = wrap_2pi(p.goal_heading_deg.unwrap_or(0.0).to_radians());
    let limits = Limits {
        max_slope_deg: c.max_slope_deg,
        max_step_m: c.max_step_m,
        max_pitch_deg: c.max_pitch_deg.unwrap_or(DEFAULT_MAX_PITCH_DEG),
        max_roll_deg: c.max_roll_deg.unwrap_or(DEFAULT_MAX_ROLL_DEG),
    };
    let ground = Ground::new(terrain, limits)
        .with_zones(overlay.as_ref())
        .with_footprint(body.as_ref());
    let describe = |x: f64, y: f64, th: f64| -> Option<String> {
        match ground.probe(x, y) {
            None => Some(format!(
                "({x}, {y}) m is next to a cell that may not be entered (missing, no normal, steeper than max_slope_deg {}, or closed by a keep-out, the clearance or a layer)",
                limits.max_slope_deg
            )),
            Some(pr) if !ground.tilt_ok(pr.grad, th) => {
                let (pitch, roll) = tilt(pr.grad, th);
                Some(format!(
                    "({x}, {y}) m at heading {:.1} deg has pitch {:.1} / roll {:.1} deg, beyond max_pitch_deg {} / max_roll_deg {}",
                    th.to_degrees(),
                    pitch.to_degrees(),
                    roll.to_degrees(),
                    limits.max_pitch_deg,
                    limits.max_roll_deg
                ))
            }
            Some(_) => ground.body_blocker(x, y, th).map(|i| {
                let (r, c) = grid.cell_of(i);
                let [l, w] = body.as_ref().map_or([0.0; 2], FootprintTable::size);
                format!(
                    "({x}, {y}) m at heading {:.1} deg: the rover's {l} x {w} m footprint (planner.footprint) covers cell ({r},{c}), which may not be entered",
                    th.to_degrees()
                )
            }),
        }
    };
    if let Some(why) = describe(sx, sy, start_heading) {
        errs.push(FieldError::new("start", format!("start {why}")));
    }
    let headings: Vec<f64> = match goal_mode {
        GoalHeading::Forward => vec![goal_heading],
        GoalHeading::Bidirectional => vec![goal_heading, wrap_2pi(goal_heading + PI)],
        GoalHeading::Any => (0..bins).map(|b| b as f64 * TAU / bins as f64).collect(),
    };
    let goal_why: Vec<String> = headings
        .iter()
        .filter_map(|&h| describe(gx, gy, h))
        .collect();
    if goal_why.len() == headings.len() {
        let what = if goal_mode == GoalHeading::Any {
            format!(
                "goal has no heading at which the rover may stand: {}",
                goal_why[0]
            )
        } else {
            format!("goal {}", goal_why[0])
        };
        errs.push(FieldError::new("goal", what));
    }
    if !errs.is_empty() {
        return Err(errs);
    }
    Ok(HybridSetup {
        overlay: overlay.map(Arc::new),
        footprint: body,
        costs: req.path_costs(),
        start_cell: start,
        goal_cell: goal,
        start: [sx, sy, start_heading],
        goal_xy: [gx, gy],
        goal_mode,
        goal_heading,
        pos_tol: p.goal_tolerance_m.unwrap_or(grid.cell_size() / 2.0),
        head_tol: p
            .goal_heading_tolerance_deg
            .map_or(PI / bins as f64, f64::to_radians),
        radius: p
            .min_turning_radius_m
            .unwrap_or(DEFAULT_MIN_TURNING_RADIUS_M),
        bins,
        allow_reverse: p.allow_reverse.unwrap_or(false),
        allow_point_turn: p.allow_point_turn.unwrap_or(false),
        penalties: [
            p.non_straight_penalty
                .unwrap_or(DEFAULT_NON_STRAIGHT_PENALTY),
            p.change_penalty.unwrap_or(DEFAULT_CHANGE_PENALTY),
            p.reverse_penalty.unwrap_or(DEFAULT_REVERSE_PENALTY),
            p.point_turn_penalty.unwrap_or(DEFAULT_POINT_TURN_PENALTY),
        ],
        ratio: p
            .analytic_expansion_ratio
            .unwrap_or(DEFAULT_ANALYTIC_EXPANSION_RATIO),
        max_len: p
            .analytic_expansion_max_length_m
            .unwrap_or(DEFAULT_ANALYTIC_EXPANSION_MAX_LENGTH_M),
        limits,
        normal_weight: req.cost.normal_weight,
        weight: p.weight,
    })
}
