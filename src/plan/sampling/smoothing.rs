//! The thesis's smoothing: drop redundant nodes (shortcuts), then bound the curvature
//! (round corners to `min_turning_radius_m`), re-validating everything.
//!
//! Guarantees, each enforced rather than hoped for:
//! - every edge of the result is valid (the final path is traced chord by chord, and
//!   the raw path is returned if anything fails);
//! - the cost never increases (a shortcut is taken only when it costs no more than the
//!   edges it replaces, a fillet only when it costs no more than the corner; the raw
//!   path is returned if the total is higher);
//! - turns stay within `max_turn_deg` (a shortcut must keep the turns at both ends);
//! - `theta-rrt` keeps its curvature bound: if any corner could not be rounded, its
//!   raw (bounded-curvature) path is returned.
//!
//! Shortcuts are greedy and deterministic: from each kept vertex, the farthest later
//! vertex that can be joined directly.

use super::run::{Found, Piece, dist, sub};
use super::setup::SamplingParams;
use super::stats::SmoothingReport;
use super::validity::{Field, turn_ok};
use crate::plan::request::Algorithm;

/// Most shortcut passes (each pass is greedy from the start).
const PASSES: usize = 3;
/// Largest angle one chord of a fillet arc turns, degrees.
const ARC_CHORD_DEG: f64 = 5.0;
/// Turns below this (radians) are straight for the curvature bound.
const STRAIGHT: f64 = 1e-9;

/// The returned path and what smoothing did.
pub struct Smoothed {
    pub vertices: Vec<[f64; 2]>,
    /// Sum of the chords' costs (each chord traced as one straight edge).
    pub cost: f64,
    /// The same for the raw path.
    pub raw_cost: f64,
    pub report: SmoothingReport,
}

/// Cost of a vertex polyline, each chord traced as a straight edge; `None` if any
/// chord is invalid.
pub fn polyline_cost(field: &Field, vertices: &[[f64; 2]]) -> Option<f64> {
    let mut c = 0.0;
    for w in vertices.windows(2) {
        if w[0] != w[1] {
            c += field.segment(w[0], w[1]).ok()?.cost;
        }
    }
    Some(c)
}

/// Largest turn between consecutive chords, degrees.
pub fn max_turn_deg(vertices: &[[f64; 2]]) -> f64 {
    let mut m: f64 = 0.0;
    let chords: Vec<[f64; 2]> = vertices
        .windows(2)
        .map(|w| sub(w[1], w[0]))
        .filter(|d| d[0] != 0.0 || d[1] != 0.0)
        .collect();
    for w in chords.windows(2) {
        m = m.max(angle(w[0], w[1]).to_degrees());
    }
    m
}

/// Unsigned angle between two directions, radians.
fn angle(u: [f64; 2], v: [f64; 2]) -> f64 {
    let cross = u[0] * v[1] - u[1] * v[0];
    let dot = u[0] * v[0] + u[1] * v[1];
    cross.atan2(dot).abs()
}

fn flatten(pieces: &[Piece]) -> Vec<[f64; 2]> {
    let mut v = vec![pieces[0].pts[0]];
    for p in pieces {
        v.extend_from_slice(&p.pts[1..]);
    }
    v
}

