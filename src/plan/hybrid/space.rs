//! SE(2) bins as a [`SearchSpace`]: state = cell x heading bin, payload = the
//! continuous pose that reached it (classic Hybrid-A*), plus one terminal state that
//! stands for "at the goal". Reaching the goal is an ordinary edge into the terminal
//! (from a pose within tolerance, after an optional turn in place, or along an
//! analytic Dubins / Reeds-Shepp curve). The space opts into the engine's sparse
//! layout and its goal-on-generation rule (the first feasible shot ends the search),
//! so the analytic expansion needs no hook of its own: it is an edge `expand` emits.

use super::curve::{Curve, wrap_2pi, wrap_pi};
use super::ground::{Ground, Probe};
use super::heuristic::Dist2d;
use super::primitives::{Kind, Motion};
use super::{dubins, reeds_shepp};
use crate::plan::search::SearchSpace;
use std::cell::Cell;
use std::f64::consts::{FRAC_PI_4, TAU};

/// `Node::motion` of the start state.
pub const START: u8 = u8::MAX;

/// How the terminal state was entered (`Node::end`).
pub const END_HERE: u8 = 1;
pub const END_TURN: u8 = 2;
pub const END_CURVE: u8 = 3;

/// The payload: the pose that reached a state and the motion that got it there.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Node {
    /// x, y (m), heading (rad, in [0, 2 pi)).
    pub pose: [f64; 3],
    /// Index into the motion table, or [`START`].
    pub motion: u8,
    /// For the terminal: one of the `END_*` codes.
    pub end: u8,
}

/// Where the path must end.
#[derive(Debug, Clone, Copy)]
pub struct Goal {
    pub x: f64,
    pub y: f64,
    /// Acceptable final headings (rad); none for `any`.
    pub targets: [f64; 2],
    pub n_targets: usize,
    pub pos_tol: f64,
    pub head_tol: f64,
}

impl Goal {
    pub fn targets(&self) -> &[f64] {
        &self.targets[..self.n_targets]
    }

    pub fn heading_ok(&self, theta: f64) -> bool {
        self.n_targets == 0
            || self
                .targets()
                .iter()
                .any(|t| wrap_pi(theta - t).abs() <= self.head_tol)
    }

    /// The acceptable heading closest to `theta` (itself for `any`).
    pub fn nearest_target(&self, theta: f64) -> f64 {
        self.targets()
            .iter()
            .copied()
            .min_by(|a, b| {
                wrap_pi(theta - a)
                    .abs()
                    .total_cmp(&wrap_pi(theta - b).abs())
            })
            .unwrap_or(theta)
    }
}

/// Nav2-like cost multipliers and the point-turn price.
#[derive(Debug, Clone, Copy)]
pub struct Penalties {
    pub non_straight: f64,
    pub change: f64,
    pub reverse: f64,
    /// Cost per radian turned in place.
    pub point_turn: f64,
}

impl Penalties {
    /// Multiplier of a driving motion after one that steered `prev_steer`: turning
    /// costs `non_straight` (plus `change` when the steering changes into it) and
    /// reversing multiplies by `reverse`, as Nav2's Hybrid-A* does.
    #[inline]
    pub fn factor(&self, kind: Kind, steer: i8, prev_steer: i8) -> f64 {
        let mut f = 1.0;
        if steer != 0 {
            f = self.non_straight;
            if steer != prev_steer {
                f += self.change;
            }
        }
        if kind == Kind::Reverse {
            f *= self.reverse;
        }
        f
    }
}

/// The settings of one SE(2) search besides the terrain.
pub struct Config {
    pub motions: Vec<Motion>,
    pub bins: u32,
    pub radius: f64,
    pub reverse: bool,
    pub point_turn: bool,
    pub penalties: Penalties,
    pub normal_weight: f64,
    pub ratio: f64,
    pub max_len: f64,
    pub ds_max: f64,
    pub goal: Goal,
}

pub struct HybridSpace<'a> {
    pub ground: Ground<'a>,
    pub cfg: Config,
    bin: f64,
    pub terminal: u32,
    dist: Dist2d,
    countdown: Cell<i64>,
    pub attempts: Cell<u64>,
}

