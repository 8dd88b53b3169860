//! Grid planner products: failure explanations, via points, smoothing, cancellation.

mod cancel_support;

use rover_planner::plan::Smoothing;
use rover_planner::plan::smooth::height_at;
use rover_planner::plan::{
    self, Budget, Constraints, Location, PlanError, PlanRequest, PlannerSpec, StopReason,
};
use rover_planner::terrain::{Grid, Terrain};
use std::time::Instant;

fn req(start: (i64, i64), goal: (i64, i64)) -> PlanRequest {
    PlanRequest {
        start: Some(Location::cell(start.0, start.1)),
        goal: Some(Location::cell(goal.0, goal.1)),
        waypoints: 30,
        ..PlanRequest::default()
    }
}

#[test]
fn an_unreachable_goal_is_explained() {
    // 9 x 9 flat ground; column 4 is a cliff face (steep), rows 0..9, so nothing crosses.
    let grid = Grid::from_fn(
        9,
        9,
        1.0,
        [0.0, 0.0],
        |x, _| if x >= 4.0 { 10.0 } else { 0.0 },
    )
    .unwrap();
    let t = Terrain::new(grid);
    // The two-sided search explains from the start's side too.
    for bidirectional in [false, true] {
        let mut r = req((4, 0), (4, 8));
        r.planner.bidirectional = Some(bidirectional);
        let prepared = plan::prepare(&t, &r).unwrap();
        let err = plan::solve(&t, &prepared, 30, &Budget::default()).unwrap_err();
        let PlanError::NoPath { report, detail, .. } = err else {
            panic!("{err:?}")
        };
        let report = report.expect("grid searches explain themselves");
        // Columns 3 and 4 have the 10 m jump in their central differences: steep.
        // Reachable: columns 0..=2, all 9 rows.
        assert_eq!(report.reachable_cells, 27);
        assert_eq!(report.nearest_cell, [4, 2]);
        assert!((report.nearest_distance_m - 6.0).abs() < 1e-12);
        // Each of the 9 cells in column 2 has 3 refused moves into column 3 (fewer at the edges).
        assert_eq!(report.blocked_by.slope, 9 + 8 + 8);
        assert_eq!(report.blocked_by.step + report.blocked_by.nodata, 0);
        assert!(detail.contains("27 cells are reachable"), "{detail}");
    }
}

#[test]
fn step_limits_and_missing_cells_are_counted_separately() {
    // A 0.4 m terrace at x >= 3 on gentle ground, below the slope limit but over max_step.
    let mut grid = Grid::from_fn(
        5,
        7,
        1.0,
        [0.0, 0.0],
        |x, _| if x >= 3.0 { 0.4 } else { 0.0 },
    )
    .unwrap();
    grid.set_missing(grid.index(0, 2));
    let t = Terrain::new(grid);
    let mut r = req((2, 0), (2, 6));
    r.constraints = Constraints {
        max_slope_deg: 30.0,
        max_step_m: Some(0.3),
        ..Constraints::default()
    };
    let prepared = plan::prepare(&t, &r).unwrap();
    let PlanError::NoPath { report, .. } =
        plan::solve(&t, &prepared, 30, &Budget::default()).unwrap_err()
    else {
        panic!()
    };
    let report = report.unwrap();
    assert!(report.blocked_by.step > 0, "{report:?}");
    assert!(report.blocked_by.nodata > 0, "{report:?}");
}

#[test]
fn via_points_are_visited_in_order_and_legs_add_up() {
    let grid = Grid::from_fn(20, 20, 0.5, [0.0, 0.0], |x, y| {
        0.1 * (x * 0.7).sin() + 0.1 * (y * 0.5).cos()
    })
    .unwrap();
    let t = Terrain::new(grid);
    let mut r = req((0, 0), (19, 19));
    r.via = vec![Location::cell(15, 2), Location::cell(3, 17)];
    let prepared = plan::prepare(&t, &r).unwrap();
    let out = plan::solve(&t, &prepared, 30, &Budget::default()).unwrap();
    assert_eq!(out.legs.len(), 3);
    let sum: f64 = out.legs.iter().map(|l| l.cost).sum();
    assert!((sum - out.path.cost).abs() < 1e-9 * sum);
    for via in [[15, 2], [3, 17]] {
        assert!(
            out.path.grid_cells().contains(&via),
            "{via:?} not on the path"
        );
    }
    let p15 = out
        .path
        .grid_cells()
        .iter()
        .position(|c| *c == [15, 2])
        .unwrap();
    let p3 = out
        .path
        .grid_cells()
        .iter()
        .position(|c| *c == [3, 17])
        .unwrap();
    assert!(p15 < p3);
    // Each leg alone costs what the leg says.
    let leg = plan::prepare(&t, &req((15, 2), (3, 17))).unwrap();
    let alone = plan::solve(&t, &leg, 30, &Budget::default()).unwrap();
    assert!((alone.path.cost - out.legs[1].cost).abs() < 1e-12);
    // A via point on a blocked cell is refused with its index.
    let mut bad = req((0, 0), (19, 19));
    bad.via = vec![Location::cell(40, 0)];
    let PlanError::Invalid(errs) = plan::prepare(&t, &bad).unwrap_err() else {
        panic!()
    };
    assert_eq!(errs[0].field, "via[0]");
}