pub fn smooth(field: &Field, found: &Found, params: &SamplingParams) -> Smoothed {
    let raw_vertices = if found.pieces.is_empty() {
        found.vertices.clone()
    } else {
        flatten(&found.pieces)
    };
    let raw_cost = polyline_cost(field, &raw_vertices).unwrap_or(f64::NAN);
    let raw = |report: SmoothingReport| Smoothed {
        report: SmoothingReport {
            max_turn_deg: max_turn_deg(&raw_vertices),
            ..report
        },
        vertices: raw_vertices.clone(),
        cost: raw_cost,
        raw_cost,
    };
    if !params.smooth || found.pieces.len() < 2 {
        return raw(SmoothingReport::default());
    }
    let cos_turn = params.cos_max_turn();
    let mut pieces = found.pieces.clone();
    let mut costs: Vec<f64> = Vec::with_capacity(pieces.len());
    for p in &pieces {
        match field.trace(&p.pts) {
            Ok(t) => costs.push(t.cost),
            Err(_) => return raw(SmoothingReport::default()),
        }
    }
    let mut report = SmoothingReport::default();
    for _ in 0..PASSES {
        let (next, next_costs, taken) = shortcut_pass(field, &pieces, &costs, cos_turn);
        report.shortcuts += taken;
        pieces = next;
        costs = next_costs;
        if taken == 0 {
            break;
        }
    }
    let vertices = match params.min_turning_radius {
        Some(r) => round_corners(field, &pieces, r, &mut report),
        None => flatten(&pieces),
    };
    let keeps_bound = report.unrounded_corners == 0 || params.algorithm != Algorithm::ThetaRrt;
    match polyline_cost(field, &vertices) {
        Some(cost) if keeps_bound && cost <= raw_cost => Smoothed {
            report: SmoothingReport {
                applied: true,
                max_turn_deg: max_turn_deg(&vertices),
                ..report
            },
            vertices,
            cost,
            raw_cost,
        },
        _ => raw(SmoothingReport::default()),
    }
}

/// One greedy pass: from each kept vertex, the farthest vertex reachable by one valid
/// straight edge that costs no more and keeps both end turns within the limit.
fn shortcut_pass(
    field: &Field,
    pieces: &[Piece],
    costs: &[f64],
    cos_turn: f64,
) -> (Vec<Piece>, Vec<f64>, u32) {
    let n = pieces.len();
    let mut prefix = vec![0.0; n + 1];
    for k in 0..n {
        prefix[k + 1] = prefix[k] + costs[k];
    }
    let start_of = |k: usize| pieces[k].pts[0];
    let vertex = |k: usize| {
        if k == n {
            *pieces[n - 1].pts.last().unwrap()
        } else {
            start_of(k)
        }
    };
    let (mut out, mut out_costs) = (Vec::new(), Vec::new());
    let mut taken = 0;
    let mut incoming: Option<[f64; 2]> = None;
    let mut i = 0;
    while i < n {
        let mut took = false;
        for j in (i + 2..=n).rev() {
            let (a, b) = (vertex(i), vertex(j));
            let dir = sub(b, a);
            if dir == [0.0, 0.0]
                || incoming.is_some_and(|u| !turn_ok(u, dir, cos_turn))
                || (j < n && !turn_ok(dir, pieces[j].start_dir, cos_turn))
            {
                continue;
            }
            let Ok(e) = field.segment(a, b) else { continue };
            if e.cost > prefix[j] - prefix[i] {
                continue;
            }
            out.push(Piece::straight(a, b));
            out_costs.push(e.cost);
            incoming = Some(dir);
            i = j;
            taken += 1;
            took = true;
            break;
        }
        if !took {
            out.push(pieces[i].clone());
            out_costs.push(costs[i]);
            incoming = Some(pieces[i].end_dir);
            i += 1;
        }
    }
    (out, out_costs, taken)
}

