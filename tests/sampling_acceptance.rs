//! Issue 5's acceptance for the sampling planners: thesis RRT semantics, seeded
//! reproducibility on any pool, RRT* approaching the grid A* optimum, every returned
//! edge valid under an independent check, smoothing never worse, failures that name
//! the limit, parameter validation.

mod sampling_support;

use rover_planner::plan::sampling::{SamplingParams, SamplingStop};
use rover_planner::plan::{self, Algorithm, Budget, PlanError, StopReason};
use rover_planner::terrain::{Grid, Terrain};
use sampling_support::*;
use std::time::{Duration, Instant};

const ALL: [Algorithm; 4] = [
    Algorithm::Rrt,
    Algorithm::RrtStar,
    Algorithm::InformedRrtStar,
    Algorithm::ThetaRrt,
];

/// The rough test terrain: 100 x 100 cells of 0.5 m, a tenth of them steeper than
/// 30 deg in scattered patches, plus a block of missing cells.
fn rough() -> Terrain {
    rough_terrain(100, 0.5, 2, 2.0)
}

fn req(alg: Algorithm, iterations: Option<u64>) -> plan::PlanRequest {
    let mut r = request(alg, (99, 99));
    r.planner.max_iterations = iterations;
    r
}

/// Budget small enough for debug builds: the thesis's 10,000 for the single-query
/// planners, fewer for the optimising ones.
fn quick(alg: Algorithm) -> Option<u64> {
    match alg {
        Algorithm::RrtStar | Algorithm::InformedRrtStar => Some(3000),
        _ => None,
    }
}

fn check_for(alg: Algorithm) -> Check {
    Check {
        // Only `rrt` has the thesis's turn limit by default.
        max_turn_deg: (alg == Algorithm::Rrt).then_some(40.0),
        ..Check::thesis()
    }
}

#[test]
fn rrt_defaults_are_the_thesis_inputs_and_its_tree_obeys_them() {
    let p = SamplingParams::resolve(&req(Algorithm::Rrt, None)).unwrap();
    assert_eq!(
        (
            p.seed,
            p.max_iterations,
            p.step,
            p.goal_bias,
            p.max_turn_deg,
            p.max_height_step
        ),
        (42, 10_000, 1.0, 0.3, 40.0, 1.5)
    );
    assert_eq!(p.goal_tolerance, 1.0);
    let star = SamplingParams::resolve(&req(Algorithm::RrtStar, None)).unwrap();
    assert_eq!((star.goal_bias, star.max_turn_deg), (0.05, 180.0));
    let mut timed = req(Algorithm::RrtStar, None);
    timed.planner.time_limit_ms = Some(100);
    assert!(SamplingParams::resolve(&timed).unwrap().max_iterations > 1_000_000);
    assert!(SamplingParams::resolve(&req(Algorithm::Astar, None)).is_none());

    let t = thesis_terrain();
    let mut r = req(Algorithm::Rrt, None);
    r.planner.return_tree = Some(true);
    r.planner.smooth = Some(false);
    let out = plan_req(&t, &r).unwrap();
    let sm = out.sampling.as_ref().unwrap();
    assert_eq!(sm.stop, SamplingStop::GoalReached);
    assert!(sm.iterations <= 10_000);
    let tree = sm.tree.as_ref().unwrap();
    assert_eq!(tree.points.len() as u64, sm.tree_size);
    assert_eq!(tree.parent[0], None);
    for (i, p) in tree.parent.iter().enumerate().skip(1) {
        let p = p.unwrap() as usize;
        let (a, b) = (tree.points[p], tree.points[i]);
        // The thesis's steer: always exactly one step.
        let d = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        assert!((d - 1.0).abs() < 1e-9, "edge {p}->{i} is {d} m");
        assert!((b[2] - a[2]).abs() <= 1.5);
        if let Some(g) = tree.parent[p] {
            let o = tree.points[g as usize];
            let (u, v) = ([a[0] - o[0], a[1] - o[1]], [b[0] - a[0], b[1] - a[1]]);
            let cos = (u[0] * v[0] + u[1] * v[1]) / (u[0].hypot(u[1]) * v[0].hypot(v[1]));
            assert!(cos >= 40f64.to_radians().cos() - 1e-12);
        }
    }
    // Unsmoothed, the path is the tree's branch plus the final edge to the goal.
    let v = &sm.vertices;
    for w in v[..v.len() - 1].windows(2) {
        assert!(((w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]) - 1.0).abs() < 1e-9);
    }
    check_for(Algorithm::Rrt).path(&t, &out).unwrap();
}