/// Dense independent check that a polyline never enters a blocked cell.
fn crosses_blocked(t: &Terrain, pts: &[[f64; 3]], blocked: impl Fn(usize, usize) -> bool) -> bool {
    for w in pts.windows(2) {
        for i in 0..=200 {
            let u = i as f64 / 200.0;
            let (x, y) = (
                w[0][0] + u * (w[1][0] - w[0][0]),
                w[0][1] + u * (w[1][1] - w[0][1]),
            );
            if let Some((r, c)) = t.grid.nearest_cell(x, y)
                && blocked(r, c)
            {
                return true;
            }
        }
    }
    false
}

#[test]
fn any_angle_smoothing_shortens_open_paths_and_respects_obstacles() {
    // Flat ground with a block of missing cells in the middle.
    let mut grid = Grid::from_fn(30, 30, 1.0, [0.0, 0.0], |_, _| 0.0).unwrap();
    let blocked = |r: usize, c: usize| (10..20).contains(&r) && (12..16).contains(&c);
    for r in 0..30 {
        for c in 0..30 {
            if blocked(r, c) {
                grid.set_missing(grid.index(r, c));
            }
        }
    }
    let t = Terrain::new(grid);
    let mut r = req((14, 0), (16, 29));
    let plain = plan::solve(&t, &plan::prepare(&t, &r).unwrap(), 30, &Budget::default()).unwrap();
    r.planner = PlannerSpec {
        smoothing: Some(Smoothing::AnyAngle),
        ..PlannerSpec::default()
    };
    let smooth = plan::solve(&t, &plan::prepare(&t, &r).unwrap(), 30, &Budget::default()).unwrap();
    let rep = smooth.smoothing.clone().unwrap();
    assert!(rep.applied && rep.valid);
    assert!(rep.vertices_after < rep.vertices_before);
    assert!(rep.cost_after <= rep.cost_before);
    assert!(
        smooth.path.length_m < plain.path.length_m - 0.5,
        "{} vs {}",
        smooth.path.length_m,
        plain.path.length_m
    );
    assert!(!smooth.path.optimal);
    // Missing cells and their neighbours lose their normals' validity; check the
    // block itself and the one-cell ring whose normals are one-sided but fine.
    assert!(!crosses_blocked(&t, &smooth.path.points, blocked));
    // Points stay on the ground.
    for p in &smooth.path.points {
        assert!((height_at(&t, p[0], p[1]).unwrap() - p[2]).abs() < 1e-9);
    }
    assert_eq!(smooth.path.points.first().unwrap()[..2], [0.0, 14.0]);
    assert_eq!(smooth.path.points.last().unwrap()[..2], [29.0, 16.0]);
}

#[test]
fn a_running_search_stops_soon_after_cancel() {
    let grid = Grid::from_fn(1500, 1500, 0.5, [0.0, 0.0], |x, y| {
        0.3 * (x * 0.05).sin() * (y * 0.04).cos()
    })
    .unwrap();
    let t = Terrain::new(grid);
    for bidirectional in [false, true] {
        let mut r = req((0, 0), (1499, 1499));
        r.planner.algorithm = plan::Algorithm::Dijkstra;
        r.planner.bidirectional = Some(bidirectional);
        let prepared = plan::prepare(&t, &r).unwrap();
        cancel_support::assert_stops_soon_after_cancel(&t, &prepared);
    }
}

