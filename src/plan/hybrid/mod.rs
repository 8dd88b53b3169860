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
//! Speed: on Nav2's 384 x 384 open case (`benches/hybrid.rs`) a plan takes a few
//! milliseconds (2.5-10 ms of CPU on flat ground, cold or warm heuristic cache). On
//! rolling ground the 2-D distances and the SE(2) costs can differ by tiny amounts in
//! a way that leaves near-flat plateaus of f for the search to fill across 72
//! headings (one bench query: 17k expansions instead of 1-2k, ~50 ms);
//! `planner.weight` 1.02 removes them for a path costlier by well under 1% (~3 ms).

pub mod curve;
pub mod dubins;
pub mod ground;
pub mod heuristic;
pub mod primitives;
pub mod reeds_shepp;
pub mod space;

use super::request::{Algorithm, Location};
use super::search::{self, Budget, Outcome, SearchSpace as _, Settings};
use super::trajectory;
use super::{Endpoint, PathOut, PlanError, PlanOutput, PlanRequest, PlanStats, StopReason};
use crate::field::FieldError;
use crate::terrain::Terrain;
use curve::{wrap_2pi, wrap_pi};
use ground::{Ground, Limits, tilt};
use primitives::{Kind, Motion};
use serde::{Deserialize, Serialize};
use space::{Config, END_CURVE, END_TURN, Goal, HybridSpace, Node, Penalties, START};
use std::f64::consts::{PI, TAU};
use std::time::Instant;
use utoipa::ToSchema;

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

/// Which final headings are acceptable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "kebab-case")]
pub enum GoalHeading {
    /// Any heading (the default without `goal_heading_deg`).
    Any,
    /// `goal_heading_deg` within the tolerance (the default with it).
    Forward,
    /// `goal_heading_deg` or its opposite.
    Bidirectional,
}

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
}

/// A validated SE(2) problem.
#[derive(Debug, Clone, PartialEq)]
pub struct HybridProblem {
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
}

