//! One integration step, as the methods [`super::run`] calls in order: stand (the
//! ground plane under the wheels), locate (where on the path), judge (verdict
//! episodes), command (controller and mode), power and record (metrics and the
//! sample); the last, advance, is in `advance.rs`. What a step works out is handed
//! on to the later steps of the same step; what lasts is in [`Sim`].

use super::result::{ReasonCode, SampleMode, SimulationSample};
use super::state::{Mode, Sim};
use crate::rover::contact::{self, Attitude, Contact, Plane};
use crate::rover::control::{self, Projection, Steer, View, wrap};
use crate::rover::kinematics::{self, WheelState};
use crate::rover::model::G;
use crate::rover::settings::ControllerAlgorithm;

/// Where the rover stands: the ground plane under its wheels and the attitude it
/// gives, at the start of the step.
pub(super) struct Stance {
    sn: f64,
    cs: f64,
    plane: Plane,
    missing: usize,
    pub(super) pitch: f64,
    tilt: f64,
    pitch_d: f64,
    roll_d: f64,
    tilt_d: f64,
    margin: f64,
    centre_off: bool,
}

/// Where the rover is on the path.
pub(super) struct Place {
    proj: Projection,
    heading_err: f64,
    /// Arc length, x, y and time, where a verdict episode would begin.
    at: (f64, f64, f64, f64),
}

/// What the controller and the mode command for the step.
pub(super) struct Command {
    pub(super) steer: Steer,
    pub(super) kappa_cmd: f64,
    pub(super) wants_rotate: bool,
    pub(super) accel: f64,
    pub(super) omega_pt: f64,
    sample_mode: SampleMode,
    wheels: WheelState,
}

