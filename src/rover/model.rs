//! The rover: geometry, limits and power figures, with named presets that a request
//! can start from and override field by field.
//!
//! Geometry follows the JPL Open Source Rover convention (`anchors.md`): body frame
//! x forward, y left, origin on the middle axle between the middle wheels (the turn
//! centre of a rover with four steered corners lies on that axle). `d1` is the
//! corner half-track, `d2` the distance from the centre to the rear axle, `d3` to
//! the front axle, `d4` the middle half-track.

use crate::field::FieldError;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// Standard gravity, m/s^2.
pub const G: f64 = 9.80665;

/// Wheel order used everywhere: front-left, front-right, middle-left, middle-right,
/// rear-left, rear-right.
pub const WHEEL_NAMES: [&str; 6] = ["FL", "FR", "ML", "MR", "RL", "RR"];

/// Named starting points for the rover parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "kebab-case")]
pub enum RoverPreset {
    /// The thesis's simplified Perseverance-like rover, sized after the MathWorks
    /// Mars Rover model the thesis adapted (chassis 2 m x 1.761 m, wheel radius
    /// 0.215 m): axles at the chassis ends, d2 = d3 = 1.0 m, wheels at its sides,
    /// d1 = d4 = 0.88 m; 600 kg with the centre of gravity 0.6 m up; 0.2 m/s (five
    /// times Perseverance, so a 50 m scene takes minutes, not hours) with wheels
    /// good for 1.2 rad/s; corners +/-70 deg at 30 deg/s, turns down to 1.5 m; the
    /// thesis's 30 deg slope limit as the tilt limit.
    #[default]
    ThesisSixWheel,
    /// NASA Perseverance: 1025 kg, wheels 0.525 m in diameter, top speed about
    /// 4.2 cm/s, software tilt limit 30 deg. Axles estimated from the overall
    /// 3 m x 2.7 m size and Curiosity's 2.2 m wheelbase: d2 = d3 = 1.1 m,
    /// d1 = d4 = 1.15 m; centre of gravity 1.0 m up.
    Perseverance,
    /// The JPL Open Source Rover: d1 = 0.184, d2 = d3 = 0.267, d4 = 0.2556,
    /// r = 0.075 m (osr-rover-code); 12 kg, 0.3 m/s and the power figures are
    /// estimates.
    OpenSourceRover,
}