/// Checks the SE(2) parameters that do not depend on the terrain, and that none is
/// given to an algorithm that would ignore it.
pub fn validate_params(req: &PlanRequest) -> Vec<FieldError> {
    let p = &req.planner;
    let c = &req.constraints;
    let mut errs = Vec::new();
    // `min_turning_radius_m` and `goal_tolerance_m` are shared with other planners.
    let given: [(&str, bool); 13] = [
        ("allow_reverse", p.allow_reverse.is_some()),
        ("allow_point_turn", p.allow_point_turn.is_some()),
        ("heading_bins", p.heading_bins.is_some()),
        ("start_heading_deg", p.start_heading_deg.is_some()),
        ("goal_heading_deg", p.goal_heading_deg.is_some()),
        ("goal_heading", p.goal_heading.is_some()),
        (
            "goal_heading_tolerance_deg",
            p.goal_heading_tolerance_deg.is_some(),
        ),
        ("non_straight_penalty", p.non_straight_penalty.is_some()),
        ("change_penalty", p.change_penalty.is_some()),
        ("reverse_penalty", p.reverse_penalty.is_some()),
        ("point_turn_penalty", p.point_turn_penalty.is_some()),
        (
            "analytic_expansion_ratio",
            p.analytic_expansion_ratio.is_some(),
        ),
        (
            "analytic_expansion_max_length_m",
            p.analytic_expansion_max_length_m.is_some(),
        ),
    ];
    if p.algorithm != Algorithm::HybridAstar {
        for (name, set) in given {
            if set {
                errs.push(FieldError::new(
                    format!("planner.{name}"),
                    "applies only to algorithm hybrid-astar",
                ));
            }
        }
        let grid = matches!(
            p.algorithm,
            Algorithm::Astar | Algorithm::Dijkstra | Algorithm::ThesisAstar
        );
        for (name, set) in [
            ("max_pitch_deg", c.max_pitch_deg.is_some()),
            ("max_roll_deg", c.max_roll_deg.is_some()),
        ] {
            if grid && set {
                errs.push(FieldError::new(
                    format!("constraints.{name}"),
                    "grid paths have no heading to evaluate it at; it is enforced by hybrid-astar",
                ));
            }
        }
        return errs;
    }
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
    if p.smoothing != crate::plan::grid::Smoothing::None {
        errs.push(FieldError::new(
            "planner.smoothing",
            "applies only to grid planners; hybrid-astar paths are already curvature-bounded",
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

/// Validates the SE(2) problem against the terrain; `start` and `goal` are the cells
/// [`crate::plan::prepare`] resolved (already checked traversable).
pub fn prepare(
    terrain: &Terrain,
    req: &PlanRequest,
    start: (usize, usize),
    goal: (usize, usize),
) -> Result<HybridProblem, Vec<FieldError>> {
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
    let ground = Ground::new(terrain, limits);
    let describe = |x: f64, y: f64, th: f64| -> Option<String> {
        match ground.probe(x, y) {
            None => Some(format!(
                "({x}, {y}) m is next to a cell that may not be entered (missing, no normal or steeper than max_slope_deg {})",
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
            Some(_) => None,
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
    Ok(HybridProblem {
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

/// One sample of the rebuilt path, before the terrain is read at it.
struct Sample {
    pose: [f64; 3],
    kappa: f64,
    kind: Kind,
}

fn direction(kind: Kind) -> Direction {
    match kind {
        Kind::Forward => Direction::Forward,
        Kind::Reverse => Direction::Reverse,
        Kind::TurnInPlace => Direction::TurnInPlace,
    }
}

/// Plans a prepared SE(2) problem and builds the result body.
pub fn solve(
    terrain: &Terrain,
    hp: &HybridProblem,
    waypoints: usize,
    budget: &Budget,
) -> Result<PlanOutput, PlanError> {
    let t0 = Instant::now();
    let s = terrain.grid.cell_size();
    let ds_max = MAX_POSE_SPACING_M.min(s / 2.0);
    let spec = primitives::Spec {
        min_turning_radius_m: hp.radius,
        heading_bins: hp.bins,
        allow_reverse: hp.allow_reverse,
        allow_point_turn: hp.allow_point_turn,
    };
    let motions = primitives::table(&spec, s, ds_max);
    let mut targets = [0.0; 2];
    let n_targets = match hp.goal_mode {
        GoalHeading::Any => 0,
        GoalHeading::Forward => {
            targets[0] = hp.goal_heading;
            1
        }
        GoalHeading::Bidirectional => {
            targets = [hp.goal_heading, wrap_2pi(hp.goal_heading + PI)];
            2
        }
    };
    let goal = Goal {
        x: hp.goal_xy[0],
        y: hp.goal_xy[1],
        targets,
        n_targets,
        pos_tol: hp.pos_tol,
        head_tol: hp.head_tol,
    };
    // Cells whose centre is this close may hold the end of a path within tolerance.
    let region = hp.pos_tol + s * std::f64::consts::FRAC_1_SQRT_2;
    let start_cell = terrain
        .grid
        .nearest_cell(hp.start[0], hp.start[1])
        .map_or(0, |(r, c)| terrain.grid.index(r, c) as u32);
    let key = heuristic::Key::new(
        &terrain.id,
        hp.goal_xy,
        region,
        &hp.limits,
        hp.normal_weight,
        start_cell,
    );
    // The cached search brings the traversability mask it was built with.
    let cached = heuristic::take(&key);
    let mask = match &cached {
        Some(d) => d.mask.clone(),
        None => ground::mask(terrain, hp.limits.max_slope_deg),
    };
    let ground = Ground::with_mask(terrain, hp.limits, mask);
    let (dist, cache) = match cached {
        Some(d) => (d, CacheUse::Hit),
        None => {
            let d =
                heuristic::Dist2d::new(key, &ground, hp.goal_xy, region, hp.normal_weight, budget)
                    .map_err(|reason: StopReason| PlanError::Stopped {
                        reason,
                        expanded: 0,
                    })?;
            (d, CacheUse::Miss)
        }
    };
    let [ns, ch, rv, pt] = hp.penalties;
    let space = HybridSpace::new(
        ground,
        Config {
            motions,
            bins: hp.bins,
            radius: hp.radius,
            reverse: hp.allow_reverse,
            point_turn: hp.allow_point_turn,
            penalties: Penalties {
                non_straight: ns,
                change: ch,
                reverse: rv,
                point_turn: pt,
            },
            normal_weight: hp.normal_weight,
            ratio: hp.ratio,
            max_len: hp.max_len,
            ds_max,
            goal,
        },
        dist,
    );
    let start_cell = space.ground.cell_at(hp.start[0], hp.start[1]);
    let start_state = space.state(start_cell, hp.start[2]);
    let start_node = Node {
        pose: hp.start,
        motion: START,
        end: 0,
    };
    let no_path = |detail: String, expanded: u64| PlanError::NoPath {
        detail,
        expanded,
        report: None,
    };
    let limits_text = format!(
        "max_slope_deg {}, max_pitch_deg {}, max_roll_deg {}{}",
        hp.limits.max_slope_deg,
        hp.limits.max_pitch_deg,
        hp.limits.max_roll_deg,
        hp.limits
            .max_step_m
            .map(|m| format!(", max_step_m {m}"))
            .unwrap_or_default()
    );
    if !space.heuristic(start_state, &start_node).is_finite() {
        let settled = space.settled_cells();
        heuristic::put(space.into_dist());
        return Err(no_path(
            format!(
                "no path from start ({}, {}) m to within {} m of goal ({}, {}) m under {limits_text}: not even a grid path joins them (the {settled} cells connected to the goal region do not include the start's)",
                hp.start[0], hp.start[1], hp.pos_tol, hp.goal_xy[0], hp.goal_xy[1]
            ),
            0,
        ));
    }
    let report = search::best_first(
        &space,
        start_state,
        start_node,
        // max(2-D distance, curve length) is not consistent: the binary heap.
        Settings {
            weight: hp.weight,
            consistent: false,
        },
        budget,
    );
    let (path, search_cost) = match &report.outcome {
        Outcome::Found { path, cost } => (path.clone(), *cost),
        Outcome::Exhausted => {
            heuristic::put(space.into_dist());
            return Err(no_path(
                format!(
                    "no kinematically feasible path from start ({}, {}) m to within {} m of goal ({}, {}) m with min_turning_radius_m {}{}{} under {limits_text}: all {} reachable (cell, heading) states were searched",
                    hp.start[0],
                    hp.start[1],
                    hp.pos_tol,
                    hp.goal_xy[0],
                    hp.goal_xy[1],
                    hp.radius,
                    if hp.allow_reverse {
                        ", reverse"
                    } else {
                        ", no reverse"
                    },
                    if hp.allow_point_turn {
                        ", point turns"
                    } else {
                        ", no point turns"
                    },
                    report.reached_count()
                ),
                report.expanded,
            ));
        }
        Outcome::Stopped(reason) => {
            heuristic::put(space.into_dist());
            return Err(PlanError::Stopped {
                reason: *reason,
                expanded: report.expanded,
            });
        }
    };

    // Rebuild the path from the stored poses and motion ids, with the same sampler
    // the search checked.
    let nodes = &report.path_payloads();
    let mut samples = vec![Sample {
        pose: hp.start,
        kappa: 0.0,
        kind: Kind::Forward,
    }];
    let mut plain_cost = 0.0;
    let mut ends_with_curve = false;
    for (i, node) in nodes.iter().enumerate().skip(1) {
        let from = nodes[i - 1].pose;
        let Some(here) = space.ground.probe(from[0], from[1]) else {
            break;
        };
        let mut sink = |p: [f64; 3], m: &Motion| {
            samples.push(Sample {
                pose: p,
                kappa: m.kappa,
                kind: m.kind,
            })
        };
        // The search drove each of these from the same stored pose, so redoing it
        // succeeds by construction.
        let redone = if path[i] == space.terminal {
            match node.end {
                END_TURN => {
                    let m = Motion::turn(wrap_pi(node.pose[2] - from[2]));
                    space.drive(from, here, &m, &mut sink).is_some()
                }
                END_CURVE => {
                    ends_with_curve = true;
                    space
                        .curve(from, node.pose)
                        .and_then(|c| space.drive_curve(from, here, &c, 0, node.pose, &mut sink))
                        .map(|(_, plain)| plain_cost += plain)
                        .is_some()
                }
                _ => true,
            }
        } else {
            space
                .cfg
                .motions
                .get(node.motion as usize)
                .and_then(|m| space.drive(from, here, m, &mut sink))
                .map(|(_, c, _)| plain_cost += c)
                .is_some()
        };
        debug_assert!(redone, "step {i} of the path could not be driven again");
    }
    if samples.len() > 1 {
        samples[0].kind = samples[1].kind;
    }

    let mut poses = Vec::with_capacity(samples.len());
    let mut travelled = 0.0;
    let mut prev: Option<[f64; 3]> = None;
    for smp in &samples {
        let [x, y, th] = smp.pose;
        if let Some(p) = prev {
            travelled += (x - p[0]).hypot(y - p[1]);
        }
        prev = Some(smp.pose);
        let (z, pitch, roll) = match space.ground.probe(x, y) {
            Some(pr) => {
                let (pitch, roll) = tilt(pr.grad, th);
                (pr.z, pitch.to_degrees(), roll.to_degrees())
            }
            None => {
                let (r, c) = terrain.grid.cell_of(space.ground.cell_at(x, y) as usize);
                (terrain.grid.height(r, c).unwrap_or(0.0), 0.0, 0.0)
            }
        };
        poses.push(Pose {
            x,
            y,
            z,
            heading_deg: wrap_2pi(th).to_degrees(),
            curvature: smp.kappa,
            direction: direction(smp.kind),
            s_m: travelled,
            pitch_deg: pitch,
            roll_deg: roll,
        });
    }
    let mut points: Vec<[f64; 3]> = Vec::with_capacity(poses.len());
    for p in &poses {
        if points.last().is_none_or(|q| q[0] != p.x || q[1] != p.y) {
            points.push([p.x, p.y, p.z]);
        }
    }
    let moving: Vec<Direction> = poses
        .iter()
        .map(|p| p.direction)
        .filter(|d| *d != Direction::TurnInPlace)
        .collect();
    let cusps = moving.windows(2).filter(|w| w[0] != w[1]).count();
    let point_turns = poses
        .windows(2)
        .filter(|w| {
            w[1].direction == Direction::TurnInPlace && w[0].direction != Direction::TurnInPlace
        })
        .count()
        + usize::from(
            poses
                .first()
                .is_some_and(|p| p.direction == Direction::TurnInPlace),
        );

    let traj = trajectory::from_points(terrain, points, waypoints);
    let stats = HybridStats {
        heading_bins: hp.bins,
        min_turning_radius_m: hp.radius,
        primitives: space.cfg.motions.len(),
        search_cost,
        analytic_attempts: space.attempts.get(),
        ends_with_curve,
        heuristic_cache: cache,
        heuristic_cells_settled: space.settled_cells(),
        states_reached: report.reached_count() as u64,
        cusps,
        point_turns,
    };
    let endpoint = |x: f64, y: f64| {
        let (row, col) = terrain.grid.cell_of(space.ground.cell_at(x, y) as usize);
        let z = space
            .ground
            .probe(x, y)
            .map_or_else(|| terrain.grid.height(row, col).unwrap_or(0.0), |p| p.z);
        Endpoint { row, col, x, y, z }
    };
    let start = endpoint(hp.start[0], hp.start[1]);
    let goal = endpoint(hp.goal_xy[0], hp.goal_xy[1]);
    heuristic::put(space.into_dist());
    let path_stats = trajectory::path_stats(terrain, &traj.points);
    Ok(PlanOutput {
        path: PathOut {
            cells: Vec::new(),
            points: traj.points,
            cost: plain_cost,
            length_m: traj.length_2d_m,
            length_3d_m: traj.length_3d_m,
            optimal: false,
            suboptimality_bound: None,
        },
        waypoints: traj.waypoints,
        start,
        goal,
        stats: PlanStats {
            expanded: report.expanded,
            plan_ms: t0.elapsed().as_secs_f64() * 1e3,
            algorithm: Algorithm::HybridAstar,
            connectivity: 8,
            bidirectional: false,
        },
        path_stats,
        legs: Vec::new(),
        smoothing: None,
        sampling: None,
        poses: Some(poses),
        hybrid: Some(stats),
    })
}

/// Empties the cache of 2-D heuristics (for benchmarks of cold plans).
pub fn clear_heuristic_cache() {
    heuristic::clear();
}
