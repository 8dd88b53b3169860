//! Per-wheel kinematics of a six-wheel rover with four steered corners.
//!
//! A rigid body moving at forward speed `v` and yaw rate `omega` (body frame x
//! forward, y left, origin on the middle axle) moves a wheel at `(x, y)` with
//! velocity `(v - omega y, omega x)`. Each wheel is steered along that velocity and
//! spun at its magnitude over the wheel radius. For `omega = v / R` this reduces to
//! the closed forms of `anchors.md` (OSR `rover.py`): front corners at
//! `atan2(d3, R -/+ d1)`, rears the same with `d2` and opposite sign, corner speeds
//! `(v/R) hypot(R -/+ d1, d3) / r`, middle `(v/R)(R -/+ d4) / r`; for `v = 0` it is
//! the point turn. Angles are kept in (-90, 90] degrees: a wheel whose velocity
//! points backwards is steered the other way round and spun backwards, as a real
//! steering joint with limited travel does.

use super::model::RoverParams;
use nalgebra::{Matrix3, Vector3};

/// Steering angles (radians, positive = towards the left) and signed wheel speeds
/// (rad/s, positive = rolling forward) in wheel order FL, FR, ML, MR, RL, RR.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelState {
    pub steer_rad: [f64; 6],
    pub speed_rad_s: [f64; 6],
}

impl WheelState {
    /// Largest wheel angular speed in magnitude.
    pub fn max_speed(&self) -> f64 {
        self.speed_rad_s.iter().fold(0.0f64, |m, w| m.max(w.abs()))
    }
}

/// Angle of a wheel velocity folded into (-pi/2, pi/2] with the matching sign.
fn fold(vx: f64, vy: f64) -> (f64, f64) {
    let speed = vx.hypot(vy);
    if speed == 0.0 {
        return (0.0, 0.0);
    }
    let a = vy.atan2(vx);
    let half = std::f64::consts::FRAC_PI_2;
    if a > half {
        (a - std::f64::consts::PI, -speed)
    } else if a <= -half {
        (a + std::f64::consts::PI, -speed)
    } else {
        (a, speed)
    }
}

/// Wheel angles and speeds for a body motion `(v, omega)`.
pub fn body_to_wheels(p: &RoverParams, v: f64, omega: f64) -> WheelState {
    let mut out = WheelState::default();
    for (i, [x, y]) in p.wheel_positions().into_iter().enumerate() {
        let (a, s) = fold(v - omega * y, omega * x);
        // The middle wheels are not steered: on the middle axle their velocity is
        // always along the body axis, so `a` is 0 there up to rounding.
        out.steer_rad[i] = if x == 0.0 { 0.0 } else { a };
        out.speed_rad_s[i] = s / p.wheel_radius_m;
    }
    out
}

/// Driving at speed `v` on curvature `kappa` (1/m, positive = turning left).
pub fn drive(p: &RoverParams, v: f64, kappa: f64) -> WheelState {
    body_to_wheels(p, v, v * kappa)
}

/// Turning on the spot at yaw rate `omega` (rad/s, positive = counter-clockwise).
pub fn point_turn(p: &RoverParams, omega: f64) -> WheelState {
    body_to_wheels(p, 0.0, omega)
}

/// Corner angles of a point turn: every corner perpendicular to its radius from
/// the centre, `-/+ atan(d3/d1)` at the front and `+/- atan(d2/d1)` at the rear.
/// They do not depend on the direction of rotation (only the wheel speeds do).
pub fn point_turn_angles(p: &RoverParams) -> [f64; 6] {
    let f = (p.d3 / p.d1).atan();
    let r = (p.d2 / p.d1).atan();
    [-f, f, 0.0, 0.0, r, -r]
}

/// The thesis's Ackermann relations (eqs. 4.7, 4.8): for a turn of radius `r`
/// about a point on the line of a wheelbase `l` and a track `w`, the inner and outer
/// wheel angles `atan(l / (r - w/2))` and `atan(l / (r + w/2))`, radians.
pub fn ackermann_angles(r: f64, l: f64, w: f64) -> (f64, f64) {
    ((l / (r - w / 2.0)).atan(), (l / (r + w / 2.0)).atan())
}

/// Largest body speed at curvature `kappa` for which no wheel exceeds
/// `max_wheel_speed_rad_s`. Wheel speeds are linear in `v` at a fixed curvature, so
/// the cap is the limit over the fastest wheel's speed per unit `v`; depending on
/// the geometry that is the outer corner or the outer middle wheel.
pub fn speed_cap(p: &RoverParams, kappa: f64) -> f64 {
    let per_unit = p
        .wheel_positions()
        .iter()
        .map(|[x, y]| (1.0 - kappa * y).hypot(kappa * x))
        .fold(0.0f64, f64::max);
    p.max_wheel_speed_rad_s * p.wheel_radius_m / per_unit
}

