//! Any-angle smoothing of grid paths: line-of-sight shortcuts, each re-validated at
//! sub-cell resolution, and kept only where they do not raise the cost.
//!
//! A shortcut leaves the grid graph, so its cost is measured by integrating
//! `reference-v1` along it: the segment is sampled every `s / 4`; heights are
//! bilinear, normals blended as [`trajectory::normal_at`]; each piece costs
//! `sqrt(d^2 + dz^2) * (1 + k (1 - n_a . n_b))`. The grid path is measured the same
//! way, so the comparison is like for like. Validity of a segment: every cell it
//! touches is traversable (which also forbids corner cutting), and every window of
//! one cell length along it changes height by at most `max_step_m`.

use super::cost::{CellVerdict, cell_verdict};
use super::trajectory;
use crate::terrain::Terrain;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// What any-angle smoothing of a grid path did. (Named apart from the sampling
/// planners' `SmoothingReport`, which has other fields.)
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(as = AnyAngleSmoothingReport)]
pub struct SmoothingReport {
    /// Whether the returned path is the smoothed one.
    pub applied: bool,
    /// Vertices of the grid path, before smoothing.
    pub vertices_before: usize,
    /// Vertices of the smoothed path.
    pub vertices_after: usize,
    /// `reference-v1` cost integrated along the grid path.
    pub cost_before: f64,
    /// `reference-v1` cost integrated along the smoothed path.
    pub cost_after: f64,
    /// Every segment of the returned path was re-checked and passes every constraint.
    pub valid: bool,
    /// Why smoothing was not applied, when it was not.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
}

/// Limits a continuous segment must respect.
pub struct SegmentRules<'a> {
    pub terrain: &'a Terrain,
    pub max_slope_deg: f64,
    pub max_step_m: Option<f64>,
    pub k: f64,
}

/// Bilinear height at a point; `None` if any of the surrounding cells is missing.
pub fn height_at(terrain: &Terrain, x: f64, y: f64) -> Option<f64> {
    let g = &terrain.grid;
    let (fr, fc) = g.fractional_cell(x, y);
    if fr < 0.0 || fc < 0.0 || fr > (g.rows() - 1) as f64 || fc > (g.cols() - 1) as f64 {
        return None;
    }
    let (r0, c0) = (fr.floor() as usize, fc.floor() as usize);
    let (r1, c1) = ((r0 + 1).min(g.rows() - 1), (c0 + 1).min(g.cols() - 1));
    let (tr, tc) = (fr - r0 as f64, fc - c0 as f64);
    let z = |r: usize, c: usize| g.height(r, c);
    let (a, b, c, d) = (z(r0, c0)?, z(r0, c1)?, z(r1, c0)?, z(r1, c1)?);
    Some((a * (1.0 - tc) + b * tc) * (1.0 - tr) + (c * (1.0 - tc) + d * tc) * tr)
}

