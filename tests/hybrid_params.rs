//! No parameter value makes `hybrid-astar` panic: every combination either plans,
//! fails with a named field, or reports no path / a spent budget.

use proptest::prelude::*;
use rover_planner::plan::GoalHeading;
use rover_planner::plan::{
    Algorithm, Budget, Constraints, Location, PlanError, PlanRequest, PlannerSpec, prepare, solve,
};
use rover_planner::terrain::{Grid, Terrain};
use std::sync::OnceLock;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Cases that got past validation to `solve` (printed with --nocapture).
static SOLVED: AtomicUsize = AtomicUsize::new(0);

fn terrain() -> &'static Terrain {
    static T: OnceLock<Terrain> = OnceLock::new();
    T.get_or_init(|| {
        let mut g = Grid::from_fn(30, 30, 0.2, [0.0, 0.0], |x, y| {
            0.3 * (x * 0.7).sin() * (y * 0.5).cos()
        })
        .unwrap();
        for i in [100, 101, 130, 131, 400] {
            g.set_missing(i);
        }
        Terrain::new(g)
    })
}

/// Mostly values in `sane`, sometimes anything at all.
fn f(sane: std::ops::Range<f64>) -> impl Strategy<Value = f64> {
    prop_oneof![
        1 => prop_oneof![
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(f64::NEG_INFINITY),
            Just(0.0),
            Just(-0.0),
            Just(1e-300),
            Just(1e300),
            -1e3..1e3f64,
        ],
        8 => sane,
    ]
}

fn opt<T: std::fmt::Debug + Clone>(
    s: impl Strategy<Value = T>,
) -> impl Strategy<Value = Option<T>> {
    prop_oneof![Just(None), s.prop_map(Some)]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]
    #[test]
    fn no_parameter_panics(
        radius in opt(f(0.05..3.0)),
        bins in opt(prop_oneof![1 => prop_oneof![Just(0u32), Just(3), Just(361), Just(u32::MAX)], 8 => 4..=120u32]),
        reverse in opt(any::<bool>()),
        turn in opt(any::<bool>()),
        start_h in opt(f(-720.0..720.0)),
        goal_h in opt(f(-720.0..720.0)),
        mode in opt(prop_oneof![Just(GoalHeading::Any), Just(GoalHeading::Forward), Just(GoalHeading::Bidirectional)]),
        tols in (opt(f(0.0..1.0)), opt(f(0.0..180.0))),
        pens in (opt(f(1.0..3.0)), opt(f(0.0..2.0)), opt(f(1.0..3.0)), opt(f(0.0..3.0))),
        analytic in (opt(f(0.1..10.0)), opt(f(0.0..6.0))),
        tilt in (opt(f(0.0..90.0)), opt(f(0.0..90.0))),
        ends in (0.0..6.0f64, 0.0..6.0f64, 0.0..6.0f64, 0.0..6.0f64),
    ) {
        let req = PlanRequest {
            start: Some(Location { x: Some(ends.0), y: Some(ends.1), ..Location::default() }),
            goal: Some(Location { x: Some(ends.2), y: Some(ends.3), ..Location::default() }),
            planner: PlannerSpec {
                algorithm: Algorithm::HybridAstar,
                min_turning_radius_m: radius,
                heading_bins: bins,
                allow_reverse: reverse,
                allow_point_turn: turn,
                start_heading_deg: start_h,
                goal_heading_deg: goal_h,
                goal_heading: mode,
                goal_tolerance_m: tols.0,
                goal_heading_tolerance_deg: tols.1,
                non_straight_penalty: pens.0,
                change_penalty: pens.1,
                reverse_penalty: pens.2,
                point_turn_penalty: pens.3,
                analytic_expansion_ratio: analytic.0,
                analytic_expansion_max_length_m: analytic.1,
                ..PlannerSpec::default()
            },
            constraints: Constraints { max_pitch_deg: tilt.0, max_roll_deg: tilt.1, ..Constraints::default() },
            waypoints: 10,
            ..PlanRequest::default()
        };
        let t = terrain();
        match prepare(t, &req) {
            Err(PlanError::Invalid(errs)) => {
                prop_assert!(!errs.is_empty());
                for e in errs {
                    prop_assert!(
                        e.field.starts_with("planner.") || e.field.starts_with("constraints.")
                            || e.field == "start" || e.field == "goal",
                        "{e:?}"
                    );
                }
            }
            Err(e) => prop_assert!(false, "prepare: {e:?}"),
            Ok(p) => {
                let n = SOLVED.fetch_add(1, Ordering::Relaxed) + 1;
                if n.is_multiple_of(50) {
                    eprintln!("{n} cases reached solve");
                }
                let budget = Budget { max_expansions: Some(3000), ..Budget::default() };
                match solve(t, &p, req.waypoints, &budget) {
                    Ok(out) => {
                        let poses = out.poses.unwrap();
                        prop_assert!(!poses.is_empty());
                        prop_assert!(poses.iter().all(|q| q.x.is_finite() && q.y.is_finite() && q.heading_deg.is_finite()));
                        prop_assert!(out.path.cost.is_finite());
                    }
                    Err(PlanError::NoPath { .. } | PlanError::Stopped { .. }) => {}
                    Err(e) => prop_assert!(false, "solve: {e:?}"),
                }
            }
        }
    }
}