/// Largest point-turn yaw rate for which no wheel exceeds its limit.
pub fn point_turn_rate_cap(p: &RoverParams) -> f64 {
    let lever = p
        .wheel_positions()
        .iter()
        .map(|[x, y]| x.hypot(*y))
        .fold(0.0f64, f64::max);
    p.max_wheel_speed_rad_s * p.wheel_radius_m / lever
}

/// Whether the corners can reach the point-turn angles within `max_steer_deg`.
pub fn can_point_turn(p: &RoverParams) -> bool {
    let limit = p.max_steer_deg.to_radians() + 1e-12;
    point_turn_angles(p).iter().all(|a| a.abs() <= limit)
}

/// Largest curvature the rover may drive: `1 / min_turning_radius_m`, reduced if
/// the inner front or rear corner would need more than `max_steer_deg` there. The
/// inner corners steer most, `tan(delta) = l kappa / (1 - kappa d1)`, so the steer
/// limit gives `kappa = tan(delta_max) / (l + d1 tan(delta_max))`.
pub fn max_curvature(p: &RoverParams) -> f64 {
    let k_radius = 1.0 / p.min_turning_radius_m;
    let t = p.max_steer_deg.to_radians().tan();
    let l = p.d2.max(p.d3);
    // At 90 degrees tan is huge and the steer limit is no limit.
    let k_steer = if t.is_finite() && t < 1e12 {
        t / (l + p.d1 * t)
    } else {
        f64::INFINITY
    };
    k_radius.min(k_steer)
}

/// Steering angles (radians) of the four corners when driving on curvature
/// `kappa`; middle entries are 0. Independent of speed.
pub fn drive_angles(p: &RoverParams, kappa: f64) -> [f64; 6] {
    let mut out = [0.0; 6];
    for (i, [x, y]) in p.wheel_positions().into_iter().enumerate() {
        if x != 0.0 {
            out[i] = fold(1.0 - kappa * y, kappa * x).0;
        }
    }
    out
}

/// How fast the fastest corner turns per unit change of curvature,
/// `max |d delta / d kappa| = |x| / ((1 - kappa y)^2 + (kappa x)^2)` over the
/// corners: converts the steering rate limit into a curvature rate limit.
pub fn steer_sensitivity(p: &RoverParams, kappa: f64) -> f64 {
    p.wheel_positions()
        .iter()
        .filter(|[x, _]| *x != 0.0)
        .map(|[x, y]| x.abs() / ((1.0 - kappa * y).powi(2) + (kappa * x).powi(2)))
        .fold(0.0f64, f64::max)
}

/// Forward kinematics: the body velocity `(v, v_lateral, omega)` that best explains
/// the six wheels' angles and speeds, in the least-squares sense (exact when the
/// wheels agree, as the inverse kinematics makes them).
pub fn forward(p: &RoverParams, w: &WheelState) -> (f64, f64, f64) {
    // Each wheel i contributes two equations: vx - omega y_i = u_i cos(delta_i),
    // vy + omega x_i = u_i sin(delta_i), with u_i = r * wheel speed.
    let mut ata = Matrix3::<f64>::zeros();
    let mut atb = Vector3::<f64>::zeros();
    for (i, [x, y]) in p.wheel_positions().into_iter().enumerate() {
        let u = w.speed_rad_s[i] * p.wheel_radius_m;
        let (s, c) = w.steer_rad[i].sin_cos();
        for (row, rhs) in [
            (Vector3::new(1.0, 0.0, -y), u * c),
            (Vector3::new(0.0, 1.0, x), u * s),
        ] {
            ata += row * row.transpose();
            atb += row * rhs;
        }
    }
    match ata.cholesky() {
        Some(ch) => {
            let sol = ch.solve(&atb);
            (sol[0], sol[1], sol[2])
        }
        None => (0.0, 0.0, 0.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rover::model::RoverPreset;

    #[test]
    fn fold_keeps_angles_in_the_steering_range() {
        let (a, s) = fold(-1.0, 0.0);
        assert!(a.abs() < 1e-12 && s == -1.0);
        let (a, s) = fold(-1.0, 1.0);
        assert!((a + std::f64::consts::FRAC_PI_4).abs() < 1e-12 && s < 0.0);
    }

    #[test]
    fn steer_limit_caps_curvature() {
        let mut p = RoverPreset::OpenSourceRover.params();
        p.max_steer_deg = 30.0;
        let k = max_curvature(&p);
        let a = drive_angles(&p, k);
        let worst = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!((worst.to_degrees() - 30.0).abs() < 1e-9, "{worst}");
    }
}
