//! What a request's `simulate` object holds: the rover, the controller and the
//! run's numerics, each with a documented default, decoded so that every error
//! names its field.

use super::model::{RoverParams, RoverSpec, check as finite_in};
use crate::field::{self, FieldError};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// Most samples a result may carry.
pub const MAX_SAMPLES: usize = 100_000;
/// Most integration steps one run may take; a longer run is refused up front so a
/// request cannot occupy a worker indefinitely.
pub const MAX_STEPS: u64 = 5_000_000;

/// Path-tracking controllers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerAlgorithm {
    /// Pure pursuit with adaptive lookahead and Nav2 Regulated Pure Pursuit-like
    /// curvature and approach speed regulation.
    #[default]
    PurePursuit,
    /// Stanley (front-axle cross-track and heading error), for comparison.
    Stanley,
}

/// Gains of the speed PID; its output is the commanded acceleration (m/s^2),
/// clamped to the rover's `max_accel_m_s2`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields, default)]
pub struct SpeedPid {
    /// Proportional gain, 1/s (default 2).
    pub kp: f64,
    /// Integral gain, 1/s^2 (default 0.1).
    pub ki: f64,
    /// Derivative gain, dimensionless (default 0).
    pub kd: f64,
}

impl Default for SpeedPid {
    fn default() -> Self {
        Self {
            kp: 2.0,
            ki: 0.1,
            kd: 0.0,
        }
    }
}

/// The path follower and its gains.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerSettings {
    /// `pure-pursuit` (default) or `stanley`.
    pub algorithm: ControllerAlgorithm,
    /// Target speed, m/s (default: the rover's `max_speed_m_s`; never above it).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speed_m_s: Option<f64>,
    /// Pure pursuit lookahead = speed x this time, s (default 1.5, as Nav2 RPP).
    pub lookahead_time_s: f64,
    /// Lower clamp of the lookahead, m (default 0.5).
    pub min_lookahead_m: f64,
    /// Upper clamp of the lookahead, m (default 2.0).
    pub max_lookahead_m: f64,
    /// Below this turn radius the speed is scaled by radius / this, m (default 3).
    pub regulated_min_radius_m: f64,
    /// Within this distance of the goal the speed is scaled by distance / this, m
    /// (default 1).
    pub approach_distance_m: f64,
    /// Floor of the approach scaling, as a fraction of the target speed (default 0.1).
    pub min_approach_speed_ratio: f64,
    /// The goal counts as reached within this distance, m (default 0.1).
    pub goal_tolerance_m: f64,
    /// Turn in place when the heading error exceeds this, degrees (default 45);
    /// needs a rover whose corners reach the point-turn angles.
    pub rotate_in_place_deg: f64,
    /// A point turn ends once the heading error is below this, degrees (default 5).
    pub rotate_exit_deg: f64,
    /// Point-turn yaw rate per radian of heading error, 1/s (default 1); the
    /// rate is capped by the wheel speed limit.
    pub rotate_gain: f64,
    /// Stanley cross-track gain k, 1/s (default 1).
    pub stanley_gain: f64,
    /// Stanley softening speed, m/s (default 0.1): keeps the law tame at low speed.
    pub stanley_softening_m_s: f64,
    /// First-order lag of the steering actuators, s (default 0.2; a lag shorter
    /// than the time step acts as the time step).
    pub steer_time_constant_s: f64,
    /// Gains of the speed PID (default kp 2, ki 0.1, kd 0).
    pub speed_pid: SpeedPid,
}

impl Default for ControllerSettings {
    fn default() -> Self {
        Self {
            algorithm: ControllerAlgorithm::PurePursuit,
            speed_m_s: None,
            lookahead_time_s: 1.5,
            min_lookahead_m: 0.5,
            max_lookahead_m: 2.0,
            regulated_min_radius_m: 3.0,
            approach_distance_m: 1.0,
            min_approach_speed_ratio: 0.1,
            goal_tolerance_m: 0.1,
            rotate_in_place_deg: 45.0,
            rotate_exit_deg: 5.0,
            rotate_gain: 1.0,
            stanley_gain: 1.0,
            stanley_softening_m_s: 0.1,
            steer_time_constant_s: 0.2,
            speed_pid: SpeedPid::default(),
        }
    }
}

/// A request's `simulate` object (`true` means all defaults).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields, default)]
pub struct SimulationSettings {
    /// The rover: a preset (default `thesis-six-wheel`) and field overrides.
    pub rover: RoverSpec,
    /// The path follower and its gains (default: `pure-pursuit` with its defaults).
    pub controller: ControllerSettings,
    /// Integration step, s (default 0.05).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dt_s: Option<f64>,
    /// Most samples in the returned time series, evenly spaced in time, first and
    /// last included (default 500; 0 returns none). Metrics use every step.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_samples: Option<usize>,
    /// Simulated time after which the run stops short of the goal, s (default
    /// 60 + 5 x path length / target speed).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_duration_s: Option<f64>,
    /// Starting heading, degrees counter-clockwise from +x (default: along the
    /// path's first segment).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub initial_heading_deg: Option<f64>,
    /// A cross-track error beyond this makes the run infeasible, m (default 1):
    /// the rover would be on ground the planner did not check.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_cross_track_m: Option<f64>,
}

