//! The ground under a continuous pose, and the limits a pose must respect.
//!
//! The model, so that a test can re-derive it: a point (x, y) is on the ground when it
//! lies within the grid's cell centres and every cell with a non-zero bilinear weight
//! at it is traversable under `reference-v1` (height, normal, slope <= max_slope).
//! Height and gradient are the bilinear blends of those cells' heights and of their
//! gradients (-n_x/n_z, -n_y/n_z), i.e. the `cost-model.md` differences. The tilt of
//! the rover at heading theta follows `anchors.md`: with f = (cos, sin), l = (-sin,
//! cos), g_f = grad.f, g_l = grad.l, pitch = atan(g_f) and
//! roll = asin(g_l / sqrt((1 + g_f^2 + g_l^2)(1 + g_f^2))).
//! Between two consecutive samples of a motion (at most half a cell apart) the
//! nearest cells must form a valid grid move (step limit, no corner cutting), so
//! every SE(2) path shadows a grid path: the 2-D heuristic is a true relaxation.
//!
//! A job's zones ([`Overlay`]) close cells: a closed cell may not be entered, here
//! and in the 2-D heuristic's grid alike. With a footprint ([`FootprintTable`]) a
//! pose is valid only when every cell under the rover's rectangle may be entered,
//! besides the point rules above.

use super::footprint::FootprintTable;
use crate::plan::cost::{CellVerdict, cell_verdict};
use crate::plan::zones::Overlay;
use crate::terrain::Terrain;
use std::sync::Arc;

/// Limits a pose must respect (degrees and metres, as the request gives them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    pub max_slope_deg: f64,
    pub max_step_m: Option<f64>,
    pub max_pitch_deg: f64,
    pub max_roll_deg: f64,
}

/// What the ground is at a point.
#[derive(Debug, Clone, Copy)]
pub struct Probe {
    pub z: f64,
    /// (dz/dx, dz/dy).
    pub grad: [f64; 2],
    /// Index of the nearest cell (rounding as `Grid::nearest_cell`).
    pub cell: u32,
}

impl Probe {
    /// Unit surface normal.
    #[inline]
    pub fn normal(&self) -> [f64; 3] {
        let [gx, gy] = self.grad;
        let n = (gx * gx + gy * gy + 1.0).sqrt();
        [-gx / n, -gy / n, 1.0 / n]
    }
}

/// Pitch and roll (radians) at heading `theta` on ground of gradient `grad`.
#[inline]
pub fn tilt(grad: [f64; 2], theta: f64) -> (f64, f64) {
    let (gf, gl) = along(grad, theta);
    let roll = (gl / ((1.0 + gf * gf + gl * gl) * (1.0 + gf * gf)).sqrt()).asin();
    (gf.atan(), roll)
}

#[inline]
fn along(grad: [f64; 2], theta: f64) -> (f64, f64) {
    let (s, c) = theta.sin_cos();
    (grad[0] * c + grad[1] * s, -grad[0] * s + grad[1] * c)
}

/// The terrain, prepared for evaluating poses under one set of limits.
pub struct Ground<'a> {
    pub terrain: &'a Terrain,
    pub rows: usize,
    pub cols: usize,
    pub s: f64,
    x0: f64,
    y0: f64,
    /// `reference-v1` traversability per cell, or empty to evaluate it per call
    /// (validating two endpoints should not cost a pass over the grid).
    mask: Arc<[bool]>,
    tan_pitch: f64,
    sin_roll: f64,
    pub max_step: f64,
    pub limits: Limits,
    /// The job's zones: the cells they close (read per call without a mask) and,
    /// when it has factors or layer sums, the costs [`Ground::zones`] hands out.
    overlay: Option<&'a Overlay>,
    footprint: Option<&'a FootprintTable>,
    /// With a footprint: cells where a pose's rectangle needs no test
    /// ([`super::footprint::clear`]; empty: test everywhere).
    clear: Arc<[bool]>,
}