impl SegmentRules<'_> {
    fn cell_ok(&self, r: usize, c: usize) -> bool {
        let g = &self.terrain.grid;
        cell_verdict(self.terrain, self.max_slope_deg, g.index(r, c)) == CellVerdict::Ok
    }

    /// Every cell the segment a-b passes through (in fractional cell coordinates),
    /// traversed exactly, corners included.
    fn cells_ok(&self, a: (f64, f64), b: (f64, f64)) -> bool {
        let g = &self.terrain.grid;
        // Cell (r, c) covers [r - 0.5, r + 0.5] x [c - 0.5, c + 0.5].
        let (mut r, mut c) = ((a.0 + 0.5).floor() as isize, (a.1 + 0.5).floor() as isize);
        let (er, ec) = ((b.0 + 0.5).floor() as isize, (b.1 + 0.5).floor() as isize);
        let (dr, dc) = (b.0 - a.0, b.1 - a.1);
        let (sr, sc) = (dr.signum() as isize, dc.signum() as isize);
        let next_boundary = |p: f64, step: isize, cell: isize| -> f64 {
            if step > 0 {
                cell as f64 + 0.5 - p
            } else {
                p - (cell as f64 - 0.5)
            }
        };
        let mut tr = if dr != 0.0 {
            next_boundary(a.0, sr, r) / dr.abs()
        } else {
            f64::INFINITY
        };
        let mut tc = if dc != 0.0 {
            next_boundary(a.1, sc, c) / dc.abs()
        } else {
            f64::INFINITY
        };
        let (tdr, tdc) = (1.0 / dr.abs(), 1.0 / dc.abs());
        let inside = |r: isize, c: isize| {
            r >= 0 && c >= 0 && (r as usize) < g.rows() && (c as usize) < g.cols()
        };
        for _ in 0..(g.rows() + g.cols()) * 2 + 4 {
            if !inside(r, c) || !self.cell_ok(r as usize, c as usize) {
                return false;
            }
            if r == er && c == ec {
                return true;
            }
            if (tr - tc).abs() < 1e-12 {
                // Through a corner: both side cells are touched too.
                if !inside(r + sr, c) || !self.cell_ok((r + sr) as usize, c as usize) {
                    return false;
                }
                if !inside(r, c + sc) || !self.cell_ok(r as usize, (c + sc) as usize) {
                    return false;
                }
                r += sr;
                c += sc;
                tr += tdr;
                tc += tdc;
            } else if tr < tc {
                r += sr;
                tr += tdr;
            } else {
                c += sc;
                tc += tdc;
            }
        }
        false
    }

    /// Integrated cost of the segment p-q (metres, world coordinates), or `None`
    /// when it breaks a constraint.
    pub fn segment(&self, p: [f64; 2], q: [f64; 2]) -> Option<f64> {
        let g = &self.terrain.grid;
        let s = g.cell_size();
        if !self.cells_ok(g.fractional_cell(p[0], p[1]), g.fractional_cell(q[0], q[1])) {
            return None;
        }
        let len = ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2)).sqrt();
        let n = ((len / (s / 4.0)).ceil() as usize).max(1);
        let mut prev: Option<(f64, [f64; 3])> = None;
        let mut zs = Vec::with_capacity(n + 1);
        let mut cost = 0.0;
        for i in 0..=n {
            let t = i as f64 / n as f64;
            let (x, y) = (p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1]));
            let z = height_at(self.terrain, x, y)?;
            let nm = trajectory::normal_at(self.terrain, x, y)?;
            if let Some((pz, pn)) = prev {
                let d = len / n as f64;
                let dz = z - pz;
                let dot = pn[0] * nm[0] + pn[1] * nm[1] + pn[2] * nm[2];
                cost += (d * d + dz * dz).sqrt() * (1.0 + self.k * (1.0 - dot));
            }
            zs.push(z);
            prev = Some((z, nm));
        }
        if let Some(max_step) = self.max_step_m {
            // Windows of one cell length: 4 samples at s/4 (or the whole segment if shorter).
            let w = ((s / (len / n as f64)).round() as usize).clamp(1, n);
            for i in 0..=(n - w) {
                if (zs[i + w] - zs[i]).abs() > max_step + 1e-12 {
                    return None;
                }
            }
        }
        Some(cost)
    }
}

/// Smooths a vertex path (world x, y, z per vertex). Returns the new vertices and
/// the report; the original path is returned when no shortcut helps.
pub fn smooth(rules: &SegmentRules, points: &[[f64; 3]]) -> (Vec<[f64; 3]>, SmoothingReport) {
    let xy = |i: usize| [points[i][0], points[i][1]];
    // Cost of each grid move with the same integrator, and prefix sums.
    let mut prefix = vec![0.0; points.len()];
    let mut original_ok = true;
    for i in 1..points.len() {
        let c = rules.segment(xy(i - 1), xy(i));
        original_ok &= c.is_some();
        prefix[i] = prefix[i - 1] + c.unwrap_or(f64::INFINITY);
    }
    let before = prefix[points.len() - 1];
    if !original_ok || points.len() < 3 {
        let reason = if original_ok {
            "the path has fewer than three vertices".to_string()
        } else {
            "the grid path itself fails the continuous re-check (a move crosses a cell boundary onto a missing neighbour or a steep sub-cell step), so it is returned unsmoothed".to_string()
        };
        return (
            points.to_vec(),
            SmoothingReport {
                applied: false,
                vertices_before: points.len(),
                vertices_after: points.len(),
                cost_before: before,
                cost_after: before,
                valid: original_ok,
                reason: Some(reason),
            },
        );
    }
    let mut out = vec![points[0]];
    let mut total = 0.0;
    let mut i = 0;
    while i < points.len() - 1 {
        // Extend the shortcut while it stays valid and no dearer than the grid moves.
        let mut best = (i + 1, prefix[i + 1] - prefix[i]);
        for j in (i + 2)..points.len() {
            match rules.segment(xy(i), xy(j)) {
                Some(c) if c <= prefix[j] - prefix[i] => best = (j, c),
                _ => break,
            }
        }
        total += best.1;
        out.push(points[best.0]);
        i = best.0;
    }
    let valid = out.windows(2).all(|w| {
        rules
            .segment([w[0][0], w[0][1]], [w[1][0], w[1][1]])
            .is_some()
    });
    let applied = valid && total <= before;
    let report = SmoothingReport {
        applied,
        vertices_before: points.len(),
        vertices_after: if applied { out.len() } else { points.len() },
        cost_before: before,
        cost_after: if applied { total } else { before },
        valid: true,
        reason: (!applied).then(|| "no shortcut kept the path valid and no dearer".to_string()),
    };
    if applied {
        (out, report)
    } else {
        (points.to_vec(), report)
    }
}
