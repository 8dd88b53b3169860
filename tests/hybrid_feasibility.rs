//! Issue 6 acceptance: every `hybrid-astar` path is curvature-bounded, keeps every
//! pose within slope, step, pitch and roll limits and ends within tolerance, on
//! generated terrains, a ridge that only its crest makes passable, and a corridor
//! U-turn. Each check is re-derived by `hybrid_support`, not taken from the planner.

mod cancel_support;
mod hybrid_support;

use hybrid_support::{Checker, Expect, plan, request};
use rover_planner::plan::GoalHeading;
use rover_planner::plan::{Constraints, PlanError, PlannerSpec};
use rover_planner::terrain::{GeneratorSpec, Grid, Terrain};

fn expect(req: &rover_planner::plan::PlanRequest, out_start_heading: f64, s: f64) -> Expect {
    let p = &req.planner;
    let c = &req.constraints;
    let loc = |l: &Option<rover_planner::plan::Location>| {
        let l = l.as_ref().unwrap();
        [l.x.unwrap(), l.y.unwrap()]
    };
    let start = loc(&req.start);
    let bins = p.heading_bins.unwrap_or(72) as f64;
    let goal_headings_deg = match (p.goal_heading, p.goal_heading_deg) {
        (Some(GoalHeading::Bidirectional), Some(h)) => vec![h, h + 180.0],
        (Some(GoalHeading::Any), _) | (None, None) => vec![],
        (_, Some(h)) => vec![h],
        _ => vec![],
    };
    Expect {
        radius: p.min_turning_radius_m.unwrap_or(0.4),
        max_slope_deg: c.max_slope_deg,
        max_step_m: c.max_step_m,
        max_pitch_deg: c.max_pitch_deg.unwrap_or(30.0),
        max_roll_deg: c.max_roll_deg.unwrap_or(25.0),
        start: [start[0], start[1], out_start_heading],
        goal: loc(&req.goal),
        pos_tol: p.goal_tolerance_m.unwrap_or(s / 2.0),
        goal_headings_deg,
        head_tol_deg: p.goal_heading_tolerance_deg.unwrap_or(180.0 / bins),
    }
}

fn run_checked(
    t: &Terrain,
    req: &rover_planner::plan::PlanRequest,
) -> Result<hybrid_support::Figures, PlanError> {
    let out = plan(t, req)?;
    let h0 = out.poses.as_ref().unwrap()[0].heading_deg;
    if let Some(want) = req.planner.start_heading_deg {
        assert!(
            (h0 - want.rem_euclid(360.0)).abs() < 1e-9
                || (h0 - want.rem_euclid(360.0)).abs() > 359.999
        );
    }
    let e = expect(req, h0, t.grid.cell_size());
    Ok(Checker::new(&t.grid, e).check(&out))
}

#[test]
fn open_ground_turns_around_with_every_motion_model() {
    // 20 m x 20 m of flat ground, 0.1 m cells: goal behind the start, facing back.
    let t = Terrain::new(Grid::from_fn(201, 201, 0.1, [0.0, 0.0], |_, _| 0.0).unwrap());
    for (reverse, turn) in [(false, false), (true, false), (false, true), (true, true)] {
        for mode in [GoalHeading::Forward, GoalHeading::Bidirectional] {
            let req = request(
                [10.0, 10.0],
                [8.0, 10.3],
                PlannerSpec {
                    start_heading_deg: Some(0.0),
                    goal_heading_deg: Some(180.0),
                    goal_heading: Some(mode),
                    allow_reverse: Some(reverse),
                    allow_point_turn: Some(turn),
                    ..PlannerSpec::default()
                },
                Constraints::default(),
            );
            let f = run_checked(&t, &req)
                .unwrap_or_else(|e| panic!("{reverse} {turn} {mode:?}: {e:?}"));
            if !reverse {
                assert_eq!(f.reverse_poses, 0);
            }
            if !turn {
                assert_eq!(f.turn_poses, 0);
            }
        }
    }
}