impl RoverPreset {
    pub const NAMES: [&'static str; 3] = ["thesis-six-wheel", "perseverance", "open-source-rover"];

    /// The full parameter set of this preset.
    pub fn params(self) -> RoverParams {
        match self {
            RoverPreset::ThesisSixWheel => RoverParams {
                preset: self,
                d1: 0.88,
                d2: 1.0,
                d3: 1.0,
                d4: 0.88,
                wheel_radius_m: 0.215,
                mass_kg: 600.0,
                cg_height_m: 0.6,
                max_speed_m_s: 0.2,
                max_wheel_speed_rad_s: 1.2,
                max_accel_m_s2: 0.1,
                max_steer_deg: 70.0,
                max_steer_rate_deg_s: 30.0,
                min_turning_radius_m: 1.5,
                max_tilt_deg: 30.0,
                slowdown_start_deg: 10.0,
                min_slope_speed_factor: 0.3,
                rolling_resistance: 0.15,
                drive_efficiency: 0.7,
                steering_power_w: 10.0,
                idle_power_w: 20.0,
            },
            RoverPreset::Perseverance => RoverParams {
                preset: self,
                d1: 1.15,
                d2: 1.1,
                d3: 1.1,
                d4: 1.15,
                wheel_radius_m: 0.2625,
                mass_kg: 1025.0,
                cg_height_m: 1.0,
                max_speed_m_s: 0.042,
                // 0.0525 m/s at the rim of a 0.2625 m wheel: headroom above the
                // 0.042 m/s cruise for the outer wheels in a turn.
                max_wheel_speed_rad_s: 0.2,
                max_accel_m_s2: 0.01,
                max_steer_deg: 90.0,
                max_steer_rate_deg_s: 10.0,
                min_turning_radius_m: 1.5,
                max_tilt_deg: 30.0,
                slowdown_start_deg: 10.0,
                min_slope_speed_factor: 0.3,
                rolling_resistance: 0.15,
                drive_efficiency: 0.6,
                steering_power_w: 15.0,
                idle_power_w: 40.0,
            },
            RoverPreset::OpenSourceRover => RoverParams {
                preset: self,
                d1: 0.184,
                d2: 0.267,
                d3: 0.267,
                d4: 0.2556,
                wheel_radius_m: 0.075,
                mass_kg: 12.0,
                cg_height_m: 0.2,
                max_speed_m_s: 0.3,
                max_wheel_speed_rad_s: 5.0,
                max_accel_m_s2: 0.5,
                max_steer_deg: 90.0,
                max_steer_rate_deg_s: 180.0,
                min_turning_radius_m: 0.4,
                max_tilt_deg: 30.0,
                slowdown_start_deg: 10.0,
                min_slope_speed_factor: 0.3,
                rolling_resistance: 0.15,
                drive_efficiency: 0.5,
                steering_power_w: 2.0,
                idle_power_w: 5.0,
            },
        }
    }
}

/// The rover parameters a simulation used (the result's `rover`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RoverParams {
    /// The preset these parameters started from.
    pub preset: RoverPreset,
    /// Corner wheel half-track, m.
    pub d1: f64,
    /// Centre (middle axle) to rear axle, m.
    pub d2: f64,
    /// Centre (middle axle) to front axle, m.
    pub d3: f64,
    /// Middle wheel half-track, m.
    pub d4: f64,
    /// Wheel radius, m.
    pub wheel_radius_m: f64,
    /// Total rover mass, kg.
    pub mass_kg: f64,
    /// Height of the centre of gravity above the ground, m (static tip-over angles).
    pub cg_height_m: f64,
    /// Cruise (top) speed of the body, m/s.
    pub max_speed_m_s: f64,
    /// Largest wheel angular speed, rad/s; the body speed is capped so that no
    /// wheel exceeds it.
    pub max_wheel_speed_rad_s: f64,
    /// Largest acceleration or deceleration, m/s^2.
    pub max_accel_m_s2: f64,
    /// Largest corner steering angle either way, degrees (0, 90].
    pub max_steer_deg: f64,
    /// Largest corner steering rate, degrees per second.
    pub max_steer_rate_deg_s: f64,
    /// Smallest turn radius while driving (point turns aside), m; must exceed the
    /// half-tracks so the inner wheels never stand still.
    pub min_turning_radius_m: f64,
    /// Largest body tilt (pitch and roll combined) the rover may drive on, degrees.
    pub max_tilt_deg: f64,
    /// Tilt at which the slope speed limit starts to bite, degrees.
    pub slowdown_start_deg: f64,
    /// Fraction of the cruise speed left at `max_tilt_deg` (linear in between).
    pub min_slope_speed_factor: f64,
    /// Rolling-resistance coefficient Crr (0.1-0.2 on regolith).
    pub rolling_resistance: f64,
    /// Battery-to-wheel efficiency of the drive train, (0, 1].
    pub drive_efficiency: f64,
    /// Electrical power while steering actuators move at full rate, W.
    pub steering_power_w: f64,
    /// Constant electrical load (avionics, heaters), W.
    pub idle_power_w: f64,
}

impl Default for RoverParams {
    fn default() -> Self {
        RoverPreset::default().params()
    }
}

