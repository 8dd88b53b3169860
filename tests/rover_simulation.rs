//! The tracked simulation on terrains whose answers are known by hand: flat ground,
//! planes of known slope, a ramp steeper than the rover may climb, holes, and the
//! thesis scenario planned by A*.

use rover_planner::plan::{self, Budget, PlanRequest};
use rover_planner::rover::{
    ControllerAlgorithm, ReasonCode, RoverPreset, SampleMode, SimulationResult, SimulationSettings,
    simulate,
};
use rover_planner::terrain::generate::{Shape, ThesisParams};
use rover_planner::terrain::{GeneratorSpec, Grid, Terrain};
use serde_json::{Value, json};
use std::f64::consts::PI;

fn flat(n: usize, cell: f64) -> Terrain {
    Terrain::new(Grid::from_fn(n, n, cell, [0.0, 0.0], |_, _| 1.0).unwrap())
}

/// `z = x tan(ax) + y tan(ay)`, angles in degrees.
fn plane(n: usize, cell: f64, ax: f64, ay: f64) -> Terrain {
    let (tx, ty) = (ax.to_radians().tan(), ay.to_radians().tan());
    Terrain::new(Grid::from_fn(n, n, cell, [0.0, 0.0], |x, y| x * tx + y * ty).unwrap())
}

/// Points every `step` metres from `a` to `b`.
fn line(a: [f64; 2], b: [f64; 2], step: f64) -> Vec<[f64; 3]> {
    let len = (b[0] - a[0]).hypot(b[1] - a[1]);
    let n = (len / step).ceil() as usize;
    (0..=n)
        .map(|i| {
            let t = i as f64 / n as f64;
            [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), 0.0]
        })
        .collect()
}

fn settings(v: Value) -> SimulationSettings {
    SimulationSettings::from_value(v).unwrap()
}

fn thesis_path() -> (Terrain, Vec<[f64; 3]>) {
    let grid = GeneratorSpec::of(Shape::Thesis(ThesisParams::default()))
        .generate(1 << 20)
        .unwrap();
    let terrain = Terrain::new(grid);
    let req = PlanRequest {
        waypoints: 30,
        ..PlanRequest::default()
    };
    let prepared = plan::prepare(&terrain, &req).unwrap();
    let out = plan::solve(&terrain, &prepared, 30, &Budget::default()).unwrap();
    (terrain, out.path.points)
}

fn codes(r: &SimulationResult) -> Vec<ReasonCode> {
    r.verdict.reasons.iter().map(|x| x.code).collect()
}