#[test]
fn same_seed_same_path_bit_for_bit_on_any_pool_other_seeds_differ() {
    let t = thesis_terrain();
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    let (one, four) = (pool(1), pool(4));
    for alg in ALL {
        let r = req(alg, quick(alg));
        let a = fingerprint(&plan_req(&t, &r).unwrap());
        let b = fingerprint(&one.install(|| plan_req(&t, &r)).unwrap());
        let c = fingerprint(&four.install(|| plan_req(&t, &r)).unwrap());
        assert!(a == b && b == c, "{alg:?} differs between runs or pools");
        let mut other = r.clone();
        other.planner.seed = Some(43);
        let d = fingerprint(&plan_req(&t, &other).unwrap());
        assert_ne!(a, d, "{alg:?}: seeds 42 and 43 gave the same plan");
    }
}

/// RRT*'s raw (unsmoothed) cost never rises with the budget (the same seed replays
/// the same prefix), ends within 10 % of grid A*'s optimum, and smoothing brings it
/// closer. The 8-connected optimum is an upper bound on the continuous one, so RRT*
/// may end below it, but not by more than the 8-connected detour (< 8.3 %).
fn approaches_astar(t: &Terrain, alg: Algorithm) {
    let astar = plan_req(t, &req(Algorithm::Astar, None)).unwrap().path.cost;
    let mut last = f64::INFINITY;
    let mut smoothed = f64::INFINITY;
    for n in [1_000, 4_000, 16_000] {
        let out = match plan_req(t, &req(alg, Some(n))) {
            Err(PlanError::BudgetExhausted { .. }) if n < 16_000 => continue,
            other => other.unwrap(),
        };
        let sm = out.sampling.as_ref().unwrap();
        assert!(
            sm.raw_cost <= last,
            "{alg:?}: {} after {n} > {last}",
            sm.raw_cost
        );
        assert!(out.path.cost <= sm.raw_cost);
        last = sm.raw_cost;
        smoothed = out.path.cost;
        let c = Check {
            max_turn_deg: None,
            ..Check::thesis()
        }
        .path(t, &out)
        .unwrap();
        assert!((c / out.path.cost - 1.0).abs() < 2e-3);
        // The anytime curve is monotone and ends at the raw cost.
        let h = &sm.cost_history;
        assert!(
            h.windows(2)
                .all(|w| w[1].cost < w[0].cost && w[1].iteration > w[0].iteration)
        );
        assert_eq!(h.last().unwrap().cost, sm.raw_cost);
        assert_eq!(sm.first_solution_iteration, Some(h[0].iteration));
    }
    assert!(last <= 1.10 * astar, "{alg:?}: raw {last} vs A* {astar}");
    assert!(
        smoothed <= 1.03 * astar,
        "{alg:?}: smoothed {smoothed} vs A* {astar}"
    );
    assert!(
        smoothed >= astar / 1.0824 - 1e-9,
        "{alg:?}: {smoothed} below the 8-connected bound of {astar}"
    );
}

#[test]
fn rrt_star_approaches_the_astar_optimum_on_the_thesis_preset() {
    let t = thesis_terrain();
    approaches_astar(&t, Algorithm::RrtStar);
    approaches_astar(&t, Algorithm::InformedRrtStar);
}

#[test]
fn rrt_star_approaches_the_astar_optimum_on_rough_terrain() {
    let t = rough();
    approaches_astar(&t, Algorithm::RrtStar);
    approaches_astar(&t, Algorithm::InformedRrtStar);
}

#[test]
fn every_path_passes_an_independent_check_and_smoothing_never_hurts() {
    for (name, t) in [("thesis", thesis_terrain()), ("rough", rough())] {
        for alg in ALL {
            let mut r = req(alg, quick(alg));
            // The thesis's RRT, turn-limited with full steps, does not get through the
            // rough patches in 10,000 iterations; without the turn limit it does.
            let turn_free = name == "rough" && alg == Algorithm::Rrt;
            if turn_free {
                r.planner.max_turn_deg = Some(180.0);
            }
            r.planner.smooth = Some(false);
            let raw = plan_req(&t, &r).unwrap_or_else(|e| panic!("{name} {alg:?}: {e:?}"));
            r.planner.smooth = Some(true);
            let smooth = plan_req(&t, &r).unwrap();
            let (rs, ss) = (
                raw.sampling.as_ref().unwrap(),
                smooth.sampling.as_ref().unwrap(),
            );
            assert_eq!(raw.path.cost, rs.raw_cost);
            assert_eq!(
                rs.raw_cost, ss.raw_cost,
                "{name} {alg:?}: smoothing changed the search"
            );
            assert!(
                smooth.path.cost <= raw.path.cost,
                "{name} {alg:?}: smoothing made it worse"
            );
            for out in [&raw, &smooth] {
                let check = if turn_free {
                    check_for(Algorithm::RrtStar)
                } else {
                    check_for(alg)
                };
                let c = check
                    .path(&t, out)
                    .unwrap_or_else(|e| panic!("{name} {alg:?}: {e}"));
                assert!(
                    (c / out.path.cost - 1.0).abs() < 2e-3,
                    "{name} {alg:?}: independent cost {c} vs {}",
                    out.path.cost
                );
                assert_eq!(out.waypoints.len(), 30);
                assert!(out.waypoints.iter().all(|w| w.slope_deg <= 30.0 + 1e-9));
                let g = out.waypoints.last().unwrap();
                assert_eq!([g.x, g.y], [out.goal.x, out.goal.y]);
                assert!(out.path.cells.is_none() && !out.path.optimal);
            }
        }
    }
}