/// The request's `rover` object: a preset and any fields to override.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RoverSpec {
    /// Preset to start from (default `thesis-six-wheel`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub preset: Option<RoverPreset>,
    /// Corner wheel half-track, m, in (0, 100]. Default: the preset's (thesis-six-wheel
    /// 0.88, perseverance 1.15, open-source-rover 0.184).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub d1: Option<f64>,
    /// Centre (middle axle) to rear axle, m, in (0, 100]. Default: the preset's
    /// (thesis-six-wheel 1.0, perseverance 1.1, open-source-rover 0.267).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub d2: Option<f64>,
    /// Centre (middle axle) to front axle, m, in (0, 100]. Default: the preset's
    /// (thesis-six-wheel 1.0, perseverance 1.1, open-source-rover 0.267).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub d3: Option<f64>,
    /// Middle wheel half-track, m, in (0, 100]. Default: the preset's (thesis-six-wheel
    /// 0.88, perseverance 1.15, open-source-rover 0.2556).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub d4: Option<f64>,
    /// Wheel radius, m, in (0, 10]. Default: the preset's (thesis-six-wheel 0.215,
    /// perseverance 0.2625, open-source-rover 0.075).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wheel_radius_m: Option<f64>,
    /// Total rover mass, kg, in (0, 1e6]. Default: the preset's (thesis-six-wheel 600,
    /// perseverance 1025, open-source-rover 12).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_kg: Option<f64>,
    /// Height of the centre of gravity above the ground, m, in (0, 100]. Default: the
    /// preset's (thesis-six-wheel 0.6, perseverance 1.0, open-source-rover 0.2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cg_height_m: Option<f64>,
    /// Cruise (top) speed of the body, m/s, in (0, 50]. Default: the preset's
    /// (thesis-six-wheel 0.2, perseverance 0.042, open-source-rover 0.3).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_speed_m_s: Option<f64>,
    /// Largest wheel angular speed, rad/s, in (0, 1000]. Default: the preset's
    /// (thesis-six-wheel 1.2, perseverance 0.2, open-source-rover 5.0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_wheel_speed_rad_s: Option<f64>,
    /// Largest acceleration or deceleration, m/s^2, in (0, 100]. Default: the preset's
    /// (thesis-six-wheel 0.1, perseverance 0.01, open-source-rover 0.5).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_accel_m_s2: Option<f64>,
    /// Largest corner steering angle either way, deg, in (0, 90]. Default: the preset's
    /// (thesis-six-wheel 70, perseverance 90, open-source-rover 90).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_steer_deg: Option<f64>,
    /// Largest corner steering rate, deg/s, in (0, 10000]. Default: the preset's
    /// (thesis-six-wheel 30, perseverance 10, open-source-rover 180).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_steer_rate_deg_s: Option<f64>,
    /// Smallest turn radius while driving, m, in (0, 10000] and greater than max(d1, d4).
    /// Default: the preset's (thesis-six-wheel 1.5, perseverance 1.5, open-source-rover
    /// 0.4).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_turning_radius_m: Option<f64>,
    /// Largest body tilt (pitch and roll combined) the rover may drive on, deg, in (0, 89].
    /// Default: the preset's (30 for every preset).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_tilt_deg: Option<f64>,
    /// Tilt at which the slope speed limit starts to bite, deg, in [0, 89] and at most
    /// `max_tilt_deg`. Default: the preset's (10 for every preset).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slowdown_start_deg: Option<f64>,
    /// Fraction of the cruise speed left at `max_tilt_deg` (linear in between), in (0, 1].
    /// Default: the preset's (0.3 for every preset).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_slope_speed_factor: Option<f64>,
    /// Rolling-resistance coefficient Crr, dimensionless, in [0, 2]. Default: the preset's
    /// (0.15 for every preset).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rolling_resistance: Option<f64>,
    /// Battery-to-wheel efficiency of the drive train, in (0, 1]. Default: the preset's
    /// (thesis-six-wheel 0.7, perseverance 0.6, open-source-rover 0.5).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drive_efficiency: Option<f64>,
    /// Electrical power while steering actuators move at full rate, W, in [0, 1e6].
    /// Default: the preset's (thesis-six-wheel 10, perseverance 15, open-source-rover 2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steering_power_w: Option<f64>,
    /// Constant electrical load (avionics, heaters), W, in [0, 1e6]. Default: the preset's
    /// (thesis-six-wheel 20, perseverance 40, open-source-rover 5).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub idle_power_w: Option<f64>,
}

