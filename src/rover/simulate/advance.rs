//! The last step: the state integrated over `dt` by RK4 while driving (the
//! commands and the attitude held from the start of the step), the corners or the
//! body of a point turn moved on otherwise, and the switch to the next mode where
//! one ends.

use super::state::{Mode, Sim, State};
use super::steps::{Command, Stance};
use crate::rover::kinematics;
use crate::rover::model::RoverParams;

/// Time for the corners to swing from one set of angles to another at the rate limit.
fn swing_time(p: &RoverParams, from: &[f64; 6], to: &[f64; 6]) -> f64 {
    let worst = from
        .iter()
        .zip(to)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f64, f64::max);
    worst / p.max_steer_rate_deg_s.to_radians()
}

impl Sim<'_> {
    /// Integrates the state over the step (RK4 while driving), or moves the corners
    /// or the body of a point turn on, switching modes where one ends; then the clock.
    pub(super) fn advance(&mut self, stance: &Stance, cmd: &Command) {
        let p = &self.cfg.rover;
        let c = &self.cfg.controller;
        let (dt, speed) = (self.cfg.dt, self.cfg.speed);
        let (steer_rate, tau, kappa_max, pt_angles) =
            (self.steer_rate, self.tau, self.kappa_max, self.pt_angles);
        let pitch = stance.pitch;
        let Command {
            steer,
            kappa_cmd,
            wants_rotate,
            accel,
            omega_pt,
            ..
        } = *cmd;
        let st = &mut self.st;
        match self.mode {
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
                let k1 = f(*st);
                let k2 = f(st.add(k1, dt / 2.0));
                let k3 = f(st.add(k2, dt / 2.0));
                let k4 = f(st.add(k3, dt));
                let mut next = *st;
                next.x += dt / 6.0 * (k1.x + 2.0 * k2.x + 2.0 * k3.x + k4.x);
                next.y += dt / 6.0 * (k1.y + 2.0 * k2.y + 2.0 * k3.y + k4.y);
                next.psi += dt / 6.0 * (k1.psi + 2.0 * k2.psi + 2.0 * k3.psi + k4.psi);
                next.v += dt * accel;
                next.k += dt / 6.0 * (k1.k + 2.0 * k2.k + 2.0 * k3.k + k4.k);
                next.k = next.k.clamp(-kappa_max, kappa_max);
                next.v = next.v.clamp(0.0, kinematics::speed_cap(p, next.k));
                self.tally.distance += 0.5 * (st.v + next.v) * dt;
                *st = next;
                if wants_rotate && st.v <= 0.01 * speed {
                    st.v = 0.0;
                    self.pid.reset();
                    let from = kinematics::drive_angles(p, st.k);
                    self.mode = Mode::Steer {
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
                self.mode = if elapsed + 1e-9 >= total {
                    if then_rotate {
                        self.tally.point_turns += 1;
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
                    self.mode = Mode::Steer {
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
        self.t = (self.step + 1) as f64 * dt;
        self.step += 1;
    }
}