#[test]
fn deadlines_and_expansion_limits_stop_the_search() {
    let grid = Grid::from_fn(400, 400, 0.5, [0.0, 0.0], |_, _| 0.0).unwrap();
    let t = Terrain::new(grid);
    for bidirectional in [false, true] {
        let mut r = req((0, 0), (399, 399));
        r.planner.algorithm = plan::Algorithm::Dijkstra;
        r.planner.bidirectional = Some(bidirectional);
        let prepared = plan::prepare(&t, &r).unwrap();
        let budget = Budget {
            max_expansions: Some(5000),
            ..Budget::default()
        };
        assert!(matches!(
            plan::solve(&t, &prepared, 30, &budget),
            Err(PlanError::Stopped {
                reason: StopReason::ExpansionLimit,
                ..
            })
        ));
        let budget = Budget {
            deadline: Some(Instant::now()),
            ..Budget::default()
        };
        assert!(matches!(
            plan::solve(&t, &prepared, 30, &budget),
            Err(PlanError::Stopped {
                reason: StopReason::Deadline,
                ..
            })
        ));
    }
}

/// On ground large enough that both sides search for milliseconds at the same time,
/// with obstacles in the way: the two-sided search returns the one-sided optimum
/// (which `tests/oracle.rs` checks against an independent Dijkstra), and a path that
/// really costs that.
#[test]
fn two_sided_search_agrees_with_the_one_sided_optimum() {
    use rover_planner::terrain::TerrainSpec;
    let spec = TerrainSpec::from_value(serde_json::json!({
        "generator": "fractal", "rows": 257, "cols": 257, "cell_size": 0.5, "seed": 11,
        "obstacles": [
            {"circle": {"x": 40.0, "y": 60.0, "r": 12.0}},
            {"circle": {"x": 90.0, "y": 40.0, "r": 9.0}},
            {"circle": {"x": 70.0, "y": 95.0, "r": 15.0}}
        ]
    }))
    .unwrap();
    let t = Terrain::new(spec.build(usize::MAX).unwrap());
    let ok = |r: usize, c: usize| t.layers.slope_deg(t.grid.index(r, c)) <= 30.0;
    let cells: Vec<(i64, i64)> = (0..257 * 257)
        .step_by(2711)
        .map(|i| (i / 257, i % 257))
        .filter(|&(r, c)| ok(r, c))
        .map(|(r, c)| (r as i64, c as i64))
        .collect();
    assert!(cells.len() >= 12, "{} open cells", cells.len());
    let mut found = 0;
    for (i, &a) in cells.iter().enumerate() {
        let b = cells[(i * 7 + 5) % cells.len()];
        for heuristic in [plan::HeuristicKind::Euclidean, plan::HeuristicKind::Octile] {
            let mut r = req(a, b);
            r.planner.heuristic = heuristic;
            let one = plan::prepare(&t, &r).unwrap();
            r.planner.bidirectional = Some(true);
            let two = plan::prepare(&t, &r).unwrap();
            let one = plan::solve(&t, &one, 30, &Budget::default());
            let two = plan::solve(&t, &two, 30, &Budget::default());
            match (one, two) {
                (Ok(one), Ok(two)) => {
                    let (x, y) = (one.path.cost, two.path.cost);
                    assert!(
                        (x - y).abs() <= 1e-9 * x,
                        "{a:?} -> {b:?} {heuristic:?}: {x} vs {y}"
                    );
                    assert!(two.path.optimal && (two.stats.bidirectional || a == b));
                    assert_eq!(
                        two.path.grid_cells().first(),
                        Some(&[a.0 as usize, a.1 as usize])
                    );
                    assert_eq!(
                        two.path.grid_cells().last(),
                        Some(&[b.0 as usize, b.1 as usize])
                    );
                    // Every step is one move; the cost re-adds from the terrain's layers.
                    let g = &t.grid;
                    let mut sum = 0.0;
                    for w in two.path.grid_cells().windows(2) {
                        let (i, j) = (g.index(w[0][0], w[0][1]), g.index(w[1][0], w[1][1]));
                        let (dr, dc) = (w[0][0].abs_diff(w[1][0]), w[0][1].abs_diff(w[1][1]));
                        assert!(dr <= 1 && dc <= 1 && dr + dc > 0);
                        let d = g.cell_size() * if dr + dc == 2 { 2f64.sqrt() } else { 1.0 };
                        let dz = g.heights()[j] - g.heights()[i];
                        let (na, nb) = (t.layers.normal(i), t.layers.normal(j));
                        let dot = na[0] * nb[0] + na[1] * nb[1] + na[2] * nb[2];
                        sum += (d * d + dz * dz).sqrt() * (2.0 - dot);
                    }
                    assert!((sum - y).abs() <= 1e-9 * y, "re-added {sum} vs {y}");
                    found += 1;
                }
                (Err(PlanError::NoPath { .. }), Err(PlanError::NoPath { .. })) => {}
                (one, two) => panic!(
                    "{a:?} -> {b:?}: {:?} vs {:?}",
                    one.map(|o| o.path.cost),
                    two.map(|o| o.path.cost)
                ),
            }
        }
    }
    assert!(found >= 10, "only {found} pairs connected");
}

