//! The tracked simulation: a fixed-step run of the rover along a path over the
//! terrain, with its metrics, verdict and a downsampled time series.
//!
//! Kinematic state `(x, y, heading, v, kappa)`: `v` is the speed along the ground
//! (what the wheels roll), the horizontal advance is `v cos(pitch)`, the yaw rate
//! `v kappa`. Each step of `dt` holds the controller's commands and the attitude
//! from the start of the step and integrates the state with classical RK4; the
//! steering lag and its rate limit are part of the integrated dynamics. A point
//! turn is a separate mode: the rover stops, the corners swing to the point-turn
//! angles at their rate limit, the body turns on the spot, and the corners swing
//! back before it drives on.

use super::contact::{self, Attitude, Contact, Plane};
use super::control::{self, Pid, Projection, Steer, Track, View, wrap};
use super::kinematics::{self, WheelState};
use super::model::{G, RoverParams};
use super::settings::{ControllerAlgorithm, ControllerSettings, MAX_STEPS, SimulationSettings};
use crate::field::FieldError;
use crate::terrain::Terrain;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// Why a run is not feasible.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "kebab-case")]
pub enum ReasonCode {
    /// The body tilt exceeded the rover's `max_tilt_deg`.
    TiltLimit,
    /// The static tip-over margin became negative.
    TipOver,
    /// The rover strayed farther from the path than `max_cross_track_m`.
    CrossTrack,
    /// A wheel stood over a missing (no-data or obstacle) cell.
    NoGround,
    /// The body centre left the terrain.
    OffTerrain,
    /// The run ended (time limit) before the goal was reached.
    GoalNotReached,
}

/// One reason, at the first point of an episode (consecutive steps with the
/// same problem are one reason).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct VerdictReason {
    /// What went wrong.
    pub code: ReasonCode,
    /// Human-readable account of the episode, with the values involved.
    pub message: String,
    /// Arc length along the path where the episode began, m.
    pub s_m: f64,
    /// Rover position x there, m (terrain frame).
    pub x: f64,
    /// Rover position y there, m (terrain frame).
    pub y: f64,
    /// Simulated time there, s.
    pub t: f64,
}

/// Whether a real vehicle could follow the path, and why not.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SimulationVerdict {
    /// True when the run reached the goal and broke no limit (`reasons` is empty).
    pub feasible: bool,
    /// Every problem found, in order of occurrence; empty when feasible.
    pub reasons: Vec<VerdictReason>,
}

/// Summary figures over every integration step (not only the returned samples).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SimulationMetrics {
    /// Whether the rover came within the controller's `goal_tolerance_m` of the goal
    /// at the end of the path.
    pub reached_goal: bool,
    /// Simulated time of the run, s (the time the goal was reached, if it was).
    pub duration_s: f64,
    /// When the goal was reached, s; null if it was not.
    pub time_to_goal_s: Option<f64>,
    /// Distance left to the goal at the end, m.
    pub final_distance_to_goal_m: f64,
    /// Horizontal length of the path, m.
    pub path_length_m: f64,
    /// Distance driven along the ground, m.
    pub distance_m: f64,
    /// Root mean square of the body centre's distance to the path, m.
    pub cross_track_rms_m: f64,
    /// Largest distance of the body centre to the path, m.
    pub cross_track_max_m: f64,
    /// Arc length where the largest cross-track error occurred, m.
    pub cross_track_max_s_m: f64,
    /// Root mean square of the heading relative to the path direction at the
    /// projection, every step (point turns included), deg.
    pub heading_error_rms_deg: f64,
    /// Largest |heading error| relative to the path direction at the projection,
    /// every step (point turns included), deg.
    pub heading_error_max_deg: f64,
    /// Electrical energy drawn, Wh.
    pub energy_wh: f64,
    /// Largest electrical power, W.
    pub peak_power_w: f64,
    /// Largest |pitch| of the body, deg.
    pub max_pitch_deg: f64,
    /// Largest |roll| of the body, deg.
    pub max_roll_deg: f64,
    /// Largest tilt of the ground plane under the rover, degrees.
    pub max_tilt_deg: f64,
    /// Smallest static tip-over margin (tip-over angle minus |roll| laterally,
    /// minus |pitch| longitudinally, whichever is less), degrees.
    pub min_tip_over_margin_deg: f64,
    /// Arc length where that margin occurred, m.
    pub min_tip_over_margin_s_m: f64,
    /// Time during which some wheel ran at its speed limit, s.
    pub wheel_speed_saturation_s: f64,
    /// Number of turns in place.
    pub point_turns: u32,
}