/// How a job request's `simulate` field is written: `true`/`false`, or a settings
/// object (which means `true`). Used for the request schema only.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(untagged)]
pub enum SimulateField {
    /// `true`: simulate with all defaults; `false`: no simulation.
    Enabled(bool),
    /// Simulate with these settings.
    Settings(Box<SimulationSettings>),
}

/// Settings after defaults and validation: what a run uses.
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    pub rover: RoverParams,
    pub controller: ControllerSettings,
    pub speed: f64,
    pub dt: f64,
    pub max_samples: usize,
    pub max_duration_s: Option<f64>,
    pub initial_heading: Option<f64>,
    pub max_cross_track_m: f64,
}

impl SimulationSettings {
    /// Decodes `true` (every default) or a settings object. Unknown fields are
    /// refused and range errors name their field; paths are relative to this
    /// object (wrap with [`FieldError::within`] for `simulate.`).
    pub fn from_value(value: serde_json::Value) -> Result<Self, FieldError> {
        match value {
            serde_json::Value::Bool(true) => Ok(Self::default()),
            v @ serde_json::Value::Object(_) => {
                let s: Self = field::from_value(v)?;
                s.resolve().map_err(|mut e| e.swap_remove(0))?;
                Ok(s)
            }
            other => Err(FieldError::new(
                "",
                format!("expected true or a settings object (got {other})"),
            )),
        }
    }

    /// As a job request reads its `simulate` field: absent, `null` or `false` is no
    /// simulation, `true` or an object is one.
    pub fn from_request_value(value: serde_json::Value) -> Result<Option<Self>, FieldError> {
        match value {
            serde_json::Value::Null | serde_json::Value::Bool(false) => Ok(None),
            v => Self::from_value(v).map(Some),
        }
    }