impl<'a> HybridSpace<'a> {
    pub fn new(ground: Ground<'a>, cfg: Config, dist: Dist2d) -> Self {
        let terminal = (ground.rows * ground.cols) as u32 * cfg.bins;
        Self {
            bin: TAU / cfg.bins as f64,
            ground,
            terminal,
            dist,
            countdown: Cell::new(0),
            attempts: Cell::new(0),
            cfg,
        }
    }

    pub fn into_dist(self) -> Dist2d {
        self.dist
    }

    pub fn settled_cells(&self) -> u64 {
        self.dist.settled
    }

    /// The state of a pose whose nearest cell is `cell`.
    #[inline]
    pub fn state(&self, cell: u32, theta: f64) -> u32 {
        // Nearest bin, as a floor built from a cast (`round` is a libm call on x86-64).
        let v = theta / self.bin + 0.5;
        let k = v as i64;
        let k = if (k as f64) > v { k - 1 } else { k };
        cell * self.cfg.bins + k.rem_euclid(self.cfg.bins as i64) as u32
    }

    fn prev_steer(&self, node: &Node) -> i8 {
        self.cfg
            .motions
            .get(node.motion as usize)
            .map_or(0, Motion::steer)
    }

    /// Drives `m` from `from` (whose ground is `here`), checking every sample; returns
    /// the end pose, the plain `reference-v1` cost (with the zones' factors and layer
    /// sums, when the job has them) and the ground at the end. `sink` sees every
    /// sample after the start.
    #[inline]
    pub fn drive(
        &self,
        from: [f64; 3],
        here: Probe,
        m: &Motion,
        sink: &mut impl FnMut([f64; 3], &Motion),
    ) -> Option<([f64; 3], f64, Probe)> {
        // One loop per combination, so a job with neither zones nor a footprint runs
        // the loop it ran before they existed, not one that tests for them per sample.
        let g = &self.ground;
        match (g.zones().is_some(), g.footprint().is_some()) {
            (false, false) => self.drive_as::<false, false>(from, here, m, sink),
            (false, true) => self.drive_as::<false, true>(from, here, m, sink),
            (true, false) => self.drive_as::<true, false>(from, here, m, sink),
            (true, true) => self.drive_as::<true, true>(from, here, m, sink),
        }
    }

    /// [`HybridSpace::drive`] with zone costs (`ZONES`) and the footprint (`BODY`)
    /// on or off.
    #[inline]
    fn drive_as<const ZONES: bool, const BODY: bool>(
        &self,
        from: [f64; 3],
        here: Probe,
        m: &Motion,
        sink: &mut impl FnMut([f64; 3], &Motion),
    ) -> Option<([f64; 3], f64, Probe)> {
        let g = &self.ground;
        if m.kind == Kind::TurnInPlace {
            let mut p = from;
            for j in 1..=m.samples {
                p = m.at(from, j);
                if !(g.tilt_ok(here.grad, p[2]) && (!BODY || g.body_ok(p[0], p[1], p[2]))) {
                    return None;
                }
                sink(p, m);
            }
            return Some((p, 0.0, here));
        }
        let pieces = m.samples / m.stride;
        let h = m.sigma.abs() / pieces as f64;
        let k = self.cfg.normal_weight;
        let (mut last, mut last_n) = (here, here.normal());
        let mut prev_cell = here.cell;
        let mut cost = 0.0;
        let mut p = from;
        let mut at = here;
        // Zones: each sample's share of its piece (h / stride of travel) at the
        // factor of the sample's nearest cell, plus its layer sum per 3-D metre.
        let zones = if ZONES { g.zones() } else { None };
        let ds = h / m.stride as f64;
        let (mut factors, mut extra, mut prev_z) = (0.0, 0.0, here.z);
        for j in 1..=m.samples {
            p = m.at(from, j);
            at = g.pose_ok::<BODY>(p[0], p[1], p[2])?;
            if !g.transition_ok(prev_cell, at.cell) {
                return None;
            }
            prev_cell = at.cell;
            if let Some(o) = zones {
                let (c, dz) = (at.cell as usize, at.z - prev_z);
                factors += o.factor(c);
                extra += o.extra(c) * (ds * ds + dz * dz).sqrt();
                prev_z = at.z;
            }
            if j % m.stride == 0 {
                let n = at.normal();
                let dz = at.z - last.z;
                let dot = n[0] * last_n[0] + n[1] * last_n[1] + n[2] * last_n[2];
                let base = (h * h + dz * dz).sqrt() * (1.0 + k * (1.0 - dot));
                if ZONES {
                    cost += base * factors / m.stride as f64 + extra;
                    (factors, extra) = (0.0, 0.0);
                } else {
                    cost += base;
                }
                last = at;
                last_n = n;
            }
            sink(p, m);
        }
        Some((p, cost, at))
    }

