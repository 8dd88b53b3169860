//! What a grid search minimises, as a type the search space is generic over, so
//! `reference-v1` jobs run exactly the code they ran before the other models came.
//!
//! `energy-v1` with regeneration has negative moves; the search runs on the reduced
//! costs `c(a, b) - (phi(b) - phi(a))` with `cost-model.md`'s potential, which are
//! never negative, and adds `phi(goal) - phi(start)` back ([`MoveCost::offset`]).

use crate::plan::cost::move_cost;
use crate::plan::objective::{EnergyParams, TimeParams};
use crate::plan::zones::Overlay;

/// A grid objective.
pub trait MoveCost: Copy + Send + Sync {
    /// The reverse move costs the same bits (the two-sided search needs it).
    const SYMMETRIC: bool;
    /// The request's distance heuristics apply (`reference-v1`); otherwise
    /// [`MoveCost::bound`] is the heuristic.
    const DISTANCE_HEURISTICS: bool;
    /// Cost of a move of horizontal length `d` (`d2` its square) from `a` to `b`
    /// (normal and height of each; `j` is b's cell), as the search sees it.
    fn cost(
        &self,
        d: f64,
        d2: f64,
        k: f64,
        a: ([f64; 3], f64),
        b: ([f64; 3], f64),
        j: usize,
    ) -> f64;
    /// Whether the job's zones close cell `j` (never, without an overlay).
    #[inline(always)]
    fn closed(&self, _j: usize) -> bool {
        false
    }
    /// An admissible, consistent lower bound of the remaining cost from a cell of
    /// height `z` whose straight-line horizontal distance to the goal region is
    /// `dist` metres.
    fn bound(&self, dist: f64, z: f64) -> f64;
    /// The true cost of a path from height `za` to `zb` minus its search cost.
    fn offset(&self, za: f64, zb: f64) -> f64;
    /// A lower bound of the search cost of any move at least `d` long
    /// horizontally, with normal weight `k`; 0 where there is none above 0.
    fn least(&self, _d: f64, _k: f64) -> f64 {
        0.0
    }
}

/// A model's own move cost with a zone factor applied as the spec says (to the
/// base cost, and not to a negative one).
pub trait Base: MoveCost {
    fn scaled(
        &self,
        d: f64,
        d2: f64,
        k: f64,
        a: ([f64; 3], f64),
        b: ([f64; 3], f64),
        f: f64,
    ) -> f64;
}

/// A model under a job's zones and layers: closed cells, `base * f(b)` and
/// `+ sum w_i L_i(b) l`. Factors >= 1 and layer terms >= 0 only raise costs, so the
/// model's heuristic stays admissible and consistent.
#[derive(Debug, Clone, Copy)]
pub struct Overlaid<'a, O: Base> {
    pub inner: O,
    pub overlay: &'a Overlay,
}

impl<O: Base> MoveCost for Overlaid<'_, O> {
    const SYMMETRIC: bool = false;
    const DISTANCE_HEURISTICS: bool = O::DISTANCE_HEURISTICS;
    #[inline(always)]
    fn cost(
        &self,
        d: f64,
        d2: f64,
        k: f64,
        a: ([f64; 3], f64),
        b: ([f64; 3], f64),
        j: usize,
    ) -> f64 {
        let dz = b.1 - a.1;
        self.inner.scaled(d, d2, k, a, b, self.overlay.factor(j))
            + self.overlay.extra(j) * (d2 + dz * dz).sqrt()
    }
    #[inline(always)]
    fn closed(&self, j: usize) -> bool {
        self.overlay.is_closed(j)
    }
    fn bound(&self, dist: f64, z: f64) -> f64 {
        self.inner.bound(dist, z)
    }
    fn offset(&self, za: f64, zb: f64) -> f64 {
        self.inner.offset(za, zb)
    }
    /// Zone factors (>= 1) and layer terms (>= 0) only raise the model's costs.
    fn least(&self, d: f64, k: f64) -> f64 {
        self.inner.least(d, k)
    }
}

/// `reference-v1`.
#[derive(Debug, Clone, Copy)]
pub struct Reference;

impl MoveCost for Reference {
    const SYMMETRIC: bool = true;
    const DISTANCE_HEURISTICS: bool = true;
    #[inline(always)]
    fn cost(
        &self,
        _d: f64,
        d2: f64,
        k: f64,
        a: ([f64; 3], f64),
        b: ([f64; 3], f64),
        _j: usize,
    ) -> f64 {
        move_cost(d2, k, a, b)
    }
    fn bound(&self, dist: f64, _z: f64) -> f64 {
        dist
    }
    fn offset(&self, _za: f64, _zb: f64) -> f64 {
        0.0
    }
    /// `sqrt(d^2 + dz^2) >= d`, and `1 + k (1 - dot) >= 1` for unit normals and
    /// `k >= 0` (up to rounding, which the engine's margin of two covers).
    fn least(&self, d: f64, k: f64) -> f64 {
        if k >= 0.0 { d } else { 0.0 }
    }
}