#[test]
fn straight_line_on_flat_ground_is_tracked_within_2_cm() {
    let t = flat(80, 0.5);
    let path = line([5.0, 10.0], [30.0, 20.0], 0.5);
    for algorithm in ["pure-pursuit", "stanley"] {
        let r = simulate(
            &t,
            &path,
            &settings(json!({"controller": {"algorithm": algorithm}})),
        )
        .unwrap();
        let m = &r.metrics;
        assert!(m.reached_goal, "{algorithm}: {m:?}");
        assert!(
            m.cross_track_rms_m < 0.02,
            "{algorithm}: {}",
            m.cross_track_rms_m
        );
        assert!(
            m.cross_track_max_m < 0.02,
            "{algorithm}: {}",
            m.cross_track_max_m
        );
        assert!(
            m.heading_error_rms_deg < 1.0,
            "{algorithm}: {}",
            m.heading_error_rms_deg
        );
        assert!(r.verdict.feasible, "{:?}", r.verdict);
        // Flat: no tilt at all.
        assert!(m.max_pitch_deg.abs() < 1e-9 && m.max_roll_deg.abs() < 1e-9);
        // 26.9 m at 0.2 m/s cruise: at least 134.6 s, and not much more than that
        // plus the 1 m approach at reduced speed and the start-up.
        let len = 25.0f64.hypot(10.0);
        assert!((m.path_length_m - len).abs() < 1e-9);
        assert!(
            m.duration_s > len / 0.2 && m.duration_s < len / 0.2 + 40.0,
            "{}",
            m.duration_s
        );
        assert!((m.distance_m - len).abs() < 0.15, "{}", m.distance_m);
        // Straight driving: corners at 0, all wheels at the same speed.
        let mid = &r.samples[r.samples.len() / 2];
        assert!(
            mid.steer_deg.iter().all(|a| a.abs() < 0.5),
            "{:?}",
            mid.steer_deg
        );
        let w0 = mid.wheel_speed_rad_s[0];
        assert!(
            mid.wheel_speed_rad_s
                .iter()
                .all(|w| (w - w0).abs() < 1e-2 * w0.abs())
        );
        assert!((mid.speed_m_s - 0.2).abs() < 1e-3, "{}", mid.speed_m_s);
        // Started 15 degrees off the line, it comes back onto it.
        let heading = 10.0f64.atan2(25.0).to_degrees() + 15.0;
        let off = simulate(
            &t,
            &path,
            &settings(
                json!({"initial_heading_deg": heading, "controller": {"algorithm": algorithm}}),
            ),
        )
        .unwrap();
        assert!(off.metrics.reached_goal);
        assert!(
            off.metrics.cross_track_max_m > 0.05,
            "{algorithm}: {:?}",
            off.metrics
        );
        let end = off.samples.last().unwrap();
        assert!(
            end.cross_track_m.abs() < 0.01,
            "{algorithm}: {}",
            end.cross_track_m
        );
    }
}

#[test]
fn circle_on_flat_ground_is_tracked_within_2_cm_and_wheels_stay_under_their_limit() {
    let t = flat(80, 0.5);
    let (cx, cy, radius) = (20.0, 20.0, 5.0);
    // Nine tenths of a counter-clockwise circle, a point every 5 cm of arc.
    let n = (0.9 * 2.0 * PI * radius / 0.05) as usize;
    let path: Vec<[f64; 3]> = (0..=n)
        .map(|i| {
            let a = -PI / 2.0 + 0.9 * 2.0 * PI * i as f64 / n as f64;
            [cx + radius * a.cos(), cy + radius * a.sin(), 0.0]
        })
        .collect();
    let r = simulate(&t, &path, &settings(json!(true))).unwrap();
    let m = &r.metrics;
    assert!(m.reached_goal, "{m:?}");
    assert!(m.cross_track_rms_m < 0.02, "{}", m.cross_track_rms_m);
    let p = &r.rover;
    for s in &r.samples {
        for w in s.wheel_speed_rad_s {
            assert!(w.abs() <= p.max_wheel_speed_rad_s + 1e-9, "{w}");
        }
    }
    // On the arc the curvature settles at 1/R and the left (inner) wheels turn slower.
    let mid = &r.samples[r.samples.len() / 2];
    assert!(
        (mid.curvature - 1.0 / radius).abs() < 0.01,
        "{}",
        mid.curvature
    );
    assert!(mid.wheel_speed_rad_s[2] < mid.wheel_speed_rad_s[3]);
    assert!(mid.steer_deg[0] > mid.steer_deg[1] && mid.steer_deg[1] > 0.0);

    // Stanley steers the front axle onto the path, so on an arc the body centre (the
    // middle axle, d3 = 1 m behind) runs inside it by R - sqrt(R^2 - d3^2) = 0.1021 m.
    let r = simulate(
        &t,
        &path,
        &settings(json!({"controller": {"algorithm": "stanley"}})),
    )
    .unwrap();
    assert!(r.metrics.reached_goal);
    let mid = &r.samples[r.samples.len() / 2];
    assert!(
        (mid.cross_track_m - 0.1021).abs() < 0.005,
        "{}",
        mid.cross_track_m
    );
}