#[test]
fn waypoint_table_as_csv() {
    let t = Terrain::new(Grid::from_fn(10, 10, 1.0, [0.0, 0.0], |x, _| 0.2 * x).unwrap());
    let out = plan::solve(
        &t,
        &plan::prepare(&t, &req((0, 0), (9, 9))).unwrap(),
        12,
        &Budget::default(),
    )
    .unwrap();
    let csv = plan::trajectory::waypoints_csv(&out.waypoints);
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 13);
    assert!(lines[0].starts_with("index,x_m,y_m,z_m"));
    let last: Vec<f64> = lines[12].split(',').map(|v| v.parse().unwrap()).collect();
    assert_eq!(last[0], 11.0);
    assert!((last[1] - 9.0).abs() < 1e-12 && (last[2] - 9.0).abs() < 1e-12);
}

/// The two-sided search meets in lockstep rounds, so its result is a function of
/// the request alone: the same path, cost and expansion count on two threads as
/// when the sides take turns on one, run after run, with a third thread competing
/// for the two cores. The terrain has many equally cheap paths (level ground, a
/// steep wall to go around, a mound), where a race between the sides would show.
#[test]
fn two_sided_search_returns_the_same_path_whatever_the_threads() {
    use rover_planner::plan::grid::GridSpace;
    use rover_planner::plan::search::bidir::{Threads, bidirectional_on};
    use std::sync::atomic::{AtomicBool, Ordering};
    let t = Terrain::new(
        Grid::from_fn(300, 300, 1.0, [0.0, 0.0], |x, y| {
            let wall = if (y - 150.0).abs() < 2.0 && x > 40.0 {
                10.0
            } else {
                0.0
            };
            let d = ((x - 20.0).powi(2) + (y - 100.0).powi(2)).sqrt();
            wall + (6.0 - d).max(0.0)
        })
        .unwrap(),
    );
    for heuristic in [plan::HeuristicKind::Euclidean, plan::HeuristicKind::Octile] {
        for (a, b) in [
            ((0, 0), (299, 299)),
            ((0, 299), (299, 0)),
            ((10, 5), (290, 150)),
        ] {
            let mut r = req(a, b);
            r.planner.heuristic = heuristic;
            let prepared = plan::prepare(&t, &r).unwrap();
            let p = prepared.as_grid().unwrap();
            let mut back = p.clone();
            (back.start, back.goal) = (p.goal, p.start);
            let (fore, rear) = (GridSpace::new(&t, p), GridSpace::new(&t, &back));
            let ends = (
                t.grid.index(a.0 as usize, a.1 as usize) as u32,
                t.grid.index(b.0 as usize, b.1 as usize) as u32,
            );
            let run = |threads| bidirectional_on(&fore, &rear, ends, &Budget::default(), threads);
            let one = run(Threads::One);
            assert!(
                matches!(one.outcome, plan::search::Outcome::Found { .. }),
                "{a:?} -> {b:?}: {:?}",
                one.outcome
            );
            // More than one meeting, so the rounds matter.
            assert!(
                one.expanded > 2 * plan::search::bidir::ROUND as u64,
                "{}",
                one.expanded
            );
            let busy = AtomicBool::new(true);
            std::thread::scope(|s| {
                s.spawn(|| {
                    while busy.load(Ordering::Relaxed) {
                        std::hint::spin_loop();
                    }
                });
                for _ in 0..4 {
                    let two = run(Threads::Two);
                    assert_eq!(two.outcome, one.outcome, "{a:?} -> {b:?} {heuristic:?}");
                    assert_eq!(two.expanded, one.expanded);
                }
                busy.store(false, Ordering::Relaxed);
            });
            // And the service's path is that one.
            r.planner.bidirectional = Some(true);
            let out =
                plan::solve(&t, &plan::prepare(&t, &r).unwrap(), 30, &Budget::default()).unwrap();
            let plan::search::Outcome::Found { path, .. } = &one.outcome else {
                unreachable!()
            };
            let cells: Vec<[usize; 2]> = path
                .iter()
                .map(|&s| {
                    let (r, c) = t.grid.cell_of(s as usize);
                    [r, c]
                })
                .collect();
            assert_eq!(out.path.grid_cells(), cells);
            assert!(out.stats.bidirectional);
        }
    }
}
