//! Shared by the sampling tests and benches: a rough seeded terrain, a planning
//! helper, and an independent check of a returned path written from the documented
//! rules (`plan::sampling::validity`'s module docs and `cost-model.md`), not from the
//! planner's code: its own bilinear blend, its own (finer) spacing.
#![allow(dead_code)]

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rover_planner::plan::{
    self, Algorithm, Budget, Constraints, CostSpec, Location, PlanError, PlanOutput, PlanRequest,
    PlannerSpec,
};
use rover_planner::terrain::generate::{Shape, ThesisParams};
use rover_planner::terrain::{GeneratorSpec, Grid, Terrain};

pub fn thesis_terrain() -> Terrain {
    Terrain::new(
        GeneratorSpec::of(Shape::Thesis(ThesisParams::default()))
            .generate(1 << 24)
            .unwrap(),
    )
}

/// Fractal-like ground: six octaves of seeded value noise (each half the amplitude of
/// the one before at half the wavelength, so every octave adds about the same slope),
/// plus a rectangular block of missing cells (an obstacle) off the diagonal.
pub fn rough_terrain(n: usize, cell: f64, seed: u64, amplitude: f64) -> Terrain {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut z = vec![0.0; n * n];
    let mut amp = amplitude;
    let mut lattice = (n as f64 / 4.0).max(2.0);
    for _ in 0..6 {
        let m = (n as f64 / lattice).ceil() as usize + 2;
        let vals: Vec<f64> = (0..m * m).map(|_| rng.r#gen::<f64>() * 2.0 - 1.0).collect();
        for r in 0..n {
            for c in 0..n {
                let (u, v) = (c as f64 / lattice, r as f64 / lattice);
                let (i, j) = (u.floor() as usize, v.floor() as usize);
                let s = |t: f64| t * t * (3.0 - 2.0 * t);
                let (fu, fv) = (s(u - i as f64), s(v - j as f64));
                let at = |a: usize, b: usize| vals[b * m + a];
                let h = (1.0 - fv) * ((1.0 - fu) * at(i, j) + fu * at(i + 1, j))
                    + fv * ((1.0 - fu) * at(i, j + 1) + fu * at(i + 1, j + 1));
                z[r * n + c] += amp * h;
            }
        }
        amp /= 2.0;
        lattice /= 2.0;
    }
    // The obstacle: cells with no ground, across part of the anti-diagonal.
    let (r0, r1, c0, c1) = (n * 55 / 100, n * 62 / 100, n * 25 / 100, n * 60 / 100);
    for r in r0..r1 {
        for c in c0..c1 {
            z[r * n + c] = f64::NAN;
        }
    }
    Terrain::new(Grid::new(n, n, cell, [0.0, 0.0], z).unwrap())
}

pub fn request(algorithm: Algorithm, goal: (i64, i64)) -> PlanRequest {
    PlanRequest {
        start: Some(Location::cell(0, 0)),
        goal: Some(Location::cell(goal.0, goal.1)),
        planner: PlannerSpec {
            algorithm,
            ..PlannerSpec::default()
        },
        constraints: Constraints::default(),
        cost: CostSpec::default(),
        waypoints: 30,
        via: Vec::new(),
        cost_parameters: Default::default(),
    }
}

pub fn plan_req(terrain: &Terrain, req: &PlanRequest) -> Result<PlanOutput, PlanError> {
    let prepared = plan::prepare(terrain, req)?;
    let budget = Budget {
        max_expansions: req.planner.max_iterations,
        ..Budget::default()
    };
    plan::solve(terrain, &prepared, req.waypoints, &budget)
}

/// Bilinear height and the cells that carry weight (with their weights), from the
/// grid alone.
fn blend(t: &Terrain, x: f64, y: f64) -> Result<(f64, Vec<(usize, f64)>), String> {
    let g = &t.grid;
    let s = g.cell_size();
    let (fr, fc) = ((y - g.origin()[1]) / s, (x - g.origin()[0]) / s);
    let eps = 1e-9;
    let (rmax, cmax) = ((g.rows() - 1) as f64, (g.cols() - 1) as f64);
    if fr < -eps || fc < -eps || fr > rmax + eps || fc > cmax + eps {
        return Err(format!("({x}, {y}) is off the grid"));
    }
    let (fr, fc) = (fr.clamp(0.0, rmax), fc.clamp(0.0, cmax));
    let axis = |f: f64| -> Vec<(usize, f64)> {
        let lo = f.floor();
        let t = f - lo;
        if t < eps {
            vec![(lo as usize, 1.0)]
        } else if t > 1.0 - eps {
            vec![(lo as usize + 1, 1.0)]
        } else {
            vec![(lo as usize, 1.0 - t), (lo as usize + 1, t)]
        }
    };
    let mut h = 0.0;
    let mut cells = Vec::new();
    for (r, wr) in axis(fr) {
        for (c, wc) in axis(fc) {
            let i = r * g.cols() + c;
            h += wr * wc * g.heights()[i];
            cells.push((i, wr * wc));
        }
    }
    Ok((h, cells))
}

/// Independent re-check of every edge of a sampling plan; returns the recomputed cost.
pub struct Check {
    pub max_slope_deg: f64,
    pub max_height_step: f64,
    pub height_window: f64,
    /// Check the turn between consecutive edges.
    pub max_turn_deg: Option<f64>,
    pub normal_weight: f64,
}

impl Check {
    pub fn thesis() -> Self {
        Self {
            max_slope_deg: 30.0,
            max_height_step: 1.5,
            height_window: 1.0,
            max_turn_deg: Some(40.0),
            normal_weight: 1.0,
        }
    }

    pub fn path(&self, t: &Terrain, out: &PlanOutput) -> Result<f64, String> {
        let sm = out.sampling.as_ref().ok_or("no sampling stats")?;
        let v: Vec<[f64; 2]> = sm.vertices.iter().map(|p| [p[0], p[1]]).collect();
        let (s, g) = (out.start.clone(), out.goal.clone());
        if v[0] != [s.x, s.y] || *v.last().unwrap() != [g.x, g.y] {
            return Err("path does not run from the start cell to the goal cell".into());
        }
        if let Some(max) = self.max_turn_deg {
            for w in v.windows(3) {
                let (a, b) = (
                    [w[1][0] - w[0][0], w[1][1] - w[0][1]],
                    [w[2][0] - w[1][0], w[2][1] - w[1][1]],
                );
                let cos = (a[0] * b[0] + a[1] * b[1]) / ((a[0].hypot(a[1])) * b[0].hypot(b[1]));
                let deg = cos.clamp(-1.0, 1.0).acos().to_degrees();
                if deg > max + 1e-6 {
                    return Err(format!("turn of {deg} deg at {:?}", w[1]));
                }
            }
        }
        let mut cost = 0.0;
        for w in v.windows(2) {
            cost += self.edge(t, w[0], w[1])?;
        }
        // The densified points lie on the vertex polyline and on the ground.
        for p in &out.path.points {
            let (h, _) = blend(t, p[0], p[1])?;
            if (h - p[2]).abs() > 1e-9 {
                return Err(format!("point {p:?} is off the ground ({h})"));
            }
        }
        Ok(cost)
    }

    /// One straight edge, sampled 16 times per cell.
    pub fn edge(&self, t: &Terrain, a: [f64; 2], b: [f64; 2]) -> Result<f64, String> {
        let s = t.grid.cell_size();
        let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        let n = ((len / (s / 16.0)).ceil() as usize).max(1);
        let mut pts = Vec::with_capacity(n + 1);
        for i in 0..=n {
            let f = i as f64 / n as f64;
            let (x, y) = (a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]));
            let (h, cells) = blend(t, x, y)?;
            let mut nrm = [0.0; 3];
            for &(c, w) in &cells {
                let z = t.grid.heights()[c];
                let slope = t.layers.slope_deg(c);
                if z.is_nan() || slope.is_nan() || slope > self.max_slope_deg {
                    return Err(format!(
                        "edge {a:?}->{b:?} touches cell {c} (z {z}, slope {slope})"
                    ));
                }
                for (acc, nk) in nrm.iter_mut().zip(t.layers.normal(c)) {
                    *acc += w * nk;
                }
            }
            let l = (nrm[0] * nrm[0] + nrm[1] * nrm[1] + nrm[2] * nrm[2]).sqrt();
            pts.push((f * len, h, [nrm[0] / l, nrm[1] / l, nrm[2] / l]));
        }
        // Height step: points one window apart (the endpoints of a shorter edge).
        let tol = 1e-9;
        if len <= self.height_window {
            if (pts[n].1 - pts[0].1).abs() > self.max_height_step + tol {
                return Err(format!("height step over edge {a:?}->{b:?}"));
            }
        } else {
            let mut j = 0;
            for i in 0..pts.len() {
                while j + 1 < pts.len() && pts[j + 1].0 - pts[i].0 <= self.height_window {
                    j += 1;
                }
                // Allow for the planner's coarser samples landing between ours.
                let slack = 0.05 * self.max_height_step;
                if (pts[j].1 - pts[i].1).abs() > self.max_height_step + slack {
                    return Err(format!("height step along edge {a:?}->{b:?}"));
                }
            }
        }
        let mut cost = 0.0;
        for w in pts.windows(2) {
            let l = w[1].0 - w[0].0;
            let dz = w[1].1 - w[0].1;
            let dot: f64 = (0..3).map(|k| w[0].2[k] * w[1].2[k]).sum();
            cost += (l * l + dz * dz).sqrt()
                * (1.0 + self.normal_weight * (s / l).powi(2) * (1.0 - dot));
        }
        Ok(cost)
    }
}

/// Bitwise fingerprint of a plan's deterministic parts.
pub fn fingerprint(out: &PlanOutput) -> Vec<u64> {
    let sm = out.sampling.as_ref().unwrap();
    let mut v: Vec<u64> = out
        .path
        .points
        .iter()
        .flatten()
        .map(|x| x.to_bits())
        .collect();
    v.push(out.path.cost.to_bits());
    v.push(sm.iterations);
    v.push(sm.tree_size);
    v.push(sm.raw_cost.to_bits());
    for h in &sm.cost_history {
        v.push(h.iteration);
        v.push(h.cost.to_bits());
    }
    v
}