/// One point of the time series. Angles in degrees; wheels in the order
/// front-left, front-right, middle-left, middle-right, rear-left, rear-right.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SimulationSample {
    /// Simulated time since the start, s.
    pub t: f64,
    /// Body centre x, m (terrain frame).
    pub x: f64,
    /// Body centre y, m (terrain frame).
    pub y: f64,
    /// Ground height under the body centre, m.
    pub z: f64,
    /// Degrees counter-clockwise from +x.
    pub heading_deg: f64,
    /// Speed along the ground, m/s.
    pub speed_m_s: f64,
    /// Curvature of the drive steering, 1/m (0 while turning in place).
    pub curvature: f64,
    /// Yaw rate, rad/s.
    pub yaw_rate_rad_s: f64,
    /// Body pitch, deg, nose up positive.
    pub pitch_deg: f64,
    /// Body roll, deg, left side up positive.
    pub roll_deg: f64,
    /// Signed distance to the path, positive when left of it, m.
    pub cross_track_m: f64,
    /// Arc length of the projection on the path, m.
    pub s_m: f64,
    /// Electrical power, W.
    pub power_w: f64,
    /// `drive`, `steer` (corners swinging, rover stopped) or `point-turn`.
    pub mode: SampleMode,
    /// Steering angle of each wheel, deg, positive towards the left, in (-90, 90]
    /// (the middle wheels are not steered: always 0).
    pub steer_deg: [f64; 6],
    /// Angular speed of each wheel, rad/s, positive rolling forward.
    pub wheel_speed_rad_s: [f64; 6],
}

/// What the rover was doing at a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "kebab-case")]
pub enum SampleMode {
    /// Driving along the path.
    Drive,
    /// Stopped while the corners swing to or from the point-turn angles.
    Steer,
    /// Turning on the spot.
    PointTurn,
}

/// The result of a simulation (a job result's `simulation`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SimulationResult {
    /// Summary figures over every integration step.
    pub metrics: SimulationMetrics,
    /// Whether a real vehicle could follow the path, and why not.
    pub verdict: SimulationVerdict,
    /// The rover parameters used.
    pub rover: RoverParams,
    /// The controller settings used, defaults filled in.
    pub controller: ControllerSettings,
    /// Target speed used, m/s.
    pub speed_m_s: f64,
    /// Integration step, s.
    pub dt_s: f64,
    /// Integration steps taken.
    pub steps: u64,
    /// Time series, evenly spaced in time, at most `max_samples` points (default
    /// 500), first and last step included.
    pub samples: Vec<SimulationSample>,
}

#[derive(Debug, Clone, Copy)]
struct State {
    x: f64,
    y: f64,
    psi: f64,
    v: f64,
    k: f64,
}

