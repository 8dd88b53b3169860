//! Informed sampling (Gammell, Srinivasa & Barfoot 2014): once a path of cost `c_best`
//! exists, only points `x` with `|start - x| + |x - goal| < c_best` can lie on a
//! cheaper one, because a `reference-v1` edge never costs less than its horizontal
//! length. That set is an ellipse with foci start and goal; sampling it uniformly
//! (clipped to the grid) focuses RRT* on what can still improve.

use super::{Run, dist};

/// Tries before falling back to a uniform point when the ellipse lies mostly off the grid.
const TRIES: usize = 64;

/// A uniform point of the informed ellipse that lies on the grid.
pub fn sample(run: &mut Run, c_best: f64) -> [f64; 2] {
    let (s, g) = (run.start, run.goal);
    let c_min = dist(s, g);
    if !c_best.is_finite() || c_min == 0.0 {
        return run.uniform_point();
    }
    let a = c_best / 2.0;
    let b = (c_best * c_best - c_min * c_min).max(0.0).sqrt() / 2.0;
    let centre = [(s[0] + g[0]) / 2.0, (s[1] + g[1]) / 2.0];
    let (cos, sin) = ((g[0] - s[0]) / c_min, (g[1] - s[1]) / c_min);
    for _ in 0..TRIES {
        let (u, v) = (run.unit(), run.unit());
        let r = u.sqrt();
        let t = std::f64::consts::TAU * v;
        let (ex, ey) = (a * r * t.cos(), b * r * t.sin());
        let p = [
            centre[0] + cos * ex - sin * ey,
            centre[1] + sin * ex + cos * ey,
        ];
        if run.field.inside(p) {
            return p;
        }
    }
    run.uniform_point()
}

/// Whether `p` lies in the informed set of `c_best` (for tests).
pub fn in_ellipse(start: [f64; 2], goal: [f64; 2], c_best: f64, p: [f64; 2]) -> bool {
    dist(start, p) + dist(p, goal) <= c_best * (1.0 + 1e-12)
}
