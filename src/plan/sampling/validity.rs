//! Motion validity and edge cost in continuous coordinates.
//!
//! **Where the ground is.** A point's height is the bilinear blend of the (up to four)
//! cell heights around it, its normal the same blend of the cell normals, renormalised.
//! A point is valid iff it lies on the grid and *every cell that carries weight in that
//! blend* is traversable under [`cell_verdict`] (height present, normal defined, slope
//! <= `max_slope_deg`). Two consequences make costs comparable with grid A*: every move
//! the 8-connected grid allows (no corner cutting) is a valid straight edge here, and
//! the blended slope can never exceed the limit (the cone of normals within
//! `max_slope_deg` of vertical is convex).
//!
//! **Edges** are polylines (straight edges are one chord, arcs and fillets many). The
//! cell check is exact, not sampled: a chord is cut where it crosses grid lines
//! (between cell centres), the set of weighted cells is constant on each piece, and
//! one point of each piece is checked. Heights and normals are then sampled at
//! spacing <= `cell_size / SAMPLES_PER_CELL` for the height limits and the cost.
//! Height limits compare samples one window apart along the edge (the endpoints
//! when the edge is shorter than the window): `max_height_step_m` over a window of
//! `step_size_m` (the thesis's "height step between tree nodes") and the grid's
//! `constraints.max_step_m` over a window of one cell.
//!
//! **Cost** is `reference-v1` integrated along the edge. Between consecutive samples,
//! horizontal distance l and height change dz:
//!
//! ```text
//! cost += sqrt(l^2 + dz^2) * (1 + k * (s / l)^2 * (1 - n_a . n_b))
//! ```
//!
//! The `(s / l)^2` factor is why this is not simply A*'s formula at a finer step:
//! `1 - cos(theta)` shrinks with the square of the distance between the two normals,
//! so summed naively over samples l apart it vanishes as l -> 0. Rescaled to one cell
//! (s) it converges to a density that equals A*'s for a straight move on smoothly
//! curved ground, independent of the sampling spacing. `1 - n_a . n_b` is computed as
//! `|n_a - n_b|^2 / 2`, which is exact for unit vectors and keeps its precision.
//!
//! **Zones** (`cost-model.md`, "Extensions"; [`crate::plan::zones::Overlay`]). A cell
//! the overlay closes (keep-out, clearance, an impassable layer) counts as not
//! traversable wherever the checks above ask about traversability (a chord touching
//! one is refused as [`Reject::Zone`]). Penalty factors and layer sums enter the cost
//! per piece between consecutive samples: with `c` the nearest cell (halves rounded
//! up) to the piece's *midpoint*,
//!
//! ```text
//! cost += piece_cost * factor(c) + extra(c) * sqrt(l^2 + dz^2)
//! ```
//!
//! The midpoint rather than either end, so that an edge costs the same in both
//! directions (RRT* uses one trace for choose-parent and rewiring). Factors >= 1 and
//! extras >= 0 only raise costs, so every lower bound the planners use (3-D or 2-D
//! distance) stays one. Without factors and layers the sample loop has no zone test.

use crate::plan::cost::{CellVerdict, cell_verdict};
use crate::plan::zones::Overlay;
use crate::terrain::Terrain;
use serde::{Deserialize, Serialize};
use std::cell::RefCell;
use utoipa::ToSchema;

/// Edge samples per cell length: sub-cell spacing for validity and cost.
pub const SAMPLES_PER_CELL: f64 = 4.0;

/// Why an extension was refused: the limit that rejected it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reject {
    /// Leaves the grid.
    Outside,
    /// Touches a cell with no height (nodata or an obstacle).
    Missing,
    /// Touches a cell steeper than `max_slope_deg` (or with no defined slope).
    Slope,
    /// Height change over one step exceeds `max_height_step_m`.
    HeightStep,
    /// Height change over one cell exceeds `constraints.max_step_m`.
    MaxStep,
    /// Angle to the parent's edge exceeds `max_turn_deg`.
    Turn,
    /// Touches a cell closed by a keep-out, the clearance or a layer.
    Zone,
}