impl State {
    fn add(self, d: State, h: f64) -> State {
        State {
            x: self.x + h * d.x,
            y: self.y + h * d.y,
            psi: self.psi + h * d.psi,
            v: self.v + h * d.v,
            k: self.k + h * d.k,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    Drive,
    /// Corners swinging from `from` to `to` while stopped; then `then_rotate`
    /// decides point turn or drive (at curvature `kappa`).
    Steer {
        from: [f64; 6],
        to: [f64; 6],
        elapsed: f64,
        total: f64,
        then_rotate: bool,
        kappa: f64,
    },
    Rotate,
}

/// Downsampling without knowing the run's length: keep every `stride`-th step and
/// double the stride (dropping every other kept sample) whenever more than
/// `2 cap` are held, so memory stays bounded and spacing stays even.
struct Thinner {
    cap: usize,
    stride: u64,
    kept: Vec<SimulationSample>,
}

impl Thinner {
    fn push(&mut self, step: u64, s: SimulationSample) {
        if self.cap == 0 || !step.is_multiple_of(self.stride) {
            return;
        }
        self.kept.push(s);
        if self.kept.len() > 2 * self.cap {
            let mut i = 0;
            self.kept.retain(|_| {
                i += 1;
                i % 2 == 1
            });
            self.stride *= 2;
        }
    }

    /// At most `cap` samples evenly spread over the kept ones, the last step included.
    fn finish(mut self, last: SimulationSample) -> Vec<SimulationSample> {
        if self.cap == 0 {
            return Vec::new();
        }
        if self.kept.last().is_none_or(|k| k.t != last.t) {
            self.kept.push(last);
        }
        let m = self.kept.len();
        if m <= self.cap {
            return self.kept;
        }
        if self.cap == 1 {
            return vec![self.kept.swap_remove(0)];
        }
        (0..self.cap)
            .map(|i| {
                let j = (i as f64 * (m - 1) as f64 / (self.cap - 1) as f64).round() as usize;
                self.kept[j].clone()
            })
            .collect()
    }
}

/// Open episodes of each reason, so one long excursion is one reason.
struct Reasons {
    list: Vec<VerdictReason>,
    open: [Option<(usize, f64)>; 6],
}

const MAX_REASONS_PER_CODE: usize = 20;

impl Reasons {
    fn slot(code: ReasonCode) -> usize {
        match code {
            ReasonCode::TiltLimit => 0,
            ReasonCode::TipOver => 1,
            ReasonCode::CrossTrack => 2,
            ReasonCode::NoGround => 3,
            ReasonCode::OffTerrain => 4,
            ReasonCode::GoalNotReached => 5,
        }
    }

    /// Updates an episode: `value` is `Some(magnitude)` while the condition holds.
    /// `describe(peak)` writes the message once the peak is known.
    fn track(
        &mut self,
        code: ReasonCode,
        value: Option<f64>,
        at: (f64, f64, f64, f64),
        describe: impl Fn(f64) -> String,
    ) {
        let slot = Self::slot(code);
        match (value, self.open[slot]) {
            (Some(v), None) => {
                let n = self.list.iter().filter(|r| r.code == code).count();
                if n < MAX_REASONS_PER_CODE {
                    self.list.push(VerdictReason {
                        code,
                        message: describe(v),
                        s_m: at.0,
                        x: at.1,
                        y: at.2,
                        t: at.3,
                    });
                    self.open[slot] = Some((self.list.len() - 1, v));
                } else {
                    self.open[slot] = Some((usize::MAX, v));
                }
            }
            (Some(v), Some((i, peak))) if v > peak => {
                if i != usize::MAX {
                    self.list[i].message = describe(v);
                }
                self.open[slot] = Some((i, v));
            }
            (None, Some(_)) => self.open[slot] = None,
            _ => {}
        }
    }
}

/// Time for the corners to swing from one set of angles to another at the rate limit.
fn swing_time(p: &RoverParams, from: &[f64; 6], to: &[f64; 6]) -> f64 {
    let worst = from
        .iter()
        .zip(to)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f64, f64::max);
    worst / p.max_steer_rate_deg_s.to_radians()
}

/// Drives `path` (its x and y; z is re-read from the terrain) over `terrain`.
/// Errors name the offending field: settings fields as in the `simulate` object,
/// path points as `path[i]`.
pub fn run(
    terrain: &Terrain,
    path: &[[f64; 3]],
    settings: &SimulationSettings,
) -> Result<SimulationResult, FieldError> {
    let cfg = settings.resolve().map_err(|mut e| e.swap_remove(0))?;
    let grid = &terrain.grid;
    let (rows, cols) = (grid.rows() as f64, grid.cols() as f64);
    for (i, p) in path.iter().enumerate() {
        if !(p[0].is_finite() && p[1].is_finite()) {
            return Err(FieldError::new(
                format!("path[{i}]"),
                "x and y must be finite",
            ));
        }
        let (fr, fc) = grid.fractional_cell(p[0], p[1]);
        if fr < -0.5 || fc < -0.5 || fr > rows - 0.5 || fc > cols - 0.5 {
            return Err(FieldError::new(
                format!("path[{i}]"),
                format!("({}, {}) lies outside the terrain", p[0], p[1]),
            ));
        }
    }
    let track = Track::new(path.iter().map(|p| [p[0], p[1]]))
        .ok_or_else(|| FieldError::new("path", "needs at least two distinct points"))?;
    let p = &cfg.rover;
    let c = &cfg.controller;
    let dt = cfg.dt;
    let speed = cfg.speed;
    let max_duration = cfg
        .max_duration_s
        .unwrap_or(60.0 + 5.0 * track.length() / speed);
    if max_duration / dt > MAX_STEPS as f64 {
        return Err(FieldError::new(
            "dt_s",
            format!(
                "a run of up to {max_duration:.0} s at dt_s {dt} would exceed {MAX_STEPS} steps; raise dt_s or set a shorter max_duration_s"
            ),
        ));
    }

    let wheels_body = p.wheel_positions();
    let kappa_max = kinematics::max_curvature(p);
    let point_turn_ok = kinematics::can_point_turn(p);
    let pt_angles = kinematics::point_turn_angles(p);
    let pt_rate_cap = kinematics::point_turn_rate_cap(p);
    let steer_rate = p.max_steer_rate_deg_s.to_radians();
    let tau = c.steer_time_constant_s.max(dt);
    let tip_lat = p.tip_over_lateral_deg();
    let goal = track.end();
    // How far ahead a projection may jump in one step, and how far back it may look.
    let ahead = 2.0 * c.max_lookahead_m + 4.0 * p.max_speed_m_s * dt + 1.0;
    let back = 1.0;
    let near_end = c.goal_tolerance_m + c.max_lookahead_m;

    let start = track.start();
    let mut st = State {
        x: start[0],
        y: start[1],
        psi: cfg.initial_heading.unwrap_or_else(|| track.heading_at(0.0)),
        v: 0.0,
        k: 0.0,
    };
    let mut mode = Mode::Drive;
    let mut pid = Pid::new(c.speed_pid.kp, c.speed_pid.ki, c.speed_pid.kd);
    let mut s_hint = 0.0;
    let mut s_front = 0.0;
    let mut last_plane: Option<Plane> = None;
    let mut prev_steer: Option<[f64; 6]> = None;
    let mut thinner = Thinner {
        cap: cfg.max_samples,
        stride: 1,
        kept: Vec::new(),
    };
    let mut reasons = Reasons {
        list: Vec::new(),
        open: [None; 6],
    };

    let mut t = 0.0;
    let mut step: u64 = 0;
    let (mut sum_ct2, mut sum_he2, mut n) = (0.0, 0.0, 0u64);
    let (mut ct_max, mut ct_max_s, mut he_max) = (0.0f64, 0.0, 0.0f64);
    let (mut energy_j, mut peak_power, mut distance) = (0.0, 0.0f64, 0.0);
    let (mut max_pitch, mut max_roll, mut max_tilt) = (0.0f64, 0.0f64, 0.0f64);
    let (mut min_margin, mut min_margin_s) = (f64::INFINITY, 0.0);
    let (mut saturated_s, mut point_turns) = (0.0, 0u32);
    let mut reached = false;
    let last_sample;

    loop {
        // Where the rover stands.
        let (sn, cs) = st.psi.sin_cos();
        let world: Vec<[f64; 2]> = wheels_body
            .iter()
            .map(|[bx, by]| [st.x + cs * bx - sn * by, st.y + sn * bx + cs * by])
            .collect();
        let Contact {
            plane,
            missing,
            outside: _,
        } = contact::fit(grid, [st.x, st.y], &world);
        let plane = plane.or(last_plane).unwrap_or(Plane {
            z: 0.0,
            gx: 0.0,
            gy: 0.0,
        });
        last_plane = Some(plane);
        let Attitude { pitch, roll, tilt } = plane.attitude(st.psi);
        let (pitch_d, roll_d, tilt_d) = (pitch.to_degrees(), roll.to_degrees(), tilt.to_degrees());
        let margin =
            (tip_lat - roll_d.abs()).min(p.tip_over_longitudinal_deg(pitch_d) - pitch_d.abs());
        let centre_off = {
            let (fr, fc) = grid.fractional_cell(st.x, st.y);
            fr < -0.5 || fc < -0.5 || fr > rows - 0.5 || fc > cols - 0.5
        };

        // Where it is on the path.
        let proj: Projection = track.project([st.x, st.y], s_hint, back, ahead);
        s_hint = proj.s;
        let heading_err = wrap(st.psi - proj.heading);
        let to_goal = (goal[0] - st.x).hypot(goal[1] - st.y);
        if to_goal <= c.goal_tolerance_m && track.length() - proj.s <= near_end {
            reached = true;
        }
        let at = (proj.s, st.x, st.y, t);

        // Verdict bookkeeping.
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
            (proj.cross_track.abs() > cfg.max_cross_track_m).then_some(proj.cross_track.abs()),
            at,
            |v| {
                format!(
                    "the rover strays {v:.2} m from the path (limit {} m)",
                    cfg.max_cross_track_m
                )
            },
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

        // Commands.
        let view = View {
            x: st.x,
            y: st.y,
            heading: st.psi,
            speed: st.v,
            s: proj.s,
        };
        let steer: Steer = match c.algorithm {
            ControllerAlgorithm::PurePursuit => {
                control::pure_pursuit(&track, &view, c, speed, kappa_max)
            }
            ControllerAlgorithm::Stanley => {
                let front = [st.x + cs * p.d3, st.y + sn * p.d3];
                let fp = track.project(front, s_front, back, ahead);
                s_front = fp.s;
                control::stanley(&track, &view, &fp, c, speed, p.d3, kappa_max)
            }
        };
        let kappa_cmd = steer.kappa;
        let wants_rotate = point_turn_ok
            && !reached
            && steer.heading_error.abs() > c.rotate_in_place_deg.to_radians();

        let mut accel = 0.0;
        let mut omega_pt = 0.0;
        let mut sample_mode = SampleMode::Drive;
        let wheels: WheelState;
        match mode {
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
                accel = pid.update(v_ref, st.v, dt, lo, p.max_accel_m_s2);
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
                omega_pt = e.signum() * (c.rotate_gain * e.abs()).min(pt_rate_cap);
                wheels = kinematics::point_turn(p, omega_pt);
            }
        }

        // Power: rolling resistance on the mean wheel ground speed, grade and
        // acceleration on the body; electrical = drive / efficiency + steering + idle.
        let wheel_ground =
            wheels.speed_rad_s.iter().map(|w| w.abs()).sum::<f64>() / 6.0 * p.wheel_radius_m;
        let mech = p.mass_kg
            * (G * (p.rolling_resistance * tilt.cos() * wheel_ground + pitch.sin() * st.v)
                + accel * st.v);
        let steer_rate_now = match prev_steer {
            Some(prev) => {
                prev.iter()
                    .zip(&wheels.steer_rad)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0f64, f64::max)
                    / dt
            }
            None => 0.0,
        };
        prev_steer = Some(wheels.steer_rad);
        let power = mech.max(0.0) / p.drive_efficiency
            + p.steering_power_w * (steer_rate_now / steer_rate).min(1.0)
            + p.idle_power_w;