/// Whether cell `i` may be entered: traversable under `max_slope_deg` and open.
#[inline]
fn enterable(terrain: &Terrain, max_slope_deg: f64, overlay: Option<&Overlay>, i: usize) -> bool {
    cell_verdict(terrain, max_slope_deg, i) == CellVerdict::Ok
        && !overlay.is_some_and(|o| o.is_closed(i))
}

/// Which cells may be entered under `max_slope_deg` and the job's zones (shared
/// through the cache).
pub fn mask(terrain: &Terrain, max_slope_deg: f64, overlay: Option<&Overlay>) -> Arc<[bool]> {
    (0..terrain.grid.len())
        .map(|i| enterable(terrain, max_slope_deg, overlay, i))
        .collect()
}

impl<'a> Ground<'a> {
    /// Ground that checks cells as it reads them (for a few probes).
    pub fn new(terrain: &'a Terrain, limits: Limits) -> Self {
        Self::with_mask(terrain, limits, Arc::from(Vec::new()))
    }

    /// Ground reading traversability from `mask` (from [`mask`] with the same
    /// terrain and `max_slope_deg`).
    pub fn with_mask(terrain: &'a Terrain, limits: Limits, mask: Arc<[bool]>) -> Self {
        let g = &terrain.grid;
        debug_assert!(mask.is_empty() || mask.len() == g.len());
        Self {
            terrain,
            rows: g.rows(),
            cols: g.cols(),
            s: g.cell_size(),
            x0: g.origin()[0],
            y0: g.origin()[1],
            mask,
            tan_pitch: limits.max_pitch_deg.to_radians().tan(),
            sin_roll: limits.max_roll_deg.to_radians().sin(),
            max_step: limits.max_step_m.unwrap_or(f64::INFINITY),
            limits,
            overlay: None,
            footprint: None,
            clear: Arc::from(Vec::new()),
        }
    }

    /// This ground under a job's zones (the mask, if any, must already close what
    /// they close: [`mask`] with the same overlay).
    pub fn with_zones(mut self, overlay: Option<&'a Overlay>) -> Self {
        self.overlay = overlay;
        self
    }

    /// This ground for a rover body instead of a point.
    pub fn with_footprint(mut self, footprint: Option<&'a FootprintTable>) -> Self {
        self.footprint = footprint;
        self
    }