#[test]
fn tight_curve_saturates_the_outer_wheels_but_never_exceeds_them() {
    let t = flat(80, 0.5);
    // OSR on a 0.5 m radius half circle at full speed: 0.3 m/s would need the outer
    // middle wheel at 0.3 (0.5 + 0.2556) / 0.5 / 0.075 = 6.04 rad/s > 5.
    let n = 200;
    let path: Vec<[f64; 3]> = (0..=n)
        .map(|i| {
            let a = -PI / 2.0 + PI * i as f64 / n as f64;
            [10.0 + 0.5 * a.cos(), 10.0 + 0.5 * a.sin(), 0.0]
        })
        .collect();
    let s = settings(json!({
        "rover": {"preset": "open-source-rover"},
        "controller": {"regulated_min_radius_m": 0, "min_lookahead_m": 0.2}
    }));
    let r = simulate(&t, &path, &s).unwrap();
    assert!(r.metrics.reached_goal, "{:?}", r.metrics);
    assert!(
        r.metrics.wheel_speed_saturation_s > 0.5,
        "{}",
        r.metrics.wheel_speed_saturation_s
    );
    for smp in &r.samples {
        assert!(smp.wheel_speed_rad_s.iter().all(|w| w.abs() <= 5.0 + 1e-9));
    }
}

#[test]
fn energy_on_a_constant_slope_matches_the_closed_form() {
    // 8 degrees uphill along +x; thesis rover: m = 600 kg, Crr = 0.15, eta = 0.7,
    // idle 20 W, no steering on a straight line.
    let theta = 8.0f64.to_radians();
    let t = plane(100, 0.5, 8.0, 0.0);
    let path = line([5.0, 20.0], [35.0, 20.0], 0.5);
    let r = simulate(
        &t,
        &path,
        &settings(json!({"controller": {"goal_tolerance_m": 0.02}})),
    )
    .unwrap();
    let m = &r.metrics;
    assert!(m.reached_goal);
    assert!((m.max_pitch_deg - 8.0).abs() < 1e-6, "{}", m.max_pitch_deg);
    let first = &r.samples[0];
    let last = r.samples.last().unwrap();
    // Distance along the ground from the horizontal advance.
    let ground = (last.x - first.x) / theta.cos();
    assert!((ground - 30.0 / theta.cos()).abs() < 0.05, "{ground}");
    let g = 9.80665;
    let wheel_j = 600.0 * g * (0.15 * theta.cos() + theta.sin()) * ground / 0.7;
    let expected_wh = (wheel_j + 20.0 * m.duration_s) / 3600.0;
    let rel = (m.energy_wh - expected_wh).abs() / expected_wh;
    assert!(
        rel < 0.01,
        "energy {} Wh vs {expected_wh} Wh ({rel})",
        m.energy_wh
    );
    // Cruise power: m g (Crr cos + sin) v / eta + idle at v = 0.2 m/s, but the slope
    // limit starts at 10 deg, so 8 deg is full speed.
    let cruise = 600.0 * g * (0.15 * theta.cos() + theta.sin()) * 0.2 / 0.7 + 20.0;
    let mid = &r.samples[r.samples.len() / 2];
    assert!(
        (mid.power_w - cruise).abs() < 0.01 * cruise,
        "{} vs {cruise}",
        mid.power_w
    );
}