    /// The motions of an analytic curve's segments (zero-length ones dropped).
    pub fn curve_motions(&self, curve: Curve) -> impl Iterator<Item = Motion> + use<> {
        let r = self.cfg.radius;
        let (s, ds) = (self.ground.s, self.cfg.ds_max);
        (0..curve.segments().len()).filter_map(move |i| {
            let seg = curve.segments()[i];
            let sigma = seg.length * r;
            if sigma.abs() <= 1e-12 {
                return None;
            }
            let kind = if sigma < 0.0 {
                Kind::Reverse
            } else {
                Kind::Forward
            };
            Some(Motion::drive(kind, seg.steer.sign() / r, sigma, s, ds))
        })
    }

    /// Drives a whole curve; returns (penalised cost, plain cost) if every sample
    /// passes and it ends on `to`.
    pub fn drive_curve(
        &self,
        from: [f64; 3],
        here: Probe,
        curve: &Curve,
        mut prev_steer: i8,
        to: [f64; 3],
        sink: &mut impl FnMut([f64; 3], &Motion),
    ) -> Option<(f64, f64)> {
        let (mut p, mut at) = (from, here);
        let (mut total, mut plain) = (0.0, 0.0);
        for m in self.curve_motions(*curve) {
            let (end, c, probe) = self.drive(p, at, &m, sink)?;
            total += c * self.cfg.penalties.factor(m.kind, m.steer(), prev_steer);
            plain += c;
            prev_steer = m.steer();
            p = end;
            at = probe;
        }
        let ok = (p[0] - to[0]).hypot(p[1] - to[1]) < 1e-6 && wrap_pi(p[2] - to[2]).abs() < 1e-6;
        ok.then_some((total, plain))
    }

    /// The shortest analytic curve of this motion model.
    pub fn curve(&self, from: [f64; 3], to: [f64; 3]) -> Option<Curve> {
        if self.cfg.reverse {
            reeds_shepp::shortest(from, to, self.cfg.radius)
        } else {
            Some(dubins::shortest(from, to, self.cfg.radius))
        }
    }

    /// The curve half of the heuristic: Dubins or Reeds-Shepp length to the nearest
    /// acceptable goal pose (to the goal point for `any` heading), less the position
    /// tolerance; the straight line with turns in place, which a curve can overrate.
    fn curve_h(&self, pose: [f64; 3]) -> f64 {
        let goal = &self.cfg.goal;
        let d = (goal.x - pose[0]).hypot(goal.y - pose[1]);
        let line = (d - goal.pos_tol).max(0.0);
        if self.cfg.point_turn {
            return line;
        }
        let r = self.cfg.radius;
        if goal.n_targets == 0 {
            let c = dubins::distance_to_point(pose, [goal.x, goal.y], r, self.cfg.reverse);
            return (c - goal.pos_tol).max(line);
        }
        let best = goal
            .targets()
            .iter()
            .map(|&t| {
                let to = [goal.x, goal.y, t];
                if self.cfg.reverse {
                    reeds_shepp::distance(pose, to, r)
                } else {
                    dubins::distance(pose, to, r)
                }
            })
            .fold(f64::INFINITY, f64::min);
        (best - goal.pos_tol).max(line)
    }

