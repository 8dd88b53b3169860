//! Dubins curves: the shortest forward-only paths of bounded curvature between two
//! poses (Dubins 1957), as the six words LSL, RSR, LSR, RSL, LRL, RLR.
//!
//! Derived from the circle geometry in the start's frame with radius 1: the left
//! circle at the start is centred at (0, 1); the goal (x, y, phi) has its left circle
//! at (x - sin phi, y + cos phi) and its right one at (x + sin phi, y - cos phi).
//! Right-handed words are the left-handed ones solved in the mirror image.

use super::curve::{Curve, Steer, local, polar, wrap_2pi};
use std::f64::consts::{FRAC_PI_2, PI};

use Steer::{Left as L, Right as R, Straight as S};

/// The goal in the start's frame (radius 1) with the sine and cosine of its heading.
#[derive(Clone, Copy)]
struct Rel {
    x: f64,
    y: f64,
    phi: f64,
    sin: f64,
    cos: f64,
}

impl Rel {
    fn mirrored(self) -> Self {
        Self {
            y: -self.y,
            phi: -self.phi,
            sin: -self.sin,
            ..self
        }
    }
}

/// Left arc, tangent line, left arc: the outer tangent between the two left circles.
fn lsl(g: Rel) -> Option<[f64; 3]> {
    let Rel { x, y, phi, .. } = g;
    let (u, t) = polar(x - g.sin, y - 1.0 + g.cos);
    let t = wrap_2pi(t);
    Some([t, u, wrap_2pi(phi - t)])
}

/// Left arc, line, right arc: the inner tangent, which needs the circles apart.
fn lsr(g: Rel) -> Option<[f64; 3]> {
    let Rel { x, y, phi, .. } = g;
    let (d, a) = polar(x + g.sin, y - 1.0 - g.cos);
    if d < 2.0 {
        return None;
    }
    let u = (d * d - 4.0).sqrt();
    let t = wrap_2pi(a + 2.0f64.atan2(u));
    Some([t, u, wrap_2pi(t - phi)])
}

/// Left, right, left: a third circle tangent to both left circles, which must be at
/// most 4 radii apart; both placements of the middle circle are returned.
fn lrl(g: Rel) -> [Option<[f64; 3]>; 2] {
    let Rel { x, y, phi, .. } = g;
    let (c3x, c3y) = (x - g.sin, y + g.cos);
    let (d, a) = polar(c3x, c3y - 1.0);
    if !(1e-12..=4.0).contains(&d) {
        return [None, None];
    }
    let beta = (d / 4.0).acos();
    [a + beta, a - beta].map(|psi| {
        let (c2x, c2y) = (2.0 * psi.cos(), 1.0 + 2.0 * psi.sin());
        let omega = (c3y - c2y).atan2(c3x - c2x);
        Some([
            wrap_2pi(psi + FRAC_PI_2),
            wrap_2pi(psi + PI - omega),
            wrap_2pi(phi - FRAC_PI_2 - omega - PI),
        ])
    })
}

/// Every Dubins word that joins the poses (for tests and the choice of the best).
pub fn candidates(from: [f64; 3], to: [f64; 3], r: f64) -> Vec<Curve> {
    let mut out = Vec::new();
    each(from, to, r, |c| out.push(c));
    out
}

fn each(from: [f64; 3], to: [f64; 3], r: f64, mut f: impl FnMut(Curve)) {
    let (x, y, phi) = local(from, to, r);
    let (sin, cos) = phi.sin_cos();
    let base = Rel {
        x,
        y,
        phi,
        sin,
        cos,
    };
    for mirror in [false, true] {
        let g = if mirror { base.mirrored() } else { base };
        let put = |c: Curve| if mirror { c.mirrored() } else { c };
        if let Some(l) = lsl(g) {
            f(put(Curve::new(&[L, S, L], &l)));
        }
        if let Some(l) = lsr(g) {
            f(put(Curve::new(&[L, S, R], &l)));
        }
        for l in lrl(g).into_iter().flatten() {
            f(put(Curve::new(&[L, R, L], &l)));
        }
    }
}

/// The shortest Dubins curve from `from` to `to` with turning radius `r` (metres).
pub fn shortest(from: [f64; 3], to: [f64; 3], r: f64) -> Curve {
    let mut best: Option<Curve> = None;
    each(from, to, r, |c| {
        if best.is_none_or(|b| c.length() < b.length()) {
            best = Some(c);
        }
    });
    // LSL always exists, so there is always a word.
    best.expect("LSL joins any two poses")
}

/// Length in metres of the shortest Dubins curve.
pub fn distance(from: [f64; 3], to: [f64; 3], r: f64) -> f64 {
    shortest(from, to, r).length() * r
}

/// Length in metres of the shortest path of bounded curvature from `from` to the
/// point `to` with any final heading. Such paths are an arc then a line, or two arcs
/// turning opposite ways (Bui, Soueres, Boissonnat & Laumond 1994); both are solved
/// for a left first arc and mirrored for a right one. Driving backwards (`reverse`)
/// is the same problem for the point mirrored across the rover's lateral axis
/// (paths with cusps are not considered: this is a heuristic).
pub fn distance_to_point(from: [f64; 3], to: [f64; 2], r: f64, reverse: bool) -> f64 {
    let (x, y, _) = local(from, [to[0], to[1], 0.0], r);
    let mut best = f64::INFINITY;
    let dirs: &[f64] = if reverse { &[1.0, -1.0] } else { &[1.0] };
    for &dir in dirs {
        for side in [1.0, -1.0] {
            best = best.min(left_first_to_point(dir * x, side * y));
        }
    }
    if best.is_finite() {
        best * r
    } else {
        x.hypot(y) * r
    }
}

