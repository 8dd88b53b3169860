//! Per-wheel kinematics against hand-computed values (JPL Open Source Rover figures
//! from `anchors.md`) and the thesis's Ackermann relations (eqs. 4.7, 4.8).

use rover_planner::rover::kinematics::{
    ackermann_angles, body_to_wheels, can_point_turn, drive, drive_angles, forward, max_curvature,
    point_turn, point_turn_angles, point_turn_rate_cap, speed_cap, steer_sensitivity,
};
use rover_planner::rover::{RoverParams, RoverPreset};

const FL: usize = 0;
const FR: usize = 1;
const ML: usize = 2;
const MR: usize = 3;
const RL: usize = 4;
const RR: usize = 5;

fn osr() -> RoverParams {
    RoverPreset::OpenSourceRover.params()
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn osr_left_turn_of_one_metre_matches_hand_values() {
    // d1 = 0.184, d3 = 0.267, d4 = 0.2556, r = 0.075, R = 1 m, v = 0.2 m/s:
    // FL = atan2(0.267, 0.816) = 18.1184 deg, FR = atan2(0.267, 1.184) = 12.7080 deg;
    // speeds (v/R) hypot(R -/+ d1, d3) / r = 2.28952, 3.23662 rad/s,
    // middle (v/R)(R -/+ d4) / r = 1.98507, 3.34827 rad/s.
    let w = drive(&osr(), 0.2, 1.0);
    let deg = w.steer_rad.map(f64::to_degrees);
    assert!(close(deg[FL], 18.1184, 1e-4), "{deg:?}");
    assert!(close(deg[FR], 12.7080, 1e-4), "{deg:?}");
    assert!(close(deg[RL], -18.1184, 1e-4), "{deg:?}");
    assert!(close(deg[RR], -12.7080, 1e-4), "{deg:?}");
    assert_eq!((deg[ML], deg[MR]), (0.0, 0.0));
    let s = w.speed_rad_s;
    assert!(close(s[FL], 2.28952, 1e-5), "{s:?}");
    assert!(close(s[FR], 3.23662, 1e-5), "{s:?}");
    assert!(close(s[RL], 2.28952, 1e-5), "{s:?}");
    assert!(close(s[RR], 3.23662, 1e-5), "{s:?}");
    assert!(close(s[ML], 1.98507, 1e-5), "{s:?}");
    assert!(close(s[MR], 3.34827, 1e-5), "{s:?}");
}

#[test]
fn corner_angles_satisfy_the_thesis_ackermann_relations() {
    // With the turn centre on the middle axle, each corner pair is an Ackermann
    // pair of wheelbase L = d3 (front) or d2 (rear) and track W = 2 d1:
    // tan(inner) = L / (R - W/2), tan(outer) = L / (R + W/2).
    for preset in [
        RoverPreset::ThesisSixWheel,
        RoverPreset::Perseverance,
        RoverPreset::OpenSourceRover,
    ] {
        let mut p = preset.params();
        p.d2 = 0.8 * p.d3; // unequal axles, to tell front from rear
        for r in [1.5, 2.0, 3.7, 10.0, 250.0] {
            let (inner_f, outer_f) = ackermann_angles(r, p.d3, 2.0 * p.d1);
            let (inner_r, outer_r) = ackermann_angles(r, p.d2, 2.0 * p.d1);
            assert!(close(inner_f.tan(), p.d3 / (r - p.d1), 1e-12));
            // Left turn: the left wheels are inside; rear corners steer the other way.
            let a = drive_angles(&p, 1.0 / r);
            assert!(close(a[FL], inner_f, 1e-12), "{preset:?} R={r}");
            assert!(close(a[FR], outer_f, 1e-12), "{preset:?} R={r}");
            assert!(close(a[RL], -inner_r, 1e-12), "{preset:?} R={r}");
            assert!(close(a[RR], -outer_r, 1e-12), "{preset:?} R={r}");
            // Right turn: mirror image.
            let b = drive_angles(&p, -1.0 / r);
            assert!(close(b[FR], -inner_f, 1e-12) && close(b[FL], -outer_f, 1e-12));
            assert!(close(b[RR], inner_r, 1e-12) && close(b[RL], outer_r, 1e-12));
        }
    }
}

#[test]
fn straight_line_has_zero_angles_and_equal_speeds() {
    for preset in [RoverPreset::ThesisSixWheel, RoverPreset::OpenSourceRover] {
        let p = preset.params();
        let w = drive(&p, 0.15, 0.0);
        assert_eq!(w.steer_rad, [0.0; 6]);
        for s in w.speed_rad_s {
            assert!(close(s, 0.15 / p.wheel_radius_m, 1e-15), "{s}");
        }
    }
}

#[test]
fn point_turn_gives_the_closed_form_angles_and_speeds() {
    // OSR: corners at +/- atan(0.267/0.184) = 55.4278 deg; corner speed
    // omega hypot(0.184, 0.267) / 0.075 = 4.32348 omega, middle 0.2556/0.075 = 3.408 omega.
    let p = osr();
    let omega = 0.5; // counter-clockwise
    let w = point_turn(&p, omega);
    let deg = w.steer_rad.map(f64::to_degrees);
    assert!(close(deg[FL], -55.4278, 1e-4), "{deg:?}");
    assert!(close(deg[FR], 55.4278, 1e-4), "{deg:?}");
    assert!(close(deg[RL], 55.4278, 1e-4), "{deg:?}");
    assert!(close(deg[RR], -55.4278, 1e-4), "{deg:?}");
    assert_eq!((deg[ML], deg[MR]), (0.0, 0.0));
    let s = w.speed_rad_s;
    // Turning left, the left wheels roll backwards.
    for (i, sign) in [(FL, -1.0), (FR, 1.0), (RL, -1.0), (RR, 1.0)] {
        assert!(close(s[i], sign * 4.32348 * omega, 1e-5), "{i}: {s:?}");
    }
    assert!(close(s[ML], -3.408 * omega, 1e-12) && close(s[MR], 3.408 * omega, 1e-12));
    let closed = point_turn_angles(&p);
    // The angles do not depend on the direction; the speeds flip.
    let back = point_turn(&p, -omega);
    for (i, a) in closed.iter().enumerate() {
        assert!(close(*a, w.steer_rad[i], 1e-12));
        assert!(close(back.steer_rad[i], w.steer_rad[i], 1e-12));
        assert!(close(back.speed_rad_s[i], -w.speed_rad_s[i], 1e-12));
    }
    assert!(can_point_turn(&p));
    let mut stiff = p.clone();
    stiff.max_steer_deg = 40.0;
    assert!(!can_point_turn(&stiff));
}

#[test]
fn speed_cap_keeps_every_wheel_within_its_limit() {
    // OSR at R = 1 m: the outer middle wheel is the fastest (R + d4 = 1.2556 m
    // against hypot(1.184, 0.267) = 1.2137 m for the outer corner), so
    // v_cap = 5 rad/s * 0.075 m * 1 m / 1.2556 m = 0.298662 m/s.
    let p = osr();
    let cap = speed_cap(&p, 1.0);
    assert!(close(cap, 0.298662, 1e-6), "{cap}");
    let w = drive(&p, cap, 1.0);
    assert!(close(w.max_speed(), 5.0, 1e-12));
    assert!(close(w.speed_rad_s[MR], 5.0, 1e-12));
    assert!(drive(&p, cap * 1.01, 1.0).max_speed() > 5.0);
    // Straight: v_cap = omega_max r.
    assert!(close(speed_cap(&p, 0.0), 0.375, 1e-12));
    // At any allowed curvature the cap is tight: the fastest wheel sits at the limit.
    let kmax = max_curvature(&p);
    for i in -20..=20 {
        let k = kmax * i as f64 / 20.0;
        let w = drive(&p, speed_cap(&p, k), k);
        assert!(close(w.max_speed(), p.max_wheel_speed_rad_s, 1e-9), "k={k}");
    }
    // Point turn: omega_cap = 5 * 0.075 / hypot(0.184, 0.267) = 1.156477 rad/s.
    let oc = point_turn_rate_cap(&p);
    assert!(close(oc, 1.156477, 1e-6), "{oc}");
    assert!(close(point_turn(&p, oc).max_speed(), 5.0, 1e-12));
}

#[test]
fn forward_kinematics_inverts_the_wheel_commands() {
    let p = RoverPreset::Perseverance.params();
    for (v, omega) in [
        (0.04, 0.0),
        (0.04, 0.01),
        (0.03, -0.02),
        (0.0, 0.02),
        (0.0, 0.0),
    ] {
        let w = body_to_wheels(&p, v, omega);
        let (fv, lat, fo) = forward(&p, &w);
        assert!(close(fv, v, 1e-12), "{v} {omega}: {fv}");
        assert!(close(lat, 0.0, 1e-12), "{lat}");
        assert!(close(fo, omega, 1e-12), "{omega}: {fo}");
    }
    // A point turn seen by the forward kinematics is pure rotation.
    let (v, lat, omega) = forward(&p, &point_turn(&p, -0.01));
    assert!(v.abs() < 1e-12 && lat.abs() < 1e-12 && close(omega, -0.01, 1e-12));
}

#[test]
fn steer_sensitivity_is_the_derivative_of_the_fastest_corner() {
    let p = RoverPreset::ThesisSixWheel.params();
    let h = 1e-6;
    for k in [-0.6, -0.2, 0.0, 0.3, 0.6] {
        let (a, b) = (drive_angles(&p, k - h), drive_angles(&p, k + h));
        let numeric = (0..6)
            .map(|i| ((b[i] - a[i]) / (2.0 * h)).abs())
            .fold(0.0f64, f64::max);
        assert!(close(steer_sensitivity(&p, k), numeric, 1e-6), "k={k}");
    }
}