/// `energy-v1`, on reduced costs.
#[derive(Debug, Clone, Copy)]
pub struct Energy {
    pub p: EnergyParams,
    /// The goal cell's height, when the goal is one cell (no tolerance).
    pub goal_z: Option<f64>,
}

impl Base for Reference {
    #[inline(always)]
    fn scaled(
        &self,
        _d: f64,
        d2: f64,
        k: f64,
        a: ([f64; 3], f64),
        b: ([f64; 3], f64),
        f: f64,
    ) -> f64 {
        move_cost(d2, k, a, b) * f
    }
}

impl Base for Energy {
    #[inline(always)]
    fn scaled(
        &self,
        d: f64,
        _d2: f64,
        _k: f64,
        a: ([f64; 3], f64),
        b: ([f64; 3], f64),
        f: f64,
    ) -> f64 {
        let base = self.p.move_wh(d, b.1 - a.1);
        let base = if base >= 0.0 { base * f } else { base };
        // Never negative in exact arithmetic, but it can be 0 (a descent without
        // regeneration), and the engine's cost words read 0 as "not reached yet":
        // the smallest normal f64 instead, which no sum of real costs notices.
        (base - (self.p.potential(b.1) - self.p.potential(a.1))).max(f64::MIN_POSITIVE)
    }
}

impl Base for Time {
    #[inline(always)]
    fn scaled(
        &self,
        d: f64,
        _d2: f64,
        _k: f64,
        a: ([f64; 3], f64),
        b: ([f64; 3], f64),
        f: f64,
    ) -> f64 {
        self.p.move_s(d, b.1 - a.1, self.theta_lim_deg) * f
    }
}

impl MoveCost for Energy {
    const SYMMETRIC: bool = false;
    const DISTANCE_HEURISTICS: bool = false;
    #[inline(always)]
    fn cost(
        &self,
        d: f64,
        d2: f64,
        k: f64,
        a: ([f64; 3], f64),
        b: ([f64; 3], f64),
        _j: usize,
    ) -> f64 {
        self.scaled(d, d2, k, a, b, 1.0)
    }
    /// Without regeneration, the spec's `max(0, m g (Crr D + z_goal - z)) / (eta
    /// 3600)` (one goal cell only: with a tolerance the goal's height is not one
    /// number, and the bound falls back to 0). With it, every reduced move costs at
    /// least `rho m g Crr d / 3600` (a descent recovers `rho m g |dz|`, which the
    /// potential takes back), so `rho m g Crr D / 3600` is consistent.
    fn bound(&self, dist: f64, z: f64) -> f64 {
        let scale = self.p.mass_kg * self.p.gravity_m_s2 / 3600.0;
        let crr = self.p.rolling_resistance;
        if self.p.regen_efficiency > 0.0 {
            return self.p.regen_efficiency * scale * crr * dist;
        }
        match self.goal_z {
            Some(gz) => (scale * (crr * dist + gz - z)).max(0.0) / self.p.drive_efficiency,
            None => 0.0,
        }
    }
    fn offset(&self, za: f64, zb: f64) -> f64 {
        self.p.potential(zb) - self.p.potential(za)
    }
}

/// `time-v1`.
#[derive(Debug, Clone, Copy)]
pub struct Time {
    pub p: TimeParams,
    /// The job's `max_slope_deg`.
    pub theta_lim_deg: f64,
}

impl MoveCost for Time {
    const SYMMETRIC: bool = true;
    const DISTANCE_HEURISTICS: bool = false;
    #[inline(always)]
    fn cost(
        &self,
        d: f64,
        d2: f64,
        k: f64,
        a: ([f64; 3], f64),
        b: ([f64; 3], f64),
        _j: usize,
    ) -> f64 {
        // A factor of 1 is exact: the same bits as the unscaled time.
        self.scaled(d, d2, k, a, b, 1.0)
    }
    /// Every move takes at least its horizontal length at top speed.
    fn bound(&self, dist: f64, _z: f64) -> f64 {
        dist / self.p.max_speed_m_s
    }
    fn offset(&self, _za: f64, _zb: f64) -> f64 {
        0.0
    }
    /// At least the horizontal length at the top speed (the speed is never above
    /// it: the minimum fraction is at most 1).
    fn least(&self, d: f64, _k: f64) -> f64 {
        let top = self.p.max_speed_m_s * self.p.min_speed_fraction.max(1.0);
        if top > 0.0 { d / top } else { 0.0 }
    }
}