#[test]
fn tilt_on_planes_of_known_slope() {
    // Ground rising 10 deg towards +x. Heading +x: pitch 10, roll 0. Heading +y:
    // the ground rises to the right, so roll = -10 (left side down), pitch 0.
    // Heading 45 deg: g_f = tan10 cos45, g_l = -tan10 sin45,
    // pitch = atan(g_f) = 7.1071 deg, roll = asin(g_l / sqrt((1+gf^2+gl^2)(1+gf^2)))
    // = -6.9986 deg.
    let t = plane(100, 0.5, 10.0, 0.0);
    let cases = [
        ([5.0, 25.0], [30.0, 25.0], 10.0, 0.0),
        ([25.0, 5.0], [25.0, 30.0], 0.0, -10.0),
        ([5.0, 5.0], [30.0, 30.0], 7.1071, -6.9986),
    ];
    for (a, b, pitch, roll) in cases {
        let r = simulate(&t, &line(a, b, 0.5), &settings(json!(true))).unwrap();
        let mid = &r.samples[r.samples.len() / 2];
        assert!(
            (mid.pitch_deg - pitch).abs() < 1e-3,
            "{a:?}: pitch {}",
            mid.pitch_deg
        );
        assert!(
            (mid.roll_deg - roll).abs() < 1e-3,
            "{a:?}: roll {}",
            mid.roll_deg
        );
        assert!((r.metrics.max_tilt_deg - 10.0).abs() < 1e-6);
        // z is the plane's height under the centre.
        let z = mid.x * 10.0f64.to_radians().tan();
        assert!((mid.z - z).abs() < 1e-6);
        // Tip-over: thesis rover, half-track 0.88 m, h_cg 0.6 m -> 55.71 deg laterally,
        // d2 = 1.0 m -> 59.04 deg longitudinally; the margin is the smaller remainder.
        let expected = (55.7131 - roll.abs()).min(59.0362 - pitch.abs());
        assert!(
            (r.metrics.min_tip_over_margin_deg - expected).abs() < 0.01,
            "{}",
            r.metrics.min_tip_over_margin_deg
        );
        assert!(r.verdict.feasible);
    }
}

#[test]
fn slope_speed_limit_slows_the_rover() {
    // 20 deg: between 10 (full speed) and 30 (30 %): 0.2 (1 - 0.5 * 0.7) = 0.13 m/s.
    let t = plane(100, 0.5, 20.0, 0.0);
    let r = simulate(
        &t,
        &line([5.0, 25.0], [30.0, 25.0], 0.5),
        &settings(json!(true)),
    )
    .unwrap();
    let top = r.samples.iter().map(|s| s.speed_m_s).fold(0.0f64, f64::max);
    assert!((top - 0.13).abs() < 2e-3, "{top}");
}

#[test]
fn a_ramp_beyond_the_tilt_limit_is_infeasible_with_reason_and_position() {
    // Flat, then a 35 deg ramp from x = 10 to x = 13, then flat again.
    let tan = 35.0f64.to_radians().tan();
    let grid = Grid::from_fn(80, 120, 0.25, [0.0, 0.0], |x, _| {
        (x.clamp(10.0, 13.0) - 10.0) * tan
    })
    .unwrap();
    let t = Terrain::new(grid);
    let path = line([2.0, 10.0], [25.0, 10.0], 0.25);
    let r = simulate(&t, &path, &settings(json!(true))).unwrap();
    assert!(!r.verdict.feasible);
    let tilt: Vec<_> = r
        .verdict
        .reasons
        .iter()
        .filter(|x| x.code == ReasonCode::TiltLimit)
        .collect();
    assert_eq!(tilt.len(), 1, "{:?}", r.verdict.reasons);
    let reason = tilt[0];
    // The tilt passes 30 deg while the wheels straddle the ramp: between its foot
    // (x = 10, s = 8) and its top (x = 13, s = 11).
    assert!((8.0..11.0).contains(&reason.s_m), "{reason:?}");
    assert!((10.0..13.0).contains(&reason.x), "{reason:?}");
    assert!(reason.message.contains("35.0"), "{}", reason.message);
    assert!(
        (r.metrics.max_tilt_deg - 35.0).abs() < 0.01,
        "{}",
        r.metrics.max_tilt_deg
    );
    // A rover allowed 40 deg drives it without complaint.
    let ok = simulate(&t, &path, &settings(json!({"rover": {"max_tilt_deg": 40}}))).unwrap();
    assert!(ok.verdict.feasible, "{:?}", ok.verdict);
}