/// How many extensions each limit rejected.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
pub struct Rejections {
    /// Left the grid.
    pub outside: u64,
    /// Touched a missing cell (nodata or obstacle).
    pub missing: u64,
    /// Touched a cell over `constraints.max_slope_deg`.
    pub slope: u64,
    /// Broke `planner.max_height_step_m`.
    pub height_step: u64,
    /// Broke `constraints.max_step_m`.
    pub max_step: u64,
    /// Broke `planner.max_turn_deg`.
    pub turn: u64,
    /// Touched a cell closed by `constraints.keep_out`, `constraints.clearance_m` or
    /// an impassable `cost.layers` value.
    #[serde(default)]
    pub zone: u64,
}

impl Rejections {
    pub fn count(&mut self, r: Reject) {
        *match r {
            Reject::Outside => &mut self.outside,
            Reject::Missing => &mut self.missing,
            Reject::Slope => &mut self.slope,
            Reject::HeightStep => &mut self.height_step,
            Reject::MaxStep => &mut self.max_step,
            Reject::Turn => &mut self.turn,
            Reject::Zone => &mut self.zone,
        } += 1;
    }

    pub fn total(&self) -> u64 {
        self.outside
            + self.missing
            + self.slope
            + self.height_step
            + self.max_step
            + self.turn
            + self.zone
    }

    /// The limit that rejected most extensions, as (request field, count).
    pub fn dominant(&self) -> Option<(&'static str, u64)> {
        [
            ("the grid's extent", self.outside),
            ("missing cells (nodata or obstacles)", self.missing),
            ("constraints.max_slope_deg", self.slope),
            ("planner.max_height_step_m", self.height_step),
            ("constraints.max_step_m", self.max_step),
            ("planner.max_turn_deg", self.turn),
            ("cells closed by keep-outs, clearance or layers", self.zone),
        ]
        .into_iter()
        .filter(|(_, n)| *n > 0)
        .max_by_key(|(_, n)| *n)
    }
}

/// What tracing a valid edge yields.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trace {
    /// `reference-v1` cost integrated along the edge.
    pub cost: f64,
    /// Horizontal length.
    pub length_2d: f64,
}

/// A sampled point of the ground.
#[derive(Debug, Clone, Copy)]
struct Ground {
    z: f64,
    n: [f64; 3],
}

/// The terrain seen by a sampling planner, with its limits.
pub struct Field<'a> {
    terrain: &'a Terrain,
    rows: usize,
    cols: usize,
    s: f64,
    x0: f64,
    y0: f64,
    /// Per cell: 0 traversable, 1 missing, 2 too steep or no normal, 3 closed by
    /// the job's zones.
    code: Vec<u8>,
    /// The overlay, when it has factors or layer sums (costs per piece).
    zones: Option<&'a Overlay>,
    k: f64,
    /// (window, limit) for `max_height_step_m`.
    height_step: Option<(f64, f64)>,
    /// (window, limit) for `constraints.max_step_m`.
    max_step: Option<(f64, f64)>,
    spacing: f64,
    passable_cells: usize,
    scratch: RefCell<Vec<(f64, f64)>>,
}

/// Limits a [`Field`] enforces.
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    pub max_slope_deg: f64,
    pub normal_weight: f64,
    /// (window in metres, height limit in metres).
    pub height_step: Option<(f64, f64)>,
    /// Grid constraint `max_step_m`; its window is one cell.
    pub max_step_m: Option<f64>,
}

const SNAP: f64 = 1e-9;

impl<'a> Field<'a> {
    /// The field of a terrain under `limits`.
    pub fn new(terrain: &'a Terrain, limits: Limits) -> Self {
        Self::with_overlay(terrain, limits, None)
    }

    /// The field of a terrain under `limits` and, when the job has any, its zones.
    pub fn with_overlay(
        terrain: &'a Terrain,
        limits: Limits,
        overlay: Option<&'a Overlay>,
    ) -> Self {
        let g = &terrain.grid;
        let code: Vec<u8> = (0..g.len())
            .map(|i| match cell_verdict(terrain, limits.max_slope_deg, i) {
                CellVerdict::Ok if overlay.is_some_and(|o| o.is_closed(i)) => 3,
                CellVerdict::Ok => 0,
                CellVerdict::Missing => 1,
                CellVerdict::NoNormal | CellVerdict::TooSteep { .. } => 2,
            })
            .collect();
        let zones = overlay.filter(|o| o.factor.is_some() || o.extra.is_some());
        let passable_cells = code.iter().filter(|&&c| c == 0).count();
        let s = g.cell_size();
        Self {
            terrain,
            rows: g.rows(),
            cols: g.cols(),
            s,
            x0: g.origin()[0],
            y0: g.origin()[1],
            code,
            zones,
            k: limits.normal_weight,
            height_step: limits.height_step,
            max_step: limits.max_step_m.map(|m| (s, m)),
            spacing: s / SAMPLES_PER_CELL,
            passable_cells,
            scratch: RefCell::new(Vec::new()),
        }
    }