        // Metrics over every step.
        let ct = proj.cross_track.abs();
        sum_ct2 += ct * ct;
        sum_he2 += heading_err * heading_err;
        n += 1;
        if ct > ct_max {
            ct_max = ct;
            ct_max_s = proj.s;
        }
        he_max = he_max.max(heading_err.abs());
        max_pitch = max_pitch.max(pitch_d.abs());
        max_roll = max_roll.max(roll_d.abs());
        max_tilt = max_tilt.max(tilt_d);
        if margin < min_margin {
            min_margin = margin;
            min_margin_s = proj.s;
        }
        peak_power = peak_power.max(power);
        let yaw_rate = match mode {
            Mode::Drive => st.v * st.k,
            Mode::Rotate => omega_pt,
            Mode::Steer { .. } => 0.0,
        };
        let sample = SimulationSample {
            t,
            x: st.x,
            y: st.y,
            z: plane.z,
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
            mode: sample_mode,
            steer_deg: wheels.steer_rad.map(f64::to_degrees),
            wheel_speed_rad_s: wheels.speed_rad_s,
        };

        if reached || t + 0.5 * dt >= max_duration {
            last_sample = sample;
            break;
        }
        thinner.push(step, sample);
        energy_j += power * dt;
        if wheels.max_speed() >= p.max_wheel_speed_rad_s * (1.0 - 1e-6) {
            saturated_s += dt;
        }