#[test]
fn holes_and_time_limits_are_reported() {
    let mut grid = Grid::from_fn(40, 40, 0.5, [0.0, 0.0], |_, _| 0.0).unwrap();
    // Cells x in [9, 10.5], y in [9, 11]: wider than the rover's track.
    for r in 18..=22 {
        for c in 18..22 {
            grid.set_missing(grid.index(r, c));
        }
    }
    let t = Terrain::new(grid);
    let path = line([3.0, 10.0], [17.0, 10.0], 0.5);
    let r = simulate(&t, &path, &settings(json!(true))).unwrap();
    let hole = r
        .verdict
        .reasons
        .iter()
        .find(|x| x.code == ReasonCode::NoGround)
        .expect("no-ground reported");
    // The front wheels, 1 m ahead of the centre, need the cell centres around them:
    // they touch column 18 (x = 9) once they pass x = 8.5, at a centre x of 7.5.
    assert!((7.0..10.5).contains(&hole.x), "{hole:?}");
    let short = simulate(&t, &path, &settings(json!({"max_duration_s": 10}))).unwrap();
    assert!(!short.metrics.reached_goal);
    assert_eq!(codes(&short).last(), Some(&ReasonCode::GoalNotReached));
    assert!((short.metrics.duration_s - 10.0).abs() < 1e-9);
}

#[test]
fn large_heading_error_turns_in_place_first() {
    let t = flat(60, 0.5);
    let path = line([10.0, 10.0], [20.0, 10.0], 0.5);
    let r = simulate(
        &t,
        &path,
        &settings(json!({"initial_heading_deg": 180, "max_samples": 100000})),
    )
    .unwrap();
    assert!(r.metrics.reached_goal);
    assert_eq!(r.metrics.point_turns, 1);
    let turning: Vec<_> = r
        .samples
        .iter()
        .filter(|s| s.mode == SampleMode::PointTurn)
        .collect();
    assert!(!turning.is_empty());
    // Thesis rover corners at -/+ atan(1.0/0.88) = 48.65 deg, body on the spot.
    let pt = 48.6522;
    for s in &turning {
        assert!((s.steer_deg[0] + pt).abs() < 1e-3 && (s.steer_deg[1] - pt).abs() < 1e-3);
        assert!((s.x - 10.0).abs() < 1e-9 && (s.y - 10.0).abs() < 1e-9);
    }
    // It stops (steering swing) before turning and drives on after.
    assert!(r.samples.iter().any(|s| s.mode == SampleMode::Steer));
    let last = r.samples.last().unwrap();
    assert!(last.heading_deg.abs() < 5.0, "{}", last.heading_deg);
    // A rover whose corners cannot reach the point-turn angles loops round instead.
    for algorithm in ["pure-pursuit", "stanley"] {
        let r = simulate(
            &t,
            &path,
            &settings(json!({
                "initial_heading_deg": 180,
                "rover": {"max_steer_deg": 40},
                "controller": {"algorithm": algorithm}
            })),
        )
        .unwrap();
        assert_eq!(r.metrics.point_turns, 0);
        assert!(r.metrics.reached_goal, "{algorithm}: {:?}", r.metrics);
        // It swings out by about a turning circle (1.5 m radius) to come round.
        assert!(
            r.metrics.cross_track_max_m > 1.0,
            "{algorithm}: {:?}",
            r.metrics
        );
    }
}

#[test]
fn sharp_corners_are_turned_in_place_by_both_controllers() {
    // A 99 degree corner at (12, 15): beyond the 45 degree rotate threshold.
    let t = flat(40, 0.5);
    let path = [
        [3.0, 3.0, 0.0],
        [10.0, 8.0, 0.0],
        [12.0, 15.0, 0.0],
        [4.0, 16.0, 0.0],
    ];
    for preset in ["thesis-six-wheel", "open-source-rover"] {
        for algorithm in ["pure-pursuit", "stanley"] {
            let s = settings(json!({
                "rover": {"preset": preset},
                "controller": {"algorithm": algorithm}
            }));
            let r = simulate(&t, &path, &s).unwrap();
            let m = &r.metrics;
            assert!(m.reached_goal, "{preset} {algorithm}: {m:?}");
            assert!(m.point_turns >= 1, "{preset} {algorithm}: {m:?}");
            assert!(r.verdict.feasible, "{preset} {algorithm}: {:?}", r.verdict);
        }
    }
}