#[test]
fn thesis_terrain_paths_respect_every_limit() {
    let grid = GeneratorSpec::from_value(serde_json::json!({"generator": "thesis"}))
        .unwrap()
        .generate(1 << 20)
        .unwrap();
    let t = Terrain::new(grid);
    let g = &t.grid;
    // The gentlest cell near each nominal end, so that the ends themselves are valid.
    let gentle = |r: usize, c: usize| {
        let mut best = (f64::INFINITY, (r, c));
        for rr in r.saturating_sub(10)..(r + 11).min(g.rows()) {
            for cc in c.saturating_sub(10)..(c + 11).min(g.cols()) {
                let s = t.layers.slope_deg(g.index(rr, cc));
                if s < best.0 {
                    best = (s, (rr, cc));
                }
            }
        }
        best.1
    };
    let pairs = [
        ((5, 5), (90, 92)),
        ((10, 80), (85, 15)),
        ((50, 3), (52, 96)),
        ((90, 50), (10, 50)),
    ];
    let mut found = 0;
    for (i, (a, b)) in pairs.into_iter().enumerate() {
        let ((r0, c0), (r1, c1)) = (gentle(a.0, a.1), gentle(b.0, b.1));
        let (sx, sy) = g.xy(r0, c0);
        let (gx, gy) = g.xy(r1, c1);
        // The grid planner connects every pair, so a failure below is the SE(2) limits'.
        let mut grid_req = request(
            [sx, sy],
            [gx, gy],
            PlannerSpec::default(),
            Constraints::default(),
        );
        grid_req.planner.algorithm = rover_planner::plan::Algorithm::Astar;
        assert!(plan(&t, &grid_req).is_ok(), "pair {i} has no grid path");
        for (reverse, turn, radius) in [(false, false, 0.4), (true, false, 1.5), (false, true, 1.0)]
        {
            let req = request(
                [sx, sy],
                [gx, gy],
                PlannerSpec {
                    min_turning_radius_m: Some(radius),
                    allow_reverse: Some(reverse),
                    allow_point_turn: Some(turn),
                    goal_heading_deg: (i % 2 == 0).then_some(45.0 * i as f64),
                    ..PlannerSpec::default()
                },
                Constraints::default(),
            );
            run_checked(&t, &req).unwrap_or_else(|e| panic!("pair {i}, {reverse} {turn}: {e:?}"));
            found += 1;
        }
    }
    assert_eq!(found, 12);
}

/// A ridge along a gentle S: crest 0.8 m wide, flanks at 39 deg. With pitch and roll
/// limits of 25 deg no heading is safe on a flank (along it the roll is 39, across it
/// the pitch; in between both stay above 25), so the crest is the only way.
fn ridge() -> (Terrain, impl Fn(f64) -> f64) {
    let crest = |x: f64| 3.0 + (std::f64::consts::PI * x / 10.0).sin();
    let flank = 39f64.to_radians().tan();
    let grid = Grid::from_fn(70, 100, 0.1, [0.0, 0.0], move |x, y| {
        let d = (y - crest(x)).abs();
        5.0 - flank * (d - 0.4).clamp(0.0, 1.6)
    })
    .unwrap();
    (Terrain::new(grid), crest)
}

#[test]
fn a_ridge_is_passable_only_along_its_crest() {
    let (t, crest) = ridge();
    let (a, b) = ([0.5, crest(0.5)], [9.5, crest(9.5)]);
    let limits = |pitch: f64, roll: f64| Constraints {
        max_slope_deg: 45.0,
        max_pitch_deg: Some(pitch),
        max_roll_deg: Some(roll),
        ..Constraints::default()
    };
    let spec = PlannerSpec {
        min_turning_radius_m: Some(0.4),
        ..PlannerSpec::default()
    };
    // The flanks are traversable cells (slope <= 45), so only the tilt limits keep
    // the rover off them.
    let strict = request(a, b, spec.clone(), limits(25.0, 25.0));
    let out = plan(&t, &strict).expect("the crest is passable");
    let h0 = out.poses.as_ref().unwrap()[0].heading_deg;
    let fig = Checker::new(&t.grid, expect(&strict, h0, 0.1)).check(&out);
    assert!(fig.max_roll_deg <= 25.0);
    let off = |o: &rover_planner::plan::PlanOutput| {
        o.poses
            .as_ref()
            .unwrap()
            .iter()
            .map(|p| (p.y - crest(p.x)).abs())
            .fold(0.0, f64::max)
    };
    assert!(
        off(&out) < 0.55,
        "strayed {} m off the crest line",
        off(&out)
    );

    // Without the tilt limits the same request cuts across the flank: the limits,
    // not the geometry, kept the first path on the crest.
    let loose = request(a, b, spec, limits(89.0, 89.0));
    let out2 = plan(&t, &loose).expect("a path");
    assert!(off(&out2) > 0.6, "only {} m off the crest", off(&out2));
    let worst = out2
        .poses
        .as_ref()
        .unwrap()
        .iter()
        .map(|p| p.roll_deg.abs())
        .fold(0.0, f64::max);
    assert!(worst > 25.0, "the shortcut only rolls {worst} deg");
    assert!(out2.path.length_m < out.path.length_m);
}