impl Sim<'_> {
    /// Fits the ground plane through the wheels (the last one where no wheel has
    /// ground) for pitch, roll, tilt and the tip-over margin.
    pub(super) fn stand(&mut self) -> Stance {
        let st = self.st;
        let p = &self.cfg.rover;
        let (sn, cs) = st.psi.sin_cos();
        let world: Vec<[f64; 2]> = self
            .wheels_body
            .iter()
            .map(|[bx, by]| [st.x + cs * bx - sn * by, st.y + sn * bx + cs * by])
            .collect();
        let Contact {
            plane,
            missing,
            outside: _,
        } = contact::fit(self.grid, [st.x, st.y], &world);
        let plane = plane.or(self.last_plane).unwrap_or(Plane {
            z: 0.0,
            gx: 0.0,
            gy: 0.0,
        });
        self.last_plane = Some(plane);
        let Attitude { pitch, roll, tilt } = plane.attitude(st.psi);
        let (pitch_d, roll_d, tilt_d) = (pitch.to_degrees(), roll.to_degrees(), tilt.to_degrees());
        let margin =
            (self.tip_lat - roll_d.abs()).min(p.tip_over_longitudinal_deg(pitch_d) - pitch_d.abs());
        let centre_off = {
            let (fr, fc) = self.grid.fractional_cell(st.x, st.y);
            fr < -0.5 || fc < -0.5 || fr > self.rows - 0.5 || fc > self.cols - 0.5
        };
        Stance {
            sn,
            cs,
            plane,
            missing,
            pitch,
            tilt,
            pitch_d,
            roll_d,
            tilt_d,
            margin,
            centre_off,
        }
    }

    /// Projects the rover on the path, and notes the goal once it is within
    /// tolerance near the end of the path.
    pub(super) fn locate(&mut self) -> Place {
        let st = self.st;
        let c = &self.cfg.controller;
        let proj: Projection = self
            .track
            .project([st.x, st.y], self.s_hint, self.back, self.ahead);
        self.s_hint = proj.s;
        let heading_err = wrap(st.psi - proj.heading);
        let to_goal = (self.goal[0] - st.x).hypot(self.goal[1] - st.y);
        if to_goal <= c.goal_tolerance_m && self.track.length() - proj.s <= self.near_end {
            self.reached = true;
        }
        let at = (proj.s, st.x, st.y, self.t);
        Place {
            proj,
            heading_err,
            at,
        }
    }

    /// Opens, raises or closes the verdict episode of each limit.
    pub(super) fn judge(&mut self, stance: &Stance, place: &Place) {
        let p = &self.cfg.rover;
        let max_cross_track_m = self.cfg.max_cross_track_m;
        let (proj, at) = (&place.proj, place.at);
        let Stance {
            tilt_d,
            margin,
            missing,
            centre_off,
            ..
        } = *stance;
        let reasons = &mut self.reasons;
        reasons.track(
            ReasonCode::TiltLimit,
            (tilt_d > p.max_tilt_deg).then_some(tilt_d),
            at,
            |v| {
                format!(
                    "body tilt reaches {v:.1} deg, over the rover's limit of {} deg",
                    p.max_tilt_deg
                )
            },
        );
        reasons.track(
            ReasonCode::TipOver,
            (margin < 0.0).then_some(-margin),
            at,
            |v| format!("static tip-over margin falls to {:.1} deg", -v),
        );
        reasons.track(
            ReasonCode::CrossTrack,
            (proj.cross_track.abs() > max_cross_track_m).then_some(proj.cross_track.abs()),
            at,
            |v| format!("the rover strays {v:.2} m from the path (limit {max_cross_track_m} m)"),
        );
        reasons.track(
            ReasonCode::NoGround,
            (missing > 0).then_some(missing as f64),
            at,
            |v| format!("{v} wheel(s) over missing ground"),
        );
        reasons.track(
            ReasonCode::OffTerrain,
            centre_off.then_some(1.0),
            at,
            |_| "the rover leaves the terrain".to_string(),
        );
    }

    /// Asks the controller for curvature and speed, and turns them into wheel
    /// commands in the current mode (the speed capped by slope and curvature).
    pub(super) fn command(&mut self, stance: &Stance, place: &Place) -> Command {
        let st = self.st;
        let (p, c) = (&self.cfg.rover, &self.cfg.controller);
        let (dt, speed, kappa_max) = (self.cfg.dt, self.cfg.speed, self.kappa_max);
        let (sn, cs, tilt_d) = (stance.sn, stance.cs, stance.tilt_d);
        let view = View {
            x: st.x,
            y: st.y,
            heading: st.psi,
            speed: st.v,
            s: place.proj.s,
        };
        let steer: Steer = match c.algorithm {
            ControllerAlgorithm::PurePursuit => {
                control::pure_pursuit(&self.track, &view, c, speed, kappa_max)
            }
            ControllerAlgorithm::Stanley => {
                let front = [st.x + cs * p.d3, st.y + sn * p.d3];
                let fp = self
                    .track
                    .project(front, self.s_front, self.back, self.ahead);
                self.s_front = fp.s;
                control::stanley(&self.track, &view, &fp, c, speed, p.d3, kappa_max)
            }
        };
        let kappa_cmd = steer.kappa;
        let wants_rotate = self.point_turn_ok
            && !self.reached
            && steer.heading_error.abs() > c.rotate_in_place_deg.to_radians();

        let mut accel = 0.0;
        let mut omega_pt = 0.0;
        let mut sample_mode = SampleMode::Drive;
        let wheels: WheelState;
        match self.mode {
            Mode::Drive => {
                let v_ref = if wants_rotate {
                    0.0
                } else {
                    steer
                        .speed
                        .min(p.slope_speed_limit(tilt_d))
                        .min(kinematics::speed_cap(p, kappa_cmd))
                        .min(kinematics::speed_cap(p, st.k))
                };
                let lo = (-p.max_accel_m_s2).max(-st.v / dt);
                accel = self.pid.update(v_ref, st.v, dt, lo, p.max_accel_m_s2);
                wheels = kinematics::drive(p, st.v, st.k);
            }
            Mode::Steer {
                from,
                to,
                elapsed,
                total,
                ..
            } => {
                sample_mode = SampleMode::Steer;
                let f = if total > 0.0 {
                    (elapsed / total).min(1.0)
                } else {
                    1.0
                };
                let mut a = [0.0; 6];
                for i in 0..6 {
                    a[i] = from[i] + f * (to[i] - from[i]);
                }
                wheels = WheelState {
                    steer_rad: a,
                    speed_rad_s: [0.0; 6],
                };
            }
            Mode::Rotate => {
                sample_mode = SampleMode::PointTurn;
                let e = steer.heading_error;
                omega_pt = e.signum() * (c.rotate_gain * e.abs()).min(self.pt_rate_cap);
                wheels = kinematics::point_turn(p, omega_pt);
            }
        }
        Command {
            steer,
            kappa_cmd,
            wants_rotate,
            accel,
            omega_pt,
            sample_mode,
            wheels,
        }
    }

    /// Electrical power, W: rolling resistance on the mean wheel ground speed, grade
    /// and acceleration on the body; electrical = drive / efficiency + steering + idle.
    pub(super) fn power(&mut self, stance: &Stance, cmd: &Command) -> f64 {
        let st = self.st;
        let p = &self.cfg.rover;
        let dt = self.cfg.dt;
        let (pitch, tilt, accel, wheels) = (stance.pitch, stance.tilt, cmd.accel, &cmd.wheels);
        let wheel_ground =
            wheels.speed_rad_s.iter().map(|w| w.abs()).sum::<f64>() / 6.0 * p.wheel_radius_m;
        let mech = p.mass_kg
            * (G * (p.rolling_resistance * tilt.cos() * wheel_ground + pitch.sin() * st.v)
                + accel * st.v);
        let steer_rate_now = match self.prev_steer {
            Some(prev) => {
                prev.iter()
                    .zip(&wheels.steer_rad)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0f64, f64::max)
                    / dt
            }
            None => 0.0,
        };
        self.prev_steer = Some(wheels.steer_rad);
        mech.max(0.0) / p.drive_efficiency
            + p.steering_power_w * (steer_rate_now / self.steer_rate).min(1.0)
            + p.idle_power_w
    }

    /// Books the step in the metrics and its sample. The last step's sample comes
    /// back (the goal reached or the time up) for the result; any other is kept for
    /// the time series, with its energy and wheel speed saturation.
    pub(super) fn record(
        &mut self,
        stance: &Stance,
        place: &Place,
        cmd: &Command,
        power: f64,
    ) -> Option<SimulationSample> {
        let (st, mode, t) = (self.st, self.mode, self.t);
        let p = &self.cfg.rover;
        let dt = self.cfg.dt;
        let proj = &place.proj;
        let (pitch_d, roll_d) = (stance.pitch_d, stance.roll_d);
        let (omega_pt, wheels) = (cmd.omega_pt, &cmd.wheels);
        self.tally.observe(
            proj.cross_track,
            proj.s,
            place.heading_err,
            [pitch_d, roll_d, stance.tilt_d],
            stance.margin,
            power,
        );
        let yaw_rate = match mode {
            Mode::Drive => st.v * st.k,
            Mode::Rotate => omega_pt,
            Mode::Steer { .. } => 0.0,
        };
        let sample = SimulationSample {
            t,
            x: st.x,
            y: st.y,
            z: stance.plane.z,
            heading_deg: wrap(st.psi).to_degrees(),
            speed_m_s: st.v,
            curvature: if matches!(mode, Mode::Drive) {
                st.k
            } else {
                0.0
            },
            yaw_rate_rad_s: yaw_rate,
            pitch_deg: pitch_d,
            roll_deg: roll_d,
            cross_track_m: proj.cross_track,
            s_m: proj.s,
            power_w: power,
            mode: cmd.sample_mode,
            steer_deg: wheels.steer_rad.map(f64::to_degrees),
            wheel_speed_rad_s: wheels.speed_rad_s,
        };

        if self.reached || t + 0.5 * dt >= self.max_duration {
            return Some(sample);
        }
        self.thinner.push(self.step, sample);
        self.tally.energy_j += power * dt;
        if wheels.max_speed() >= p.max_wheel_speed_rad_s * (1.0 - 1e-6) {
            self.tally.saturated_s += dt;
        }
        None
    }
}