/// Rounds each corner between two straight pieces with an arc of radius `r` where it
/// fits in half of each piece, is valid and costs no more than the corner.
fn round_corners(
    field: &Field,
    pieces: &[Piece],
    r: f64,
    report: &mut SmoothingReport,
) -> Vec<[f64; 2]> {
    let n = pieces.len();
    // fillet[k]: the arc (tangent point to tangent point) replacing the corner at the
    // start of piece k.
    let mut fillet: Vec<Option<Vec<[f64; 2]>>> = vec![None; n];
    for k in 1..n {
        let (pin, pout) = (&pieces[k - 1], &pieces[k]);
        let phi = angle(pin.end_dir, pout.start_dir);
        let (p0, p1, p2) = (
            pin.pts[pin.pts.len() - 2],
            pin.pts[pin.pts.len() - 1],
            pout.pts[1],
        );
        // Straight, or already as gentle as the bound (an arc's own chords).
        if phi < STRAIGHT || circumradius(p0, p1, p2) >= r * (1.0 - 1e-9) {
            continue;
        }
        if !(pin.is_straight() && pout.is_straight()) {
            report.unrounded_corners += 1;
            continue;
        }
        let (a, b, c) = (pin.pts[0], pin.pts[1], pout.pts[1]);
        let (lin, lout) = (dist(a, b), dist(b, c));
        let t = r * (phi / 2.0).tan();
        if !(t <= 0.5 * lin && t <= 0.5 * lout) {
            report.unrounded_corners += 1;
            continue;
        }
        let arc = arc_points(a, b, c, r, phi, t);
        let m_in = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
        let m_out = [(b[0] + c[0]) / 2.0, (b[1] + c[1]) / 2.0];
        let mut with = vec![m_in];
        with.extend_from_slice(&arc);
        with.push(m_out);
        let old = polyline_cost(field, &[m_in, b, m_out]);
        let new = polyline_cost(field, &with);
        match (old, new) {
            (Some(o), Some(nw)) if nw <= o => {
                fillet[k] = Some(arc);
                report.fillets += 1;
            }
            _ => report.unrounded_corners += 1,
        }
    }
    let mut v = vec![pieces[0].pts[0]];
    for k in 0..n {
        if let Some(arc) = &fillet[k] {
            // The corner vertex (last pushed) is replaced by the arc.
            v.pop();
            v.extend_from_slice(arc);
        }
        v.extend_from_slice(&pieces[k].pts[1..]);
    }
    v
}

/// Radius of the circle through three points (infinite when they are collinear).
pub fn circumradius(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    let (ab, bc, ca) = (dist(a, b), dist(b, c), dist(c, a));
    let cross = ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])).abs();
    if cross == 0.0 {
        f64::INFINITY
    } else {
        ab * bc * ca / (2.0 * cross)
    }
}

/// The fillet of radius `r` at corner `b` (from `a`, to `c`), turning `phi` with
/// tangent length `t`: points from the first tangent point to the second.
fn arc_points(a: [f64; 2], b: [f64; 2], c: [f64; 2], r: f64, phi: f64, t: f64) -> Vec<[f64; 2]> {
    let unit = |d: [f64; 2]| {
        let l = (d[0] * d[0] + d[1] * d[1]).sqrt();
        [d[0] / l, d[1] / l]
    };
    let (u, w) = (unit(sub(b, a)), unit(sub(c, b)));
    let t1 = [b[0] - t * u[0], b[1] - t * u[1]];
    let t2 = [b[0] + t * w[0], b[1] + t * w[1]];
    let left = u[0] * w[1] - u[1] * w[0] > 0.0;
    let normal = if left { [-u[1], u[0]] } else { [u[1], -u[0]] };
    let centre = [t1[0] + r * normal[0], t1[1] + r * normal[1]];
    let a0 = (t1[1] - centre[1]).atan2(t1[0] - centre[0]);
    let sign = if left { 1.0 } else { -1.0 };
    let m = (phi.to_degrees() / ARC_CHORD_DEG).ceil().max(1.0) as usize;
    let mut pts = vec![t1];
    for i in 1..m {
        let th = a0 + sign * phi * i as f64 / m as f64;
        pts.push([centre[0] + r * th.cos(), centre[1] + r * th.sin()]);
    }
    pts.push(t2);
    pts
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fillet_is_tangent_and_on_the_circle() {
        let (a, b, c) = ([0.0, 0.0], [10.0, 0.0], [10.0, 10.0]);
        let phi = std::f64::consts::FRAC_PI_2;
        let pts = arc_points(a, b, c, 2.0, phi, 2.0);
        assert_eq!(pts.first().copied(), Some([8.0, 0.0]));
        let last = *pts.last().unwrap();
        assert!((last[0] - 10.0).abs() < 1e-12 && (last[1] - 2.0).abs() < 1e-12);
        for p in &pts {
            let d = ((p[0] - 8.0).powi(2) + (p[1] - 2.0).powi(2)).sqrt();
            assert!((d - 2.0).abs() < 1e-12);
        }
        assert!(max_turn_deg(&pts) <= ARC_CHORD_DEG + 1e-9);
    }
}