/// Checks `lo < v` (or `lo <= v` when `closed_lo`) and `v <= hi`, naming the field
/// (rover parameters and simulation settings alike).
pub(super) fn check(
    errs: &mut Vec<FieldError>,
    name: &str,
    v: f64,
    lo: f64,
    closed_lo: bool,
    hi: f64,
) {
    let ok_lo = if closed_lo { v >= lo } else { v > lo };
    if !(v.is_finite() && ok_lo && v <= hi) {
        let open = if closed_lo { "[" } else { "(" };
        errs.push(FieldError::new(
            name,
            format!("must be a finite number in {open}{lo}, {hi}] (got {v})"),
        ));
    }
}

impl RoverSpec {
    /// The preset with the overrides applied, validated; errors name fields
    /// relative to the `rover` object.
    pub fn resolve(&self) -> Result<RoverParams, Vec<FieldError>> {
        let mut p = self.preset.unwrap_or_default().params();
        macro_rules! apply {
            ($($f:ident),*) => { $( if let Some(v) = self.$f { p.$f = v; } )* };
        }
        apply!(
            d1,
            d2,
            d3,
            d4,
            wheel_radius_m,
            mass_kg,
            cg_height_m,
            max_speed_m_s,
            max_wheel_speed_rad_s,
            max_accel_m_s2,
            max_steer_deg,
            max_steer_rate_deg_s,
            min_turning_radius_m,
            max_tilt_deg,
            slowdown_start_deg,
            min_slope_speed_factor,
            rolling_resistance,
            drive_efficiency,
            steering_power_w,
            idle_power_w
        );
        let errs = p.validate();
        if errs.is_empty() { Ok(p) } else { Err(errs) }
    }
}

impl RoverParams {
    /// Range checks on every field and the geometric consistency the kinematics
    /// relies on. Bounds are generous: they exclude nonsense, not unusual rovers.
    pub fn validate(&self) -> Vec<FieldError> {
        let mut e = Vec::new();
        for (name, v) in [
            ("d1", self.d1),
            ("d2", self.d2),
            ("d3", self.d3),
            ("d4", self.d4),
        ] {
            check(&mut e, name, v, 0.0, false, 100.0);
        }
        check(
            &mut e,
            "wheel_radius_m",
            self.wheel_radius_m,
            0.0,
            false,
            10.0,
        );
        check(&mut e, "mass_kg", self.mass_kg, 0.0, false, 1e6);
        check(&mut e, "cg_height_m", self.cg_height_m, 0.0, false, 100.0);
        check(
            &mut e,
            "max_speed_m_s",
            self.max_speed_m_s,
            0.0,
            false,
            50.0,
        );
        check(
            &mut e,
            "max_wheel_speed_rad_s",
            self.max_wheel_speed_rad_s,
            0.0,
            false,
            1e3,
        );
        check(
            &mut e,
            "max_accel_m_s2",
            self.max_accel_m_s2,
            0.0,
            false,
            100.0,
        );
        check(
            &mut e,
            "max_steer_deg",
            self.max_steer_deg,
            0.0,
            false,
            90.0,
        );
        check(
            &mut e,
            "max_steer_rate_deg_s",
            self.max_steer_rate_deg_s,
            0.0,
            false,
            1e4,
        );
        check(
            &mut e,
            "min_turning_radius_m",
            self.min_turning_radius_m,
            0.0,
            false,
            1e4,
        );
        check(&mut e, "max_tilt_deg", self.max_tilt_deg, 0.0, false, 89.0);
        check(
            &mut e,
            "slowdown_start_deg",
            self.slowdown_start_deg,
            0.0,
            true,
            89.0,
        );
        check(
            &mut e,
            "min_slope_speed_factor",
            self.min_slope_speed_factor,
            0.0,
            false,
            1.0,
        );
        check(
            &mut e,
            "rolling_resistance",
            self.rolling_resistance,
            0.0,
            true,
            2.0,
        );
        check(
            &mut e,
            "drive_efficiency",
            self.drive_efficiency,
            0.0,
            false,
            1.0,
        );
        check(
            &mut e,
            "steering_power_w",
            self.steering_power_w,
            0.0,
            true,
            1e6,
        );
        check(&mut e, "idle_power_w", self.idle_power_w, 0.0, true, 1e6);
        if e.is_empty() {
            let half = self.d1.max(self.d4);
            if self.min_turning_radius_m <= half {
                e.push(FieldError::new(
                    "min_turning_radius_m",
                    format!(
                        "must exceed the larger half-track max(d1, d4) = {half} m, or the inner wheels would stop or reverse (got {})",
                        self.min_turning_radius_m
                    ),
                ));
            }
            if self.slowdown_start_deg > self.max_tilt_deg {
                e.push(FieldError::new(
                    "slowdown_start_deg",
                    format!(
                        "must not exceed max_tilt_deg = {} (got {})",
                        self.max_tilt_deg, self.slowdown_start_deg
                    ),
                ));
            }
        }
        e
    }

