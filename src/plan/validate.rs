//! The checks of a plan request that need no terrain, in one walk: the fields every
//! planner reads, then the chosen family's own (`grid`, `sampling`, `hybrid`), then
//! fields given to a family that would ignore them.

use super::hybrid::setup as hybrid;
use super::request::{Algorithm, CostModel, Family, PlanRequest, PlannerSpec, Smoothing};
use super::sampling::setup as sampling;
use crate::field::FieldError;

/// Most waypoints a table may ask for.
pub const MAX_WAYPOINTS: usize = 100_000;
/// Most via points in one mission.
pub const MAX_VIA: usize = 64;

/// The objective's parameters, and the planners that minimise it exactly.
fn objective_checks(req: &PlanRequest) -> Vec<FieldError> {
    let mut errs = Vec::new();
    let c = &req.cost_parameters;
    let (e, t) = (&c.energy, &c.time);
    let ranges = [
        ("cost.energy.mass_kg", e.mass_kg, 0.0, 1e6, false),
        (
            "cost.energy.gravity_m_s2",
            e.gravity_m_s2,
            0.0,
            100.0,
            false,
        ),
        (
            "cost.energy.rolling_resistance",
            e.rolling_resistance,
            0.0,
            2.0,
            true,
        ),
        (
            "cost.energy.drive_efficiency",
            e.drive_efficiency,
            0.0,
            1.0,
            false,
        ),
        (
            "cost.energy.regen_efficiency",
            e.regen_efficiency,
            0.0,
            1.0,
            true,
        ),
        (
            "cost.time.max_speed_m_s",
            t.max_speed_m_s,
            0.0,
            100.0,
            false,
        ),
        (
            "cost.time.min_speed_fraction",
            t.min_speed_fraction,
            0.0,
            1.0,
            false,
        ),
    ];
    for (field, v, lo, hi, lo_in) in ranges {
        let ok = v.is_finite() && (if lo_in { v >= lo } else { v > lo }) && v <= hi;
        if !ok {
            let open = if lo_in { "[" } else { "(" };
            errs.push(FieldError::new(
                field,
                format!("must lie in {open}{lo}, {hi}] (got {v})"),
            ));
        }
    }
    if req.cost.model != CostModel::ReferenceV1 {
        let name = match req.cost.model {
            CostModel::EnergyV1 => "energy-v1",
            _ => "time-v1",
        };
        if !matches!(
            req.planner.algorithm,
            Algorithm::Astar | Algorithm::Dijkstra
        ) {
            errs.push(FieldError::new(
                "cost.model",
                format!(
                    "{name} is planned exactly by the grid planners astar and dijkstra; {:?} minimises reference-v1",
                    req.planner.algorithm
                ),
            ));
        }
        if req.planner.smoothing_or(Smoothing::None) != Smoothing::None {
            errs.push(FieldError::new(
                "planner.smoothing",
                format!("any-angle smoothing keeps shortcuts by their reference-v1 cost; leave it out with {name}"),
            ));
        }
    }
    errs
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
    errs.extend(smoothing_names(p));
    errs.extend(sampling_field_ranges(p));
    match p.algorithm.family() {
        Family::Grid => {}
        Family::Sampling => errs.extend(sampling::validate(req)),
        Family::Hybrid => errs.extend(hybrid::validate(req)),
    }
    errs.extend(foreign_fields(req));
    errs.extend(objective_checks(req));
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

/// `smoothing` and its deprecated spelling `smooth` may both be given only if they agree.
fn smoothing_names(p: &PlannerSpec) -> Option<FieldError> {
    let (Some(s), Some(on)) = (p.smoothing, p.smooth) else {
        return None;
    };
    let same = (s == super::request::Smoothing::AnyAngle) == on;
    (!same).then(|| {
        FieldError::new(
            "planner.smooth",
            "disagrees with planner.smoothing; give only `smoothing` (`smooth` is its deprecated name)",
        )
    })
}

/// Ranges of the RRT-family fields. A value out of range is refused whatever the
/// algorithm: grid planners ignore these fields but should not be sent nonsense.
fn sampling_field_ranges(p: &PlannerSpec) -> Vec<FieldError> {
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
            .filter(|_| p.algorithm != Algorithm::HybridAstar),
        |v| (0.0..=1e6).contains(&v),
        "a finite number in [0, 1e6] metres",
    );
    errs
}

/// Fields of one family given to an algorithm of another, which would ignore them.
fn foreign_fields(req: &PlanRequest) -> Vec<FieldError> {
    let p = &req.planner;
    let c = &req.constraints;
    let mut errs = Vec::new();
    if p.algorithm.family() == Family::Hybrid {
        return errs;
    }
    // `min_turning_radius_m` and `goal_tolerance_m` are shared with other planners.
    let given: [(&str, bool); 14] = [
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
        ("footprint", p.footprint.is_some()),
    ];
    for (name, set) in given {
        if set {
            errs.push(FieldError::new(
                format!("planner.{name}"),
                "applies only to algorithm hybrid-astar",
            ));
        }
    }
    let grid = p.algorithm.family() == Family::Grid;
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
    errs
}