    /// Applies the defaults and checks every range; all errors, each naming its
    /// field.
    pub fn resolve(&self) -> Result<Resolved, Vec<FieldError>> {
        let mut errs: Vec<FieldError> = Vec::new();
        let rover = match self.rover.resolve() {
            Ok(r) => Some(r),
            Err(e) => {
                errs.extend(e.into_iter().map(|e| e.within("rover")));
                None
            }
        };
        let c = &self.controller;
        let f = |n: &str| format!("controller.{n}");
        if let Some(v) = c.speed_m_s {
            finite_in(&mut errs, &f("speed_m_s"), v, 0.0, false, 50.0);
        }
        finite_in(
            &mut errs,
            &f("lookahead_time_s"),
            c.lookahead_time_s,
            0.0,
            true,
            100.0,
        );
        finite_in(
            &mut errs,
            &f("min_lookahead_m"),
            c.min_lookahead_m,
            0.0,
            false,
            1e3,
        );
        finite_in(
            &mut errs,
            &f("max_lookahead_m"),
            c.max_lookahead_m,
            0.0,
            false,
            1e3,
        );
        if c.max_lookahead_m < c.min_lookahead_m {
            errs.push(FieldError::new(
                f("max_lookahead_m"),
                format!(
                    "must be at least min_lookahead_m = {} (got {})",
                    c.min_lookahead_m, c.max_lookahead_m
                ),
            ));
        }
        finite_in(
            &mut errs,
            &f("regulated_min_radius_m"),
            c.regulated_min_radius_m,
            0.0,
            true,
            1e4,
        );
        finite_in(
            &mut errs,
            &f("approach_distance_m"),
            c.approach_distance_m,
            0.0,
            true,
            1e4,
        );
        finite_in(
            &mut errs,
            &f("min_approach_speed_ratio"),
            c.min_approach_speed_ratio,
            0.0,
            false,
            1.0,
        );
        finite_in(
            &mut errs,
            &f("goal_tolerance_m"),
            c.goal_tolerance_m,
            0.0,
            false,
            1e3,
        );
        finite_in(
            &mut errs,
            &f("rotate_in_place_deg"),
            c.rotate_in_place_deg,
            0.0,
            false,
            180.0,
        );
        finite_in(
            &mut errs,
            &f("rotate_exit_deg"),
            c.rotate_exit_deg,
            0.0,
            false,
            180.0,
        );
        if c.rotate_exit_deg > c.rotate_in_place_deg {
            errs.push(FieldError::new(
                f("rotate_exit_deg"),
                format!(
                    "must not exceed rotate_in_place_deg = {} (got {})",
                    c.rotate_in_place_deg, c.rotate_exit_deg
                ),
            ));
        }
        finite_in(
            &mut errs,
            &f("rotate_gain"),
            c.rotate_gain,
            0.0,
            false,
            100.0,
        );
        finite_in(
            &mut errs,
            &f("stanley_gain"),
            c.stanley_gain,
            0.0,
            true,
            100.0,
        );
        finite_in(
            &mut errs,
            &f("stanley_softening_m_s"),
            c.stanley_softening_m_s,
            0.0,
            false,
            100.0,
        );
        finite_in(
            &mut errs,
            &f("steer_time_constant_s"),
            c.steer_time_constant_s,
            0.0,
            true,
            100.0,
        );
        for (n, v) in [
            ("kp", c.speed_pid.kp),
            ("ki", c.speed_pid.ki),
            ("kd", c.speed_pid.kd),
        ] {
            finite_in(&mut errs, &f(&format!("speed_pid.{n}")), v, 0.0, true, 1e3);
        }
        let dt = self.dt_s.unwrap_or(0.05);
        finite_in(&mut errs, "dt_s", dt, 1e-4, true, 1.0);
        let max_samples = self.max_samples.unwrap_or(500);
        if max_samples > MAX_SAMPLES {
            errs.push(FieldError::new(
                "max_samples",
                format!("must be at most {MAX_SAMPLES} (got {max_samples})"),
            ));
        }
        if let Some(d) = self.max_duration_s {
            finite_in(&mut errs, "max_duration_s", d, 0.0, false, 1e9);
            if d.is_finite() && dt.is_finite() && dt > 0.0 && (d / dt) > MAX_STEPS as f64 {
                errs.push(FieldError::new(
                    "max_duration_s",
                    format!(
                        "{d} s at dt_s {dt} would take more than {MAX_STEPS} steps; shorten it or raise dt_s"
                    ),
                ));
            }
        }
        if let Some(h) = self.initial_heading_deg {
            finite_in(&mut errs, "initial_heading_deg", h, -360.0, true, 360.0);
        }
        let max_ct = self.max_cross_track_m.unwrap_or(1.0);
        finite_in(&mut errs, "max_cross_track_m", max_ct, 0.0, false, 1e4);
        if !errs.is_empty() {
            return Err(errs);
        }
        let rover = rover.expect("no errors means the rover resolved");
        let speed = c
            .speed_m_s
            .unwrap_or(rover.max_speed_m_s)
            .min(rover.max_speed_m_s);
        Ok(Resolved {
            rover,
            controller: c.clone(),
            speed,
            dt,
            max_samples,
            max_duration_s: self.max_duration_s,
            initial_heading: self.initial_heading_deg.map(f64::to_radians),
            max_cross_track_m: max_ct,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn true_and_empty_object_are_the_defaults() {
        let a = SimulationSettings::from_value(json!(true)).unwrap();
        let b = SimulationSettings::from_value(json!({})).unwrap();
        assert_eq!(a, b);
        let r = a.resolve().unwrap();
        assert_eq!(r.dt, 0.05);
        assert_eq!(r.max_samples, 500);
        assert_eq!(r.speed, r.rover.max_speed_m_s);
        assert_eq!(
            SimulationSettings::from_request_value(json!(false)).unwrap(),
            None
        );
    }

    #[test]
    fn errors_name_the_field() {
        let cases = [
            (json!({"bogus": 1}), "bogus"),
            (
                json!({"controller": {"lookahed_time_s": 1}}),
                "controller.lookahed_time_s",
            ),
            (json!({"rover": {"preset": "mars"}}), "rover.preset"),
            (json!({"rover": {"d1": -0.5}}), "rover.d1"),
            (json!({"rover": {"mass_kg": "heavy"}}), "rover.mass_kg"),
            (json!({"dt_s": 0}), "dt_s"),
            (json!({"max_samples": 1000000}), "max_samples"),
            (
                json!({"controller": {"speed_pid": {"kp": -1}}}),
                "controller.speed_pid.kp",
            ),
            (
                json!({"controller": {"min_lookahead_m": 3, "max_lookahead_m": 1}}),
                "controller.max_lookahead_m",
            ),
            (json!({"max_duration_s": 1e8}), "max_duration_s"),
            (json!(3), ""),
        ];
        for (v, field) in cases {
            let e = SimulationSettings::from_value(v.clone()).unwrap_err();
            assert_eq!(e.field, field, "{v}: {e}");
            assert!(!e.message.is_empty());
        }
        let e = SimulationSettings::from_value(json!({"bogus": 1})).unwrap_err();
        assert!(e.message.contains("bogus"), "{e}");
    }
}