    /// Body-frame positions `[x, y]` of the six contact points, in wheel order.
    pub fn wheel_positions(&self) -> [[f64; 2]; 6] {
        [
            [self.d3, self.d1],
            [self.d3, -self.d1],
            [0.0, self.d4],
            [0.0, -self.d4],
            [-self.d2, self.d1],
            [-self.d2, -self.d1],
        ]
    }

    /// Static lateral tip-over angle atan((track/2) / h_cg), degrees, taking the
    /// narrower of the corner and middle tracks.
    pub fn tip_over_lateral_deg(&self) -> f64 {
        (self.d1.min(self.d4) / self.cg_height_m)
            .atan()
            .to_degrees()
    }

    /// Static longitudinal tip-over angle, degrees: nose up the CG moves towards
    /// the rear axle (`d2`), nose down towards the front one (`d3`).
    pub fn tip_over_longitudinal_deg(&self, pitch_deg: f64) -> f64 {
        let lever = if pitch_deg >= 0.0 { self.d2 } else { self.d3 };
        (lever / self.cg_height_m).atan().to_degrees()
    }

    /// The speed the slope allows at a body tilt: full speed up to
    /// `slowdown_start_deg`, falling linearly to `min_slope_speed_factor` of it at
    /// `max_tilt_deg` and staying there beyond (the verdict reports the excess).
    pub fn slope_speed_limit(&self, tilt_deg: f64) -> f64 {
        let span = self.max_tilt_deg - self.slowdown_start_deg;
        let f = if tilt_deg <= self.slowdown_start_deg {
            1.0
        } else if span <= 0.0 || tilt_deg >= self.max_tilt_deg {
            self.min_slope_speed_factor
        } else {
            let u = (tilt_deg - self.slowdown_start_deg) / span;
            1.0 - u * (1.0 - self.min_slope_speed_factor)
        };
        self.max_speed_m_s * f
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_are_valid_and_overrides_apply() {
        for preset in [
            RoverPreset::ThesisSixWheel,
            RoverPreset::Perseverance,
            RoverPreset::OpenSourceRover,
        ] {
            assert!(preset.params().validate().is_empty(), "{preset:?}");
        }
        let spec = RoverSpec {
            preset: Some(RoverPreset::OpenSourceRover),
            mass_kg: Some(20.0),
            ..RoverSpec::default()
        };
        let p = spec.resolve().unwrap();
        assert_eq!(p.mass_kg, 20.0);
        assert_eq!(p.d4, 0.2556);
        let bad = RoverSpec {
            d1: Some(-1.0),
            ..RoverSpec::default()
        };
        assert_eq!(bad.resolve().unwrap_err()[0].field, "d1");
        let tight = RoverSpec {
            min_turning_radius_m: Some(0.5),
            ..RoverSpec::default()
        };
        assert_eq!(
            tight.resolve().unwrap_err()[0].field,
            "min_turning_radius_m"
        );
    }

    #[test]
    fn slope_limit_is_linear_between_the_two_angles() {
        let p = RoverParams::default(); // 0.2 m/s, 10..30 deg, factor 0.3
        assert_eq!(p.slope_speed_limit(5.0), 0.2);
        assert!((p.slope_speed_limit(20.0) - 0.2 * 0.65).abs() < 1e-12);
        assert!((p.slope_speed_limit(40.0) - 0.06).abs() < 1e-12);
    }
}
