//! What a run holds: the settings and the track it checked up front, the limits
//! derived from them once, and the state the steps carry from one integration step
//! to the next; the result is put together here at the end.

use super::metrics::{Tally, Thinner};
use super::result::{
    ReasonCode, SimulationResult, SimulationSample, SimulationVerdict, VerdictReason,
};
use super::verdict::Reasons;
use crate::field::FieldError;
use crate::rover::contact::Plane;
use crate::rover::control::{Pid, Track};
use crate::rover::kinematics;
use crate::rover::settings::{MAX_STEPS, Resolved, SimulationSettings};
use crate::terrain::Terrain;
use crate::terrain::grid::Grid;

/// The integrated state: position, heading, speed along the ground, curvature.
#[derive(Debug, Clone, Copy)]
pub(super) struct State {
    pub(super) x: f64,
    pub(super) y: f64,
    pub(super) psi: f64,
    pub(super) v: f64,
    pub(super) k: f64,
}

impl State {
    pub(super) fn add(self, d: State, h: f64) -> State {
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
pub(super) enum Mode {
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

/// One run: what it fixed up front, and the state its steps carry forward.
pub(super) struct Sim<'a> {
    pub(super) grid: &'a Grid,
    /// The grid's size in cells, for the off-terrain test.
    pub(super) rows: f64,
    pub(super) cols: f64,
    pub(super) track: Track,
    pub(super) cfg: Resolved,
    pub(super) max_duration: f64,
    /// Wheel positions in the body frame.
    pub(super) wheels_body: [[f64; 2]; 6],
    pub(super) kappa_max: f64,
    pub(super) point_turn_ok: bool,
    pub(super) pt_angles: [f64; 6],
    pub(super) pt_rate_cap: f64,
    pub(super) steer_rate: f64,
    pub(super) tau: f64,
    /// Lateral tip-over angle, deg.
    pub(super) tip_lat: f64,
    pub(super) goal: [f64; 2],
    /// How far ahead a projection may jump in one step, and how far back it may look.
    pub(super) ahead: f64,
    pub(super) back: f64,
    /// The goal counts only within this arc length of the path's end.
    pub(super) near_end: f64,

    pub(super) st: State,
    pub(super) mode: Mode,
    pub(super) pid: Pid,
    /// Arc lengths of the last projections of the body centre and (Stanley) the
    /// front axle: the next ones search around them.
    pub(super) s_hint: f64,
    pub(super) s_front: f64,
    /// The last ground plane found, for a step where no wheel has ground.
    pub(super) last_plane: Option<Plane>,
    /// The last step's wheel angles, for the steering rate.
    pub(super) prev_steer: Option<[f64; 6]>,
    pub(super) thinner: Thinner,
    pub(super) reasons: Reasons,
    pub(super) tally: Tally,
    pub(super) t: f64,
    pub(super) step: u64,
    pub(super) reached: bool,
}

impl<'a> Sim<'a> {
    /// Checks the settings and the path (errors name the offending field: settings
    /// fields as in the `simulate` object, path points as `path[i]`) and sets the
    /// rover at the start of the path.
    pub(super) fn new(
        terrain: &'a Terrain,
        path: &[[f64; 3]],
        settings: &SimulationSettings,
    ) -> Result<Self, FieldError> {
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

        let start = track.start();
        let st = State {
            x: start[0],
            y: start[1],
            psi: cfg.initial_heading.unwrap_or_else(|| track.heading_at(0.0)),
            v: 0.0,
            k: 0.0,
        };
        Ok(Sim {
            grid,
            rows,
            cols,
            max_duration,
            wheels_body: p.wheel_positions(),
            kappa_max: kinematics::max_curvature(p),
            point_turn_ok: kinematics::can_point_turn(p),
            pt_angles: kinematics::point_turn_angles(p),
            pt_rate_cap: kinematics::point_turn_rate_cap(p),
            steer_rate: p.max_steer_rate_deg_s.to_radians(),
            tau: c.steer_time_constant_s.max(dt),
            tip_lat: p.tip_over_lateral_deg(),
            goal: track.end(),
            ahead: 2.0 * c.max_lookahead_m + 4.0 * p.max_speed_m_s * dt + 1.0,
            back: 1.0,
            near_end: c.goal_tolerance_m + c.max_lookahead_m,
            st,
            mode: Mode::Drive,
            pid: Pid::new(c.speed_pid.kp, c.speed_pid.ki, c.speed_pid.kd),
            s_hint: 0.0,
            s_front: 0.0,
            last_plane: None,
            prev_steer: None,
            thinner: Thinner::new(cfg.max_samples),
            reasons: Reasons::new(),
            tally: Tally::new(),
            t: 0.0,
            step: 0,
            reached: false,
            track,
            cfg,
        })
    }

    /// The result, once `last_sample` (the step at which the run ended) is known.
    pub(super) fn finish(mut self, last_sample: SimulationSample) -> SimulationResult {
        let goal = self.goal;
        let final_to_goal = (goal[0] - last_sample.x).hypot(goal[1] - last_sample.y);
        if !self.reached {
            let max_duration = self.max_duration;
            let s = last_sample.s_m;
            self.reasons.list.push(VerdictReason {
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
        let metrics = self.tally.metrics(
            self.reached,
            &last_sample,
            final_to_goal,
            self.track.length(),
        );
        let verdict = SimulationVerdict {
            feasible: self.reasons.list.is_empty(),
            reasons: self.reasons.list,
        };
        SimulationResult {
            metrics,
            verdict,
            rover: self.cfg.rover,
            controller: self.cfg.controller,
            speed_m_s: self.cfg.speed,
            dt_s: self.cfg.dt,
            steps: self.step,
            samples: self.thinner.finish(last_sample),
        }
    }
}