#[test]
fn theta_rrt_keeps_its_turning_radius_and_follows_a_guide() {
    let t = thesis_terrain();
    for smooth in [false, true] {
        let mut r = req(Algorithm::ThetaRrt, None);
        r.planner.min_turning_radius_m = Some(2.0);
        r.planner.smooth = Some(smooth);
        let out = plan_req(&t, &r).unwrap();
        let sm = out.sampling.as_ref().unwrap();
        let guide = sm.guide.as_ref().unwrap();
        assert_eq!(guide[0][..2], [out.start.x, out.start.y]);
        assert_eq!(guide.last().unwrap()[..2], [out.goal.x, out.goal.y]);
        let v: Vec<[f64; 2]> = sm.vertices.iter().map(|p| [p[0], p[1]]).collect();
        for w in v.windows(3) {
            let r = plan::sampling::smoothing::circumradius(w[0], w[1], w[2]);
            assert!(r >= 2.0 * 0.99, "radius {r} at {:?}", w[1]);
        }
        check_for(Algorithm::ThetaRrt).path(&t, &out).unwrap();
    }
}

#[test]
fn rrt_star_stops_at_its_time_limit_with_its_best_path() {
    let t = thesis_terrain();
    let mut r = req(Algorithm::RrtStar, None);
    r.planner.time_limit_ms = Some(300);
    let prepared = plan::prepare(&t, &r).unwrap();
    let budget = Budget {
        deadline: Some(Instant::now() + Duration::from_millis(300)),
        ..Budget::default()
    };
    let out = plan::solve(&t, &prepared, 30, &budget).unwrap();
    let sm = out.sampling.as_ref().unwrap();
    assert_eq!(sm.stop, SamplingStop::TimeLimit);
    assert!(sm.iterations > sm.first_solution_iteration.unwrap());
    assert!(sm.time_to_first_solution_ms.unwrap() <= out.stats.plan_ms);
    let cancelled = Budget::default();
    cancelled.cancel.cancel();
    assert!(matches!(
        plan::solve(&t, &prepared, 30, &cancelled),
        Err(PlanError::Stopped {
            reason: StopReason::Cancelled,
            ..
        })
    ));
}

/// A band across the grid that no edge may cross: the failure says which limit
/// refused the extensions.
#[test]
fn a_failure_names_the_limit_that_rejected_most_extensions() {
    let wall = |missing: bool| {
        let g = Grid::from_fn(40, 40, 0.5, [0.0, 0.0], |_, y| {
            if (9.0..10.5).contains(&y) {
                if missing { f64::NAN } else { 3.0 * y }
            } else if y >= 10.5 {
                31.5
            } else {
                0.0
            }
        })
        .unwrap();
        Terrain::new(g)
    };
    for (missing, limit) in [
        (true, "missing cells (nodata or obstacles)"),
        (false, "constraints.max_slope_deg"),
    ] {
        let t = wall(missing);
        for alg in [Algorithm::Rrt, Algorithm::RrtStar, Algorithm::ThetaRrt] {
            let mut r = request(alg, (39, 39));
            r.planner.max_iterations = Some(2000);
            // Left at 40 deg, the turn limit itself rejects most of `rrt`'s extensions
            // here (the message would say so); lift it to see the wall.
            r.planner.max_turn_deg = Some(180.0);
            match plan_req(&t, &r) {
                // Theta*-RRT needs its grid guide first; without one it says so.
                Err(PlanError::NoPath { detail, .. }) if alg == Algorithm::ThetaRrt => {
                    assert!(
                        detail.contains("Theta* guide found no grid path"),
                        "{detail}"
                    );
                }
                Err(PlanError::BudgetExhausted { detail, iterations }) => {
                    assert!(
                        detail.contains(&format!("{limit} rejected most extensions")),
                        "{detail}"
                    );
                    assert_eq!(iterations, 2000, "{detail}");
                }
                other => panic!("{alg:?}: {other:?}"),
            }
        }
    }
}