/// Shortest word starting with a left arc (radius 1, start at the origin facing +x)
/// that reaches (x, y): L then the tangent line, or L then R.
fn left_first_to_point(x: f64, y: f64) -> f64 {
    // The point relative to the left circle's centre (0, 1).
    let (cx, cy) = (x, y - 1.0);
    let d2 = cx * cx + cy * cy;
    let mut best = f64::INFINITY;
    if d2 >= 1.0 {
        // The line leaves the circle at turn t: (L, -1) rotated by t is P - C.
        let l = (d2 - 1.0).sqrt();
        best = wrap_2pi(cy.atan2(cx) + 1.0f64.atan2(l)) + l;
    }
    // L then R: the right circle passes through P and touches the left one, so its
    // centre is 2 from (0, 1) and 1 from P.
    let d = d2.sqrt();
    if (1.0..=3.0).contains(&d) {
        let a = (3.0 + d2) / (2.0 * d);
        let h = (4.0 - a * a).max(0.0).sqrt();
        let (ux, uy) = (cx / d, cy / d);
        for sgn in [1.0, -1.0] {
            let (c2x, c2y) = (a * ux - sgn * h * uy, 1.0 + a * uy + sgn * h * ux);
            let psi = (c2y - 1.0).atan2(c2x);
            let omega = (y - c2y).atan2(x - c2x);
            let t = wrap_2pi(psi + FRAC_PI_2);
            let u = wrap_2pi(psi + PI - omega);
            best = best.min(t + u);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn close(a: [f64; 3], b: [f64; 3]) -> bool {
        (a[0] - b[0]).abs() < 1e-7
            && (a[1] - b[1]).abs() < 1e-7
            && super::super::curve::wrap_pi(a[2] - b[2]).abs() < 1e-7
    }

    #[test]
    fn every_candidate_reaches_the_goal_forwards() {
        let mut rng = ChaCha8Rng::seed_from_u64(6);
        for _ in 0..2000 {
            let r = rng.gen_range(0.2..3.0);
            let a = [
                rng.gen_range(-5.0..5.0),
                rng.gen_range(-5.0..5.0),
                rng.gen_range(-4.0..4.0),
            ];
            let b = [
                rng.gen_range(-5.0..5.0),
                rng.gen_range(-5.0..5.0),
                rng.gen_range(-4.0..4.0),
            ];
            let cs = candidates(a, b, r);
            assert!(cs.len() >= 2);
            for c in &cs {
                assert!(c.segments().iter().all(|s| s.length >= 0.0), "{c:?}");
                assert!(close(c.end_pose(a, r), b), "{c:?} from {a:?} to {b:?}");
            }
            let d = distance(a, b, r);
            assert!(d + 1e-9 >= (b[0] - a[0]).hypot(b[1] - a[1]));
        }
    }

    #[test]
    fn distance_to_a_point_is_the_best_over_final_headings() {
        let mut rng = ChaCha8Rng::seed_from_u64(61);
        for _ in 0..500 {
            let r = rng.gen_range(0.3..2.0);
            let a = [0.0, 0.0, rng.gen_range(-3.0..3.0)];
            let p = [rng.gen_range(-6.0..6.0), rng.gen_range(-6.0..6.0)];
            let sampled = (0..720)
                .map(|k| distance(a, [p[0], p[1], k as f64 * PI / 360.0], r))
                .fold(f64::INFINITY, f64::min);
            let got = distance_to_point(a, p, r, false);
            assert!(got <= sampled + 1e-9, "{got} > {sampled} for {p:?} r {r}");
            assert!(
                got >= sampled - 0.02 * r,
                "{got} << {sampled} for {p:?} r {r}"
            );
            assert!(distance_to_point(a, p, r, true) <= got + 1e-12);
        }
        // Straight ahead, and straight behind when reversing is allowed.
        assert!((distance_to_point([0.0; 3], [2.0, 0.0], 1.0, false) - 2.0).abs() < 1e-12);
        assert!((distance_to_point([0.0; 3], [-2.0, 0.0], 1.0, true) - 2.0).abs() < 1e-12);
    }

    #[test]
    fn known_lengths() {
        // Straight ahead: just the line.
        assert!((distance([0.0; 3], [3.0, 0.0, 0.0], 1.0) - 3.0).abs() < 1e-12);
        // A half turn to a point two radii to the left: one half circle.
        let d = distance([0.0; 3], [0.0, 2.0, PI], 1.0);
        assert!((d - PI).abs() < 1e-9, "{d}");
        // Directly behind, facing back: LSL/RSR is a half circle each way plus nothing
        // more than the turn; never shorter than the half circle.
        let d = distance([0.0; 3], [-1.0, 0.0, PI], 1.0);
        assert!(d > PI - 1e-9);
    }
}