#[test]
fn steering_rate_and_acceleration_limits_hold_at_every_step() {
    // A 60 degree corner taken without turning in place, with slow steering
    // (5 deg/s) and gentle acceleration (0.05 m/s^2): the limits must bind and hold.
    let t = flat(60, 0.5);
    let path = [[3.0, 10.0, 0.0], [12.0, 10.0, 0.0], [17.0, 18.66, 0.0]];
    let s = settings(json!({
        "rover": {"max_steer_rate_deg_s": 5, "max_accel_m_s2": 0.05},
        "controller": {"rotate_in_place_deg": 180, "rotate_exit_deg": 180},
        "max_samples": 100000
    }));
    let r = simulate(&t, &path, &s).unwrap();
    assert!(r.metrics.reached_goal, "{:?}", r.metrics);
    assert_eq!(r.steps as usize + 1, r.samples.len(), "every step kept");
    let dt = r.dt_s;
    let (mut fastest_steer, mut fastest_accel) = (0.0f64, 0.0f64);
    for w in r.samples.windows(2) {
        for i in [0, 1, 4, 5] {
            let rate = (w[1].steer_deg[i] - w[0].steer_deg[i]).abs() / dt;
            assert!(
                rate <= 5.0 * 1.02,
                "corner {i} at t={}: {rate} deg/s",
                w[0].t
            );
            fastest_steer = fastest_steer.max(rate);
        }
        let accel = (w[1].speed_m_s - w[0].speed_m_s) / dt;
        assert!(accel <= 0.05 + 1e-9, "t={}: {accel}", w[0].t);
        fastest_accel = fastest_accel.max(accel);
    }
    assert!(
        fastest_steer > 4.5,
        "the steering limit never bound: {fastest_steer}"
    );
    assert!(
        fastest_accel > 0.049,
        "the acceleration limit never bound: {fastest_accel}"
    );
}

#[test]
fn thesis_scenario_is_driven_to_the_goal_deterministically_by_both_controllers() {
    let (terrain, path) = thesis_path();
    let mut results = Vec::new();
    for algorithm in [
        ControllerAlgorithm::PurePursuit,
        ControllerAlgorithm::Stanley,
    ] {
        let mut s = SimulationSettings::default();
        s.controller.algorithm = algorithm;
        s.max_samples = Some(300);
        let a = simulate(&terrain, &path, &s).unwrap();
        let b = simulate(&terrain, &path, &s).unwrap();
        assert_eq!(
            serde_json::to_string(&a).unwrap(),
            serde_json::to_string(&b).unwrap(),
            "{algorithm:?} is not deterministic"
        );
        let m = &a.metrics;
        assert!(m.reached_goal, "{algorithm:?}: {m:?}");
        assert!(m.final_distance_to_goal_m <= 0.1);
        // An 8-connected grid path turns by 45 degrees at its vertices; a follower
        // cuts those corners by centimetres, not by a cell (0.505 m).
        assert!(
            m.cross_track_rms_m > 0.0 && m.cross_track_rms_m < 0.1,
            "{algorithm:?}: {m:?}"
        );
        assert!(m.cross_track_max_m < 0.5, "{algorithm:?}: {m:?}");
        assert!(a.samples.len() <= 300 && a.samples.len() >= 150);
        assert!(m.energy_wh > 0.0 && m.peak_power_w > a.rover.idle_power_w);
        results.push(a);
    }
    // The two controllers are different laws: they do not drive identically.
    assert_ne!(
        results[0].metrics.cross_track_rms_m,
        results[1].metrics.cross_track_rms_m
    );
}