#[test]
fn bad_parameters_are_refused_with_their_field_names() {
    type Set = fn(&mut plan::PlannerSpec);
    let cases: [(Set, &str); 12] = [
        (|p| p.step_size_m = Some(0.0), "planner.step_size_m"),
        (|p| p.step_size_m = Some(f64::NAN), "planner.step_size_m"),
        (
            |p| p.step_size_m = Some(f64::INFINITY),
            "planner.step_size_m",
        ),
        (|p| p.goal_bias = Some(1.5), "planner.goal_bias"),
        (|p| p.goal_bias = Some(-0.1), "planner.goal_bias"),
        (|p| p.max_turn_deg = Some(181.0), "planner.max_turn_deg"),
        (
            |p| p.max_height_step_m = Some(-1.0),
            "planner.max_height_step_m",
        ),
        (
            |p| p.min_turning_radius_m = Some(-2.0),
            "planner.min_turning_radius_m",
        ),
        (
            |p| p.goal_tolerance_m = Some(0.0),
            "planner.goal_tolerance_m",
        ),
        (
            |p| p.max_iterations = Some(1_000_000_000),
            "planner.max_iterations",
        ),
        (|p| p.max_iterations = Some(0), "planner.max_iterations"),
        (|p| p.time_limit_ms = Some(0), "planner.time_limit_ms"),
    ];
    let t = thesis_terrain();
    for alg in ALL {
        for (set, field) in cases {
            let mut r = req(alg, None);
            set(&mut r.planner);
            let errs = plan::validate_params(&r);
            assert!(
                errs.iter().any(|e| e.field == field),
                "{alg:?} {field}: {errs:?}"
            );
            assert!(matches!(plan_req(&t, &r), Err(PlanError::Invalid(_))));
        }
    }
    // Extremes inside the ranges run (or fail cleanly), never panic.
    for alg in ALL {
        let mut r = req(alg, Some(300));
        r.planner.step_size_m = Some(1e6);
        r.planner.goal_bias = Some(1.0);
        r.planner.max_turn_deg = Some(0.0);
        r.planner.max_height_step_m = Some(0.0);
        r.planner.goal_tolerance_m = Some(1e6);
        r.planner.min_turning_radius_m = Some(1e6);
        let _ = plan_req(&t, &r);
    }
}

/// One smoothing field for every family: `smoothing: none` turns the RRT family's
/// smoothing off as the deprecated `smooth: false` does, the two names must agree,
/// and the grid keeps `none` as its default.
#[test]
fn one_smoothing_field_for_every_family() {
    use rover_planner::plan::Smoothing;
    let t = thesis_terrain();
    let run = |set: fn(&mut plan::PlannerSpec)| {
        let mut r = req(Algorithm::Rrt, None);
        set(&mut r.planner);
        plan_req(&t, &r).unwrap().sampling.unwrap()
    };
    let default = run(|_| {});
    let none = run(|p| p.smoothing = Some(Smoothing::None));
    let old_none = run(|p| p.smooth = Some(false));
    let any = run(|p| p.smoothing = Some(Smoothing::AnyAngle));
    assert!(
        default.smoothing.applied,
        "the RRT family smooths by default"
    );
    // Wall times differ between runs; the seeded path and what smoothing did do not.
    assert_eq!(
        (&any.vertices, &any.smoothing),
        (&default.vertices, &default.smoothing)
    );
    assert!(!none.smoothing.applied);
    assert_eq!(
        (&none.vertices, &none.smoothing),
        (&old_none.vertices, &old_none.smoothing),
        "`smooth: false` is `smoothing: none`"
    );

    let mut clash = req(Algorithm::Rrt, None);
    clash.planner.smoothing = Some(Smoothing::None);
    clash.planner.smooth = Some(true);
    let errs = plan::validate_params(&clash);
    assert!(errs.iter().any(|e| e.field == "planner.smooth"), "{errs:?}");

    let mut grid = req(Algorithm::Astar, None);
    let plain = plan_req(&t, &grid).unwrap();
    assert!(
        plain.smoothing.is_none(),
        "grid planners do not smooth unasked"
    );
    grid.planner.smooth = Some(true);
    let smoothed = plan_req(&t, &grid).unwrap();
    assert!(
        smoothed.smoothing.is_some(),
        "`smooth: true` is `any-angle`"
    );

    let mut hybrid = req(Algorithm::HybridAstar, None);
    hybrid.planner.smooth = Some(true);
    let errs = plan::validate_params(&hybrid);
    assert!(
        errs.iter().any(|e| e.field == "planner.smoothing"),
        "hybrid-astar takes only `none`, under either name: {errs:?}"
    );
}