    /// The footprint checked at every pose, if any.
    pub fn footprint(&self) -> Option<&'a FootprintTable> {
        self.footprint
    }

    /// This ground with the footprint's clear cells ([`super::footprint::clear`] of
    /// this ground's cells, with the footprint's reach).
    pub fn with_clear(mut self, clear: Arc<[bool]>) -> Self {
        debug_assert!(clear.is_empty() || clear.len() == self.rows * self.cols);
        self.clear = clear;
        self
    }

    /// The zones' per-cell costs, when the job has penalty factors or layer sums.
    #[inline]
    pub fn zones(&self) -> Option<&'a Overlay> {
        self.overlay
            .filter(|o| o.factor.is_some() || o.extra.is_some())
    }

    /// Whether cell `i` may be entered (`reference-v1`, and open under the zones).
    #[inline]
    pub fn passable(&self, i: usize) -> bool {
        if self.mask.is_empty() {
            enterable(self.terrain, self.limits.max_slope_deg, self.overlay, i)
        } else {
            self.mask[i]
        }
    }

    /// Whether the rover's rectangle at pose (x, y, theta), which must be on the
    /// grid, covers only cells that may be entered (always, for a point).
    #[inline]
    pub fn body_ok(&self, x: f64, y: f64, theta: f64) -> bool {
        self.body_ok_near(self.cell_at(x, y), x, y, theta)
    }

    /// [`Ground::body_ok`] given the pose's nearest cell.
    #[inline]
    fn body_ok_near(&self, cell: u32, x: f64, y: f64, theta: f64) -> bool {
        self.footprint.is_none_or(|f| {
            self.clear.get(cell as usize).is_some_and(|&c| c)
                || f.all_open(
                    (self.rows, self.cols, [self.x0, self.y0]),
                    [x, y, theta],
                    |i| self.passable(i),
                )
        })
    }

    /// A cell under the rover's rectangle at a pose that may not be entered, if any
    /// (for messages).
    pub fn body_blocker(&self, x: f64, y: f64, theta: f64) -> Option<usize> {
        let f = self.footprint?;
        let mut bad = None;
        f.all_open(
            (self.rows, self.cols, [self.x0, self.y0]),
            [x, y, theta],
            |i| {
                let ok = self.passable(i);
                if !ok {
                    bad = Some(i);
                }
                ok
            },
        );
        bad
    }

    /// The shared traversability mask (empty when checked per call).
    pub fn mask(&self) -> &Arc<[bool]> {
        &self.mask
    }

    /// Index of the cell nearest to (x, y); the point must be on the grid.
    #[inline]
    pub fn cell_at(&self, x: f64, y: f64) -> u32 {
        // Rounding half up by a cast: the fractions are >= 0 on the grid (casts
        // saturate at 0 off it), and a cast is not a libm call as `round` is on x86-64.
        let r = ((y - self.y0) / self.s + 0.5) as usize;
        let c = ((x - self.x0) / self.s + 0.5) as usize;
        (r.min(self.rows - 1) * self.cols + c.min(self.cols - 1)) as u32
    }

    /// The ground at (x, y), or `None` where the point is off the grid or next to a
    /// cell that may not be entered.
    #[inline]
    pub fn probe(&self, x: f64, y: f64) -> Option<Probe> {
        let fr = (y - self.y0) / self.s;
        let fc = (x - self.x0) / self.s;
        let (rmax, cmax) = ((self.rows - 1) as f64, (self.cols - 1) as f64);
        if !(fr >= 0.0 && fc >= 0.0 && fr <= rmax && fc <= cmax) {
            return None;
        }
        // Non-negative here, so the cast is the floor.
        let (r0, c0) = (fr as usize, fc as usize);
        let (tr, tc) = (fr - r0 as f64, fc - c0 as f64);
        let r1 = if tr > 0.0 { r0 + 1 } else { r0 };
        let c1 = if tc > 0.0 { c0 + 1 } else { c0 };
        let z = self.terrain.grid.heights();
        let layers = &self.terrain.layers;
        let mut zz = 0.0;
        let mut gg = [0.0; 2];
        for (r, wr) in [(r0, 1.0 - tr), (r1, tr)] {
            for (c, wc) in [(c0, 1.0 - tc), (c1, tc)] {
                let i = r * self.cols + c;
                if !self.passable(i) {
                    return None;
                }
                // A traversable cell has a normal; its gradient is -n_xy / n_z.
                let (w, n) = (wr * wc, layers.normal(i));
                zz += w * z[i];
                gg[0] -= w * n[0] / n[2];
                gg[1] -= w * n[1] / n[2];
            }
        }
        let r = if tr >= 0.5 { r1 } else { r0 };
        let c = if tc >= 0.5 { c1 } else { c0 };
        Some(Probe {
            z: zz,
            grad: gg,
            cell: (r * self.cols + c) as u32,
        })
    }

    /// Whether pitch and roll at heading `theta` are within the limits (compared in
    /// tangent/sine space: no inverse trigonometry per sample).
    #[inline]
    pub fn tilt_ok(&self, grad: [f64; 2], theta: f64) -> bool {
        let (gf, gl) = along(grad, theta);
        gf.abs() <= self.tan_pitch
            && gl.abs() <= self.sin_roll * ((1.0 + gf * gf + gl * gl) * (1.0 + gf * gf)).sqrt()
    }

    /// Whether moving between the nearest cells `a` and `b` of two consecutive
    /// samples is a valid grid move: within the step limit and, diagonally, with both
    /// orthogonal cells traversable.
    #[inline]
    pub fn transition_ok(&self, a: u32, b: u32) -> bool {
        if a == b {
            return true;
        }
        let z = self.terrain.grid.heights();
        let (a, b) = (a as usize, b as usize);
        if (z[b] - z[a]).abs() > self.max_step {
            return false;
        }
        let (ra, ca) = (a / self.cols, a % self.cols);
        let (rb, cb) = (b / self.cols, b % self.cols);
        if ra != rb && ca != cb {
            return self.passable(ra * self.cols + cb) && self.passable(rb * self.cols + ca);
        }
        true
    }

    /// The full check of one pose: on the ground, within the tilt limits and, when
    /// `BODY` (pass whether a footprint is set), its whole body on cells that may be
    /// entered; a constant, so that the point's check has no footprint test in it.
    #[inline]
    pub fn pose_ok<const BODY: bool>(&self, x: f64, y: f64, theta: f64) -> Option<Probe> {
        let p = self.probe(x, y)?;
        (self.tilt_ok(p.grad, theta) && (!BODY || self.body_ok_near(p.cell, x, y, theta)))
            .then_some(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::Grid;

    fn limits(pitch: f64, roll: f64) -> Limits {
        Limits {
            max_slope_deg: 45.0,
            max_step_m: None,
            max_pitch_deg: pitch,
            max_roll_deg: roll,
        }
    }

    #[test]
    fn tilt_on_a_plane_matches_the_formula() {
        // z = 0.5 y: slope atan(0.5) = 26.6 deg, rising to the north.
        let t = Terrain::new(Grid::from_fn(6, 6, 0.5, [0.0, 0.0], |_, y| 0.5 * y).unwrap());
        let g = Ground::new(&t, limits(30.0, 25.0));
        let p = g.probe(1.1, 1.3).unwrap();
        assert!((p.grad[0]).abs() < 1e-12 && (p.grad[1] - 0.5).abs() < 1e-12);
        // Facing north: all pitch. Facing east: all roll, left side up.
        let (pitch, roll) = tilt(p.grad, std::f64::consts::FRAC_PI_2);
        assert!((pitch.to_degrees() - 26.565).abs() < 1e-3 && roll.abs() < 1e-12);
        let (pitch, roll) = tilt(p.grad, 0.0);
        assert!(pitch.abs() < 1e-12 && (roll.to_degrees() - 26.565).abs() < 1e-3);
        assert!(g.tilt_ok(p.grad, std::f64::consts::FRAC_PI_2));
        assert!(
            !g.tilt_ok(p.grad, 0.0),
            "26.6 deg of roll breaks a 25 deg limit"
        );
        // Off the grid, and exactly on its last centre.
        assert!(g.probe(-0.01, 1.0).is_none());
        assert!(g.probe(2.5, 2.5).is_some());
    }

    #[test]
    fn a_point_next_to_a_missing_cell_is_off_the_ground() {
        let mut grid = Grid::from_fn(4, 4, 1.0, [0.0, 0.0], |_, _| 0.0).unwrap();
        grid.set_missing(grid.index(1, 2));
        let t = Terrain::new(grid);
        let g = Ground::new(&t, limits(30.0, 25.0));
        assert!(
            g.probe(1.0, 1.0).is_some(),
            "cell centre: only its own cell counts"
        );
        assert!(
            g.probe(1.5, 1.0).is_none(),
            "between (1,1) and the hole at (1,2)"
        );
        assert!(g.probe(0.5, 0.5).is_some());
        // A diagonal move (1,1) -> (2,2) past the hole at (1,2) cuts its corner.
        assert!(!g.transition_ok(g.cell_at(1.0, 1.0), g.cell_at(2.0, 2.0)));
        assert!(g.transition_ok(g.cell_at(0.0, 0.0), g.cell_at(1.0, 1.0)));
    }
}