#[test]
fn presets_drive_the_thesis_path() {
    let (terrain, path) = thesis_path();
    for preset in ["perseverance", "open-source-rover"] {
        let r = simulate(
            &terrain,
            &path,
            &settings(json!({"rover": {"preset": preset}, "max_samples": 50, "dt_s": 0.1})),
        )
        .unwrap();
        assert!(r.metrics.reached_goal, "{preset}: {:?}", r.metrics);
        assert_eq!(r.samples.len(), 50);
        assert_eq!(serde_json::to_value(r.rover.preset).unwrap(), json!(preset));
    }
}

#[test]
fn result_serializes_to_the_contract_shape() {
    let t = flat(40, 0.5);
    let r = simulate(
        &t,
        &line([3.0, 3.0], [8.0, 3.0], 0.5),
        &settings(json!({"max_samples": 7})),
    )
    .unwrap();
    let v = serde_json::to_value(&r).unwrap();
    for k in [
        "reached_goal",
        "duration_s",
        "cross_track_rms_m",
        "cross_track_max_m",
        "heading_error_rms_deg",
        "energy_wh",
        "peak_power_w",
        "max_pitch_deg",
        "max_roll_deg",
        "min_tip_over_margin_deg",
    ] {
        assert!(v["metrics"].get(k).is_some(), "metrics.{k}");
    }
    assert_eq!(v["verdict"]["feasible"], json!(true));
    assert!(v["verdict"]["reasons"].as_array().unwrap().is_empty());
    for k in ["d1", "d2", "d3", "d4", "wheel_radius_m"] {
        assert!(v["rover"][k].is_number(), "rover.{k}");
    }
    assert_eq!(v["rover"]["preset"], json!("thesis-six-wheel"));
    let samples = v["samples"].as_array().unwrap();
    assert_eq!(samples.len(), 7);
    for s in samples {
        for k in [
            "t",
            "x",
            "y",
            "z",
            "heading_deg",
            "speed_m_s",
            "curvature",
            "pitch_deg",
            "roll_deg",
            "cross_track_m",
            "power_w",
        ] {
            assert!(s[k].is_number(), "samples[].{k}: {s}");
        }
        assert_eq!(s["steer_deg"].as_array().unwrap().len(), 6);
        assert_eq!(s["wheel_speed_rad_s"].as_array().unwrap().len(), 6);
    }
    // First and last steps are kept, evenly spread in time in between.
    assert_eq!(samples[0]["t"], json!(0.0));
    assert_eq!(samples[6]["t"], json!(r.metrics.duration_s));
    // Round trip.
    let back: SimulationResult = serde_json::from_value(v).unwrap();
    assert_eq!(back, r);
}

#[test]
fn bad_paths_are_named() {
    let t = flat(20, 0.5);
    let s = SimulationSettings::default();
    let e = simulate(&t, &[[1.0, 1.0, 0.0]], &s).unwrap_err();
    assert_eq!(e.field, "path");
    let e = simulate(&t, &[[1.0, 1.0, 0.0], [1.0, 1.0, 0.0]], &s).unwrap_err();
    assert_eq!(e.field, "path");
    let e = simulate(&t, &[[1.0, 1.0, 0.0], [50.0, 1.0, 0.0]], &s).unwrap_err();
    assert_eq!(e.field, "path[1]");
    let e = simulate(&t, &[[f64::NAN, 1.0, 0.0], [2.0, 1.0, 0.0]], &s).unwrap_err();
    assert_eq!(e.field, "path[0]");
    // Settings are checked too (the object may have been built in code).
    let bad = SimulationSettings {
        dt_s: Some(f64::INFINITY),
        ..SimulationSettings::default()
    };
    assert_eq!(
        simulate(&t, &line([1.0, 1.0], [5.0, 1.0], 0.5), &bad)
            .unwrap_err()
            .field,
        "dt_s"
    );
    let _ = RoverPreset::Perseverance;
}