    /// Nav2's analytic expansion schedule: try every max(h / ratio, ratio) expansions
    /// (h in cells), more often as the goal gets closer, and accept only curves no
    /// longer than `max_len`.
    fn try_analytic(
        &self,
        node: &Node,
        here: Probe,
        h: f64,
        emit: &mut impl FnMut(u32, f64, Node),
    ) {
        if self.cfg.max_len <= 0.0 {
            return;
        }
        let desired = ((h / self.ground.s / self.cfg.ratio).floor() as i64)
            .max(self.cfg.ratio.ceil() as i64)
            .max(1);
        let first = self.attempts.get() == 0;
        let due = self.countdown.get().min(desired);
        if !(first || due <= 0) {
            self.countdown.set(due - 1);
            return;
        }
        self.countdown.set(desired - 1);
        self.attempts.set(self.attempts.get() + 1);

        let goal = &self.cfg.goal;
        let from = node.pose;
        let mut cands: [(f64, f64, Option<Curve>); 8] = [(f64::INFINITY, 0.0, None); 8];
        let n = if goal.n_targets == 0 {
            // Any heading: the bearing to the goal and seven others around it.
            let bearing = (goal.y - from[1]).atan2(goal.x - from[0]);
            for (i, c) in cands.iter_mut().enumerate() {
                c.1 = wrap_2pi(bearing + i as f64 * FRAC_PI_4);
            }
            8
        } else {
            for (c, &t) in cands.iter_mut().zip(goal.targets()) {
                c.1 = t;
            }
            goal.n_targets
        };
        for c in &mut cands[..n] {
            if let Some(curve) = self.curve(from, [goal.x, goal.y, c.1]) {
                let len = curve.length() * self.cfg.radius;
                if len <= self.cfg.max_len {
                    *c = (len, c.1, Some(curve));
                }
            }
        }
        cands[..n].sort_by(|a, b| a.0.total_cmp(&b.0));
        let prev = self.prev_steer(node);
        for (_, target, curve) in cands[..n].iter().take(3) {
            let Some(curve) = curve else { break };
            let to = [goal.x, goal.y, *target];
            if let Some((cost, _)) = self.drive_curve(from, here, curve, prev, to, &mut |_, _| {}) {
                emit(
                    self.terminal,
                    cost,
                    Node {
                        pose: to,
                        motion: node.motion,
                        end: END_CURVE,
                    },
                );
                return;
            }
        }
    }
}

impl SearchSpace for HybridSpace<'_> {
    type Payload = Node;

    fn num_states(&self) -> usize {
        self.terminal as usize + 1
    }

    fn heuristic(&self, state: u32, node: &Node) -> f64 {
        if state == self.terminal {
            return 0.0;
        }
        let cell = state / self.cfg.bins;
        let h2 = self.dist.query(cell);
        if !h2.is_finite() {
            return f64::INFINITY;
        }
        h2.max(self.curve_h(node.pose))
    }

    fn is_goal(&self, state: u32) -> bool {
        state == self.terminal
    }

    fn expand(&self, state: u32, node: &Node, emit: &mut impl FnMut(u32, f64, Node)) {
        if state == self.terminal {
            return;
        }
        let from = node.pose;
        let Some(here) = self.ground.probe(from[0], from[1]) else {
            return;
        };
        let goal = &self.cfg.goal;
        let pen = &self.cfg.penalties;

        // 1. Already at the goal, perhaps after turning in place to its heading.
        if (goal.x - from[0]).hypot(goal.y - from[1]) <= goal.pos_tol {
            if goal.heading_ok(from[2]) {
                emit(
                    self.terminal,
                    0.0,
                    Node {
                        end: END_HERE,
                        ..*node
                    },
                );
            } else if self.cfg.point_turn {
                let target = goal.nearest_target(from[2]);
                let m = Motion::turn(wrap_pi(target - from[2]));
                if self.drive(from, here, &m, &mut |_, _| {}).is_some() {
                    emit(
                        self.terminal,
                        pen.point_turn * m.dtheta.abs(),
                        Node {
                            pose: [from[0], from[1], target],
                            motion: node.motion,
                            end: END_TURN,
                        },
                    );
                }
            }
        }

        // 2. A curve straight to the goal.
        let h = self.heuristic(state, node);
        if h.is_finite() {
            self.try_analytic(node, here, h, emit);
        }

        // 3. The primitives.
        let prev = self.prev_steer(node);
        for (i, m) in self.cfg.motions.iter().enumerate() {
            let Some((end, cost, at)) = self.drive(from, here, m, &mut |_, _| {}) else {
                continue;
            };
            let next = self.state(at.cell, end[2]);
            if next == state {
                continue;
            }
            let step = if m.kind == Kind::TurnInPlace {
                pen.point_turn * m.dtheta.abs()
            } else {
                cost * pen.factor(m.kind, m.steer(), prev)
            };
            emit(
                next,
                step,
                Node {
                    pose: [end[0], end[1], wrap_2pi(end[2])],
                    motion: i as u8,
                    end: 0,
                },
            );
        }
    }

    const SPARSE: bool = true;
    const GOAL_ON_GENERATION: bool = true;
}