    pub fn terrain(&self) -> &Terrain {
        self.terrain
    }

    pub fn cell_size(&self) -> f64 {
        self.s
    }

    /// Area of the traversable cells, square metres (RRT*'s free-space measure).
    pub fn free_area(&self) -> f64 {
        self.passable_cells as f64 * self.s * self.s
    }

    /// The grid's extent as `[x_min, x_max, y_min, y_max]` (cell centres).
    pub fn bounds(&self) -> [f64; 4] {
        [
            self.x0,
            self.x0 + (self.cols - 1) as f64 * self.s,
            self.y0,
            self.y0 + (self.rows - 1) as f64 * self.s,
        ]
    }

    pub fn inside(&self, p: [f64; 2]) -> bool {
        let b = self.bounds();
        let e = SNAP * self.s;
        p[0] >= b[0] - e && p[0] <= b[1] + e && p[1] >= b[2] - e && p[1] <= b[3] + e
    }

    pub fn cell_passable(&self, row: usize, col: usize) -> bool {
        self.code[row * self.cols + col] == 0
    }

    /// Fractional coordinate on one axis as (lower cell, weight of the upper one),
    /// snapped to a grid line when within rounding. Written without `floor`/`round`,
    /// which are library calls on baseline x86-64 and showed in profiles.
    #[inline]
    fn axis(v: f64, n: usize) -> Option<(usize, f64)> {
        let max = (n - 1) as f64;
        if !(v >= -SNAP && v <= max + SNAP) {
            return None;
        }
        if n == 1 {
            return Some((0, 0.0));
        }
        let v = v.clamp(0.0, max);
        let mut i = v as usize; // floor, as v >= 0
        let mut t = v - i as f64;
        if t < SNAP {
            t = 0.0;
        } else if t > 1.0 - SNAP {
            i += 1;
            t = 0.0;
        }
        if i > n - 2 {
            // On the last line: the last square, full weight on its upper side.
            return Some((n - 2, 1.0));
        }
        Some((i, t))
    }

    /// Whether every cell weighing at a point is traversable (no heights or normals:
    /// the cheap half of [`Field::ground`], for the exact chord check).
    #[inline]
    fn cells_clear(&self, x: f64, y: f64) -> Result<(), Reject> {
        let (Some((r0, tr)), Some((c0, tc))) = (
            Self::axis((y - self.y0) / self.s, self.rows),
            Self::axis((x - self.x0) / self.s, self.cols),
        ) else {
            return Err(Reject::Outside);
        };
        let rows: &[usize] = if tr == 0.0 {
            &[0]
        } else if tr == 1.0 {
            &[1]
        } else {
            &[0, 1]
        };
        let cols: &[usize] = if tc == 0.0 {
            &[0]
        } else if tc == 1.0 {
            &[1]
        } else {
            &[0, 1]
        };
        for &dr in rows {
            for &dc in cols {
                match self.code[(r0 + dr) * self.cols + c0 + dc] {
                    0 => {}
                    c => return Err(refusal(c)),
                }
            }
        }
        Ok(())
    }

    /// The ground at a point, or why it is not valid.
    #[inline]
    fn ground(&self, x: f64, y: f64) -> Result<Ground, Reject> {
        let (Some((r0, tr)), Some((c0, tc))) = (
            Self::axis((y - self.y0) / self.s, self.rows),
            Self::axis((x - self.x0) / self.s, self.cols),
        ) else {
            return Err(Reject::Outside);
        };
        let z = self.terrain.grid.heights();
        let layers = &self.terrain.layers;
        let mut h = 0.0;
        let mut n = [0.0; 3];
        for (dr, wr) in [(0, 1.0 - tr), (1, tr)] {
            if wr == 0.0 {
                continue;
            }
            for (dc, wc) in [(0, 1.0 - tc), (1, tc)] {
                if wc == 0.0 {
                    continue;
                }
                let i = (r0 + dr) * self.cols + c0 + dc;
                match self.code[i] {
                    0 => {}
                    c => return Err(refusal(c)),
                }
                let w = wr * wc;
                h += w * z[i];
                let m = layers.normal(i);
                n[0] += w * m[0];
                n[1] += w * m[1];
                n[2] += w * m[2];
            }
        }
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        Ok(Ground {
            z: h,
            n: [n[0] / len, n[1] / len, n[2] / len],
        })
    }