/// A flat corridor 7 cells wide and `cols - 4` long, 0.1 m cells, walled by
/// missing cells.
fn corridor_of(cols: usize) -> Terrain {
    let mut grid = Grid::from_fn(13, cols, 0.1, [0.0, 0.0], |_, _| 0.0).unwrap();
    for r in 0..13 {
        for c in 0..cols {
            if !(3..=9).contains(&r) || !(2..=cols - 3).contains(&c) {
                grid.set_missing(grid.index(r, c));
            }
        }
    }
    Terrain::new(grid)
}

/// A flat corridor 0.6 m wide between missing cells, closed at both ends, far too
/// narrow for a forward U-turn at radius 0.4 m.
fn corridor() -> Terrain {
    corridor_of(41)
}

fn u_turn(reverse: bool, turn: bool) -> rover_planner::plan::PlanRequest {
    request(
        [2.0, 0.6],
        [1.0, 0.6],
        PlannerSpec {
            start_heading_deg: Some(0.0),
            goal_heading_deg: Some(180.0),
            allow_reverse: Some(reverse),
            allow_point_turn: Some(turn),
            ..PlannerSpec::default()
        },
        Constraints::default(),
    )
}

#[test]
fn a_corridor_u_turn_needs_a_point_turn_or_reverse() {
    let t = corridor();
    match plan(&t, &u_turn(false, false)) {
        Err(PlanError::NoPath { detail, .. }) => {
            assert!(detail.contains("kinematically feasible"), "{detail}")
        }
        other => panic!("forward only should fail: {other:?}"),
    }
    let req = u_turn(false, true);
    let out = plan(&t, &req).expect("a point turn makes it");
    let fig = Checker::new(&t.grid, expect(&req, 0.0, 0.1)).check(&out);
    assert!(fig.turn_poses > 0 && fig.reverse_poses == 0);

    let req = u_turn(true, false);
    let out = plan(&t, &req).expect("reversing makes it");
    let fig = Checker::new(&t.grid, expect(&req, 0.0, 0.1)).check(&out);
    assert!(
        fig.reverse_poses > 0 && fig.turn_poses == 0 && fig.cusps >= 1,
        "{fig:?}"
    );
    assert!(out.hybrid.as_ref().unwrap().cusps >= 1);
}

#[test]
fn step_limits_hold_along_the_path() {
    // Terraces 0.08 m high every metre across x; a 0.05 m step limit forbids
    // crossing them, so the goal beyond one is out of reach, and a 0.1 m one allows it.
    let grid = Grid::from_fn(41, 61, 0.1, [0.0, 0.0], |x, _| 0.08 * (x + 1e-9).floor()).unwrap();
    let t = Terrain::new(grid);
    let c = |m: f64| Constraints {
        max_slope_deg: 45.0,
        max_step_m: Some(m),
        ..Constraints::default()
    };
    let tight = request([0.5, 2.0], [5.5, 2.0], PlannerSpec::default(), c(0.05));
    assert!(matches!(plan(&t, &tight), Err(PlanError::NoPath { .. })));
    let loose = request([0.5, 2.0], [5.5, 2.0], PlannerSpec::default(), c(0.1));
    run_checked(&t, &loose).expect("a path over the terraces");
}

/// Cancelling a running SE(2) search stops it within 100 ms, with the reason: a
/// forward-only U-turn in a 300 m corridor has no path, so the search would
/// otherwise exhaust every pose in it.
#[test]
fn a_running_hybrid_search_stops_soon_after_cancel() {
    let t = corridor_of(3004);
    let prepared = rover_planner::plan::prepare(&t, &u_turn(false, false)).unwrap();
    cancel_support::assert_stops_soon_after_cancel(&t, &prepared);
}
