//! Informed sampling (Gammell, Srinivasa & Barfoot 2014): once a path of cost `c_best`
//! exists, only points `x` with `|start - x| + |x - goal| < c_best` can lie on a
//! cheaper one, because a `reference-v1` edge never costs less than its horizontal
//! length. That set is an ellipse with foci start and goal; sampling it uniformly
//! (clipped to the grid) focuses RRT* on what can still improve.

use super::run::{Run, dist};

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::sampling::validity::{Field, Limits};
    use crate::plan::sampling::{SamplingParams, THESIS_SEED};
    use crate::plan::{Algorithm, Budget};
    use crate::terrain::{Grid, Terrain};
    use rand::SeedableRng;

    #[test]
    fn samples_fill_the_ellipse_and_nothing_else() {
        let t = Terrain::new(Grid::from_fn(41, 41, 1.0, [0.0, 0.0], |_, _| 0.0).unwrap());
        let params = SamplingParams {
            algorithm: Algorithm::InformedRrtStar,
            seed: THESIS_SEED,
            max_iterations: 1,
            step: 1.0,
            step_derived: false,
            height_window: 1.0,
            rewiring: crate::plan::Rewiring::KNearest,
            extension: crate::plan::Extension::Partial,
            goal_bias: 0.0,
            max_turn_deg: 180.0,
            max_height_step: 1.0,
            min_turning_radius: None,
            goal_tolerance: 1.0,
            smooth: false,
            return_tree: false,
        };
        let budget = Budget::default();
        let mut run = Run {
            field: Field::new(
                &t,
                Limits {
                    max_slope_deg: 30.0,
                    normal_weight: 1.0,
                    height_step: None,
                    max_step_m: None,
                },
            ),
            params: &params,
            start: [10.0, 20.0],
            goal: [30.0, 20.0],
            rng: rand_chacha::ChaCha8Rng::seed_from_u64(1),
            budget: &budget,
            t0: std::time::Instant::now(),
            max_iterations: 1,
        };
        let (mut far, mut left, mut right) = (0.0f64, 0i32, 0i32);
        for _ in 0..4000 {
            let p = sample(&mut run, 24.0);
            assert!(in_ellipse(run.start, run.goal, 24.0, p), "{p:?}");
            far = far.max(dist(p, [20.0, 20.0]));
            if p[0] < 20.0 { left += 1 } else { right += 1 }
        }
        // It reaches out toward the vertices (a = 12) and is balanced.
        assert!(far > 11.0, "{far}");
        assert!((left - right).abs() < 300, "{left} {right}");
    }
}