    /// Height at a valid point (bilinear), or `None` where the point is not valid.
    pub fn height(&self, p: [f64; 2]) -> Option<f64> {
        self.ground(p[0], p[1]).ok().map(|g| g.z)
    }

    /// Validates a polyline edge and integrates its cost (see the module docs).
    pub fn trace(&self, pts: &[[f64; 2]]) -> Result<Trace, Reject> {
        // One loop each, so that a job without zone costs tests for none per sample.
        if self.zones.is_some() {
            self.trace_as::<true>(pts)
        } else {
            self.trace_as::<false>(pts)
        }
    }

    fn trace_as<const ZONES: bool>(&self, pts: &[[f64; 2]]) -> Result<Trace, Reject> {
        let mut samples = self.scratch.borrow_mut();
        samples.clear();
        let first = pts.first().ok_or(Reject::Outside)?;
        let mut prev = self.ground(first[0], first[1])?;
        let mut prev_xy = *first;
        let mut along = 0.0;
        samples.push((0.0, prev.z));
        let mut cost = 0.0;
        let s2 = self.s * self.s;
        for w in pts.windows(2) {
            let (a, b) = (w[0], w[1]);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let len = (dx * dx + dy * dy).sqrt();
            if len == 0.0 {
                continue;
            }
            // Both ends must be on the grid before any sampling (long steers).
            if !self.inside(b) {
                return Err(Reject::Outside);
            }
            self.cells_ok(a, b)?;
            let n = (len / self.spacing).ceil().max(1.0) as usize;
            for i in 1..=n {
                let t = i as f64 / n as f64;
                let xy = if i == n {
                    b
                } else {
                    [a[0] + dx * t, a[1] + dy * t]
                };
                let g = self.ground(xy[0], xy[1])?;
                let (ex, ey) = (xy[0] - prev_xy[0], xy[1] - prev_xy[1]);
                let l2 = ex * ex + ey * ey;
                if l2 > 0.0 {
                    let dz = g.z - prev.z;
                    let d = [g.n[0] - prev.n[0], g.n[1] - prev.n[1], g.n[2] - prev.n[2]];
                    let one_minus_dot = 0.5 * (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
                    let l3 = (l2 + dz * dz).sqrt();
                    let piece = l3 * (1.0 + self.k * (s2 / l2) * one_minus_dot);
                    cost += match self.zones {
                        Some(o) if ZONES => {
                            let j = self
                                .nearest(0.5 * (prev_xy[0] + xy[0]), 0.5 * (prev_xy[1] + xy[1]));
                            piece * o.factor(j) + o.extra(j) * l3
                        }
                        _ => piece,
                    };
                    along += l2.sqrt();
                }
                samples.push((along, g.z));
                prev = g;
                prev_xy = xy;
            }
        }
        if let Some((w, lim)) = self.height_step
            && !rise_ok(&samples, w, lim)
        {
            return Err(Reject::HeightStep);
        }
        if let Some((w, lim)) = self.max_step
            && !rise_ok(&samples, w, lim)
        {
            return Err(Reject::MaxStep);
        }
        Ok(Trace {
            cost,
            length_2d: along,
        })
    }

    /// Index of the cell nearest to a point on the grid, halves rounded up.
    #[inline]
    fn nearest(&self, x: f64, y: f64) -> usize {
        // On the grid the fractions are >= -SNAP, and a cast saturates at 0.
        let r = (((y - self.y0) / self.s + 0.5) as usize).min(self.rows - 1);
        let c = (((x - self.x0) / self.s + 0.5) as usize).min(self.cols - 1);
        r * self.cols + c
    }

    /// Exact cell check of a chord: between consecutive grid-line crossings the chord
    /// stays inside one square between four cell centres (or on one line), so the
    /// cells carrying weight are the same along that piece; its midpoint stands for it.
    fn cells_ok(&self, a: [f64; 2], b: [f64; 2]) -> Result<(), Reject> {
        let (u0, v0) = ((a[0] - self.x0) / self.s, (a[1] - self.y0) / self.s);
        let (u1, v1) = ((b[0] - self.x0) / self.s, (b[1] - self.y0) / self.s);
        let crossings = |p: f64, q: f64| {
            let (lo, hi) = (p.min(q), p.max(q));
            let first = lo.floor() + 1.0;
            let d = q - p;
            let mut t = Vec::new();
            let mut k = first;
            while k < hi {
                t.push((k - p) / d);
                k += 1.0;
            }
            if d < 0.0 {
                t.reverse();
            }
            t
        };
        let (tu, tv) = (crossings(u0, u1), crossings(v0, v1));
        let (mut i, mut j) = (0, 0);
        let mut prev = 0.0;
        loop {
            let next = match (tu.get(i), tv.get(j)) {
                (Some(&x), Some(&y)) if x <= y => {
                    i += 1;
                    x
                }
                (_, Some(&y)) => {
                    j += 1;
                    y
                }
                (Some(&x), None) => {
                    i += 1;
                    x
                }
                (None, None) => 1.0,
            };
            if next > prev {
                let m = 0.5 * (prev + next);
                self.cells_clear(a[0] + m * (b[0] - a[0]), a[1] + m * (b[1] - a[1]))?;
            }
            if next >= 1.0 {
                return Ok(());
            }
            prev = next;
        }
    }

    /// Traces a straight edge. The endpoints are put in a canonical order first, so
    /// `segment(a, b)` and `segment(b, a)` are the same computation bit for bit: RRT*
    /// reuses one trace for choose-parent and rewiring, and a re-check agrees with it.
    pub fn segment(&self, a: [f64; 2], b: [f64; 2]) -> Result<Trace, Reject> {
        if (a[0], a[1]) <= (b[0], b[1]) {
            self.trace(&[a, b])
        } else {
            self.trace(&[b, a])
        }
    }
}

/// The refusal of a cell's code (other than 0, traversable).
#[inline]
fn refusal(code: u8) -> Reject {
    match code {
        1 => Reject::Missing,
        3 => Reject::Zone,
        _ => Reject::Slope,
    }
}

/// Whether every sample and the farthest sample at most `window` further along differ in
/// height by at most `limit` (for an edge shorter than the window: its endpoints).
fn rise_ok(samples: &[(f64, f64)], window: f64, limit: f64) -> bool {
    let mut j = 0;
    let tol = 1e-9 * window.max(1.0);
    for i in 0..samples.len() {
        j = j.max(i);
        while j + 1 < samples.len() && samples[j + 1].0 - samples[i].0 <= window + tol {
            j += 1;
        }
        if (samples[j].1 - samples[i].1).abs() > limit {
            return false;
        }
    }
    true
}

/// Whether turning from direction `u` to direction `v` stays within the limit whose
/// cosine is `cos_max` (zero-length directions always pass).
#[inline]
pub fn turn_ok(u: [f64; 2], v: [f64; 2], cos_max: f64) -> bool {
    let nu = (u[0] * u[0] + u[1] * u[1]).sqrt();
    let nv = (v[0] * v[0] + v[1] * v[1]).sqrt();
    if nu == 0.0 || nv == 0.0 {
        return true;
    }
    (u[0] * v[0] + u[1] * v[1]) / (nu * nv) >= cos_max - 1e-12
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::Grid;

    fn limits() -> Limits {
        Limits {
            max_slope_deg: 30.0,
            normal_weight: 1.0,
            height_step: None,
            max_step_m: None,
        }
    }

    #[test]
    fn plane_edge_costs_its_3d_length() {
        let t = Terrain::new(Grid::from_fn(10, 10, 0.5, [0.0, 0.0], |x, _| 0.5 * x).unwrap());
        let f = Field::new(&t, limits());
        let tr = f.segment([0.3, 0.2], [3.9, 4.1]).unwrap();
        let (dx, dy) = (3.6f64, 3.9f64);
        let d = (dx * dx + dy * dy).sqrt();
        assert!((tr.length_2d - d).abs() < 1e-12);
        assert!((tr.cost - (d * d + (0.5 * dx).powi(2)).sqrt()).abs() < 1e-9);
    }

    #[test]
    fn normal_term_matches_a_grid_move_and_does_not_depend_on_spacing() {
        // A parabolic trough: A*'s straight move between two cell centres pays
        // k (1 - n_a . n_b); the integrated edge should pay about the same.
        let t = Terrain::new(
            Grid::from_fn(5, 40, 0.5, [0.0, 0.0], |x, _| 0.05 * (x - 10.0).powi(2)).unwrap(),
        );
        // A large k makes the normal term a fifth of the cost, so the check bites.
        let f = Field::new(
            &t,
            Limits {
                normal_weight: 50.0,
                ..limits()
            },
        );
        let mut astar = 0.0;
        for c in 10..20 {
            let (a, b) = (t.layers.normal(2 * 40 + c), t.layers.normal(2 * 40 + c + 1));
            let dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
            let z = t.grid.heights();
            let dz = z[2 * 40 + c + 1] - z[2 * 40 + c];
            astar += (0.25 + dz * dz).sqrt() * (1.0 + 50.0 * (1.0 - dot));
        }
        let tr = f.segment([5.0, 1.0], [10.0, 1.0]).unwrap();
        assert!(
            (tr.cost / astar - 1.0).abs() < 1e-3,
            "{} vs {astar}",
            tr.cost
        );
        // Split into many chords: the same edge, the same cost to rounding.
        let pts: Vec<[f64; 2]> = (0..=37)
            .map(|i| [5.0 + 5.0 * i as f64 / 37.0, 1.0])
            .collect();
        let tr2 = f.trace(&pts).unwrap();
        assert!((tr2.cost / tr.cost - 1.0).abs() < 2e-3);
    }

    #[test]
    fn rejects_by_the_right_limit() {
        let nan = f64::NAN;
        let mut z = vec![0.0; 100];
        z[55] = nan;
        let t = Terrain::new(Grid::new(10, 10, 1.0, [0.0, 0.0], z).unwrap());
        let f = Field::new(&t, limits());
        assert_eq!(f.segment([0.0, 5.0], [9.0, 5.0]), Err(Reject::Missing));
        assert_eq!(f.segment([0.0, 5.0], [10.5, 5.0]), Err(Reject::Outside));
        // Along row 3 the missing cell carries no weight: valid.
        assert!(f.segment([0.0, 3.0], [9.0, 3.0]).is_ok());
        // Row 4.5 blends rows 4 and 5 near column 5: invalid.
        assert_eq!(f.segment([0.0, 4.5], [9.0, 4.5]), Err(Reject::Missing));
        let t = Terrain::new(Grid::from_fn(10, 10, 1.0, [0.0, 0.0], |x, _| 0.9 * x).unwrap());
        let f = Field::new(&t, limits());
        assert_eq!(f.segment([0.0, 1.0], [0.0, 5.0]), Err(Reject::Slope));
        let mut l = limits();
        l.max_slope_deg = 45.0;
        l.height_step = Some((1.0, 0.5));
        let f = Field::new(&t, l);
        assert_eq!(f.segment([1.0, 1.0], [2.0, 1.0]), Err(Reject::HeightStep));
        assert!(f.segment([1.0, 1.0], [1.0, 5.0]).is_ok());
        l.height_step = None;
        l.max_step_m = Some(0.8);
        let f = Field::new(&t, l);
        assert_eq!(f.segment([1.0, 1.0], [5.0, 1.0]), Err(Reject::MaxStep));
    }

    #[test]
    fn cell_check_is_exact_where_sampling_would_miss() {
        // One steep cell; an edge clipping the corner of its support square for far
        // less than a sample spacing must still be refused.
        let mut z = vec![0.0; 100];
        z[5 * 10 + 5] = f64::NAN;
        let t = Terrain::new(Grid::new(10, 10, 1.0, [0.0, 0.0], z).unwrap());
        let f = Field::new(&t, limits());
        // The missing cell weighs on the open square (4, 6) x (4, 6). The line
        // x + y = 8.03 cuts its corner for 0.04 m, between two samples.
        assert_eq!(f.segment([3.0, 5.03], [5.0, 3.03]), Err(Reject::Missing));
        assert!(f.segment([3.0, 4.99], [4.99, 3.0]).is_ok());
        // Along the grid line x = 4 the cell carries no weight.
        assert!(f.segment([4.0, 0.0], [4.0, 9.0]).is_ok());
    }

    #[test]
    fn turn_limit() {
        let c = 40f64.to_radians().cos();
        assert!(turn_ok([1.0, 0.0], [1.0, 0.8], c));
        assert!(!turn_ok([1.0, 0.0], [1.0, 0.9], c));
        assert!(turn_ok([0.0, 0.0], [-1.0, 0.0], c));
    }
}