        // Advance.
        match mode {
            Mode::Drive => {
                let cos_p = pitch.cos();
                let f = |s: State| -> State {
                    let rate = steer_rate / kinematics::steer_sensitivity(p, s.k);
                    State {
                        x: s.v * cos_p * s.psi.cos(),
                        y: s.v * cos_p * s.psi.sin(),
                        psi: s.v * s.k,
                        v: accel,
                        k: ((kappa_cmd - s.k) / tau).clamp(-rate, rate),
                    }
                };
                let k1 = f(st);
                let k2 = f(st.add(k1, dt / 2.0));
                let k3 = f(st.add(k2, dt / 2.0));
                let k4 = f(st.add(k3, dt));
                let mut next = st;
                next.x += dt / 6.0 * (k1.x + 2.0 * k2.x + 2.0 * k3.x + k4.x);
                next.y += dt / 6.0 * (k1.y + 2.0 * k2.y + 2.0 * k3.y + k4.y);
                next.psi += dt / 6.0 * (k1.psi + 2.0 * k2.psi + 2.0 * k3.psi + k4.psi);
                next.v += dt * accel;
                next.k += dt / 6.0 * (k1.k + 2.0 * k2.k + 2.0 * k3.k + k4.k);
                next.k = next.k.clamp(-kappa_max, kappa_max);
                next.v = next.v.clamp(0.0, kinematics::speed_cap(p, next.k));
                distance += 0.5 * (st.v + next.v) * dt;
                st = next;
                if wants_rotate && st.v <= 0.01 * speed {
                    st.v = 0.0;
                    pid.reset();
                    let from = kinematics::drive_angles(p, st.k);
                    mode = Mode::Steer {
                        from,
                        to: pt_angles,
                        elapsed: 0.0,
                        total: swing_time(p, &from, &pt_angles),
                        then_rotate: true,
                        kappa: 0.0,
                    };
                }
            }
            Mode::Steer {
                from,
                to,
                elapsed,
                total,
                then_rotate,
                kappa,
            } => {
                let elapsed = elapsed + dt;
                mode = if elapsed + 1e-9 >= total {
                    if then_rotate {
                        point_turns += 1;
                        Mode::Rotate
                    } else {
                        st.k = kappa;
                        Mode::Drive
                    }
                } else {
                    Mode::Steer {
                        from,
                        to,
                        elapsed,
                        total,
                        then_rotate,
                        kappa,
                    }
                };
            }
            Mode::Rotate => {
                st.psi += omega_pt * dt;
                if steer.heading_error.abs() - (omega_pt * dt).abs()
                    < c.rotate_exit_deg.to_radians()
                {
                    // Aim the corners at the curvature the controller wants now.
                    let to = kinematics::drive_angles(p, kappa_cmd);
                    mode = Mode::Steer {
                        from: pt_angles,
                        to,
                        elapsed: 0.0,
                        total: swing_time(p, &pt_angles, &to),
                        then_rotate: false,
                        kappa: kappa_cmd,
                    };
                }
            }
        }
        t = (step + 1) as f64 * dt;
        step += 1;
    }

    let final_to_goal = (goal[0] - last_sample.x).hypot(goal[1] - last_sample.y);
    if !reached {
        let s = last_sample.s_m;
        reasons.list.push(VerdictReason {
            code: ReasonCode::GoalNotReached,
            message: format!(
                "the goal was not reached within {max_duration:.1} s; {final_to_goal:.2} m short"
            ),
            s_m: s,
            x: last_sample.x,
            y: last_sample.y,
            t: last_sample.t,
        });
    }
    let nf = n.max(1) as f64;
    let metrics = SimulationMetrics {
        reached_goal: reached,
        duration_s: last_sample.t,
        time_to_goal_s: reached.then_some(last_sample.t),
        final_distance_to_goal_m: final_to_goal,
        path_length_m: track.length(),
        distance_m: distance,
        cross_track_rms_m: (sum_ct2 / nf).sqrt(),
        cross_track_max_m: ct_max,
        cross_track_max_s_m: ct_max_s,
        heading_error_rms_deg: (sum_he2 / nf).sqrt().to_degrees(),
        heading_error_max_deg: he_max.to_degrees(),
        energy_wh: energy_j / 3600.0,
        peak_power_w: peak_power,
        max_pitch_deg: max_pitch,
        max_roll_deg: max_roll,
        max_tilt_deg: max_tilt,
        min_tip_over_margin_deg: min_margin,
        min_tip_over_margin_s_m: min_margin_s,
        wheel_speed_saturation_s: saturated_s,
        point_turns,
    };
    let verdict = SimulationVerdict {
        feasible: reasons.list.is_empty(),
        reasons: reasons.list,
    };
    Ok(SimulationResult {
        metrics,
        verdict,
        rover: p.clone(),
        controller: c.clone(),
        speed_m_s: speed,
        dt_s: dt,
        steps: step,
        samples: thinner.finish(last_sample),
    })
}
