//! An independent check of `hybrid-astar` results, written from the specs
//! (`cost-model.md`, `anchors.md`) without the planner's code: its own surface
//! gradients, bilinear blend, tilt formula (with atan/asin, not the planner's tangent
//! comparison) and curvature from three points.
#![allow(dead_code)]

use rover_planner::plan::hybrid::{Direction, Pose};
use rover_planner::plan::{
    Algorithm, Budget, Constraints, Location, PlanError, PlanOutput, PlanRequest, PlannerSpec,
};
use rover_planner::terrain::{Grid, Terrain};
use std::f64::consts::PI;

/// Runs one request through `prepare` and `solve`, as a job would.
pub fn plan(t: &Terrain, req: &PlanRequest) -> Result<PlanOutput, PlanError> {
    let p = rover_planner::plan::prepare(t, req)?;
    rover_planner::plan::solve(t, &p, req.waypoints, &Budget::default())
}

pub fn request(
    start: [f64; 2],
    goal: [f64; 2],
    planner: PlannerSpec,
    c: Constraints,
) -> PlanRequest {
    PlanRequest {
        start: Some(Location {
            x: Some(start[0]),
            y: Some(start[1]),
            ..Location::default()
        }),
        goal: Some(Location {
            x: Some(goal[0]),
            y: Some(goal[1]),
            ..Location::default()
        }),
        planner: PlannerSpec {
            algorithm: Algorithm::HybridAstar,
            ..planner
        },
        constraints: c,
        waypoints: 30,
        ..PlanRequest::default()
    }
}

/// What the path must respect.
#[derive(Debug, Clone)]
pub struct Expect {
    pub radius: f64,
    pub max_slope_deg: f64,
    pub max_step_m: Option<f64>,
    pub max_pitch_deg: f64,
    pub max_roll_deg: f64,
    pub start: [f64; 3],
    pub goal: [f64; 2],
    pub pos_tol: f64,
    /// Acceptable final headings in degrees (empty = any) and the tolerance.
    pub goal_headings_deg: Vec<f64>,
    pub head_tol_deg: f64,
}

/// Surface gradient of every cell per `cost-model.md`: central differences, the
/// one-sided difference where one neighbour is missing, none where both are.
pub fn gradients(g: &Grid) -> Vec<Option<[f64; 2]>> {
    let (rows, cols, s) = (g.rows() as isize, g.cols() as isize, g.cell_size());
    let h = |r: isize, c: isize| -> Option<f64> {
        if r < 0 || c < 0 || r >= rows || c >= cols {
            None
        } else {
            g.height(r as usize, c as usize)
        }
    };
    let d = |a: Option<f64>, m: f64, b: Option<f64>| match (a, b) {
        (Some(a), Some(b)) => Some((b - a) / (2.0 * s)),
        (None, Some(b)) => Some((b - m) / s),
        (Some(a), None) => Some((m - a) / s),
        (None, None) => None,
    };
    let mut out = Vec::new();
    for r in 0..rows {
        for c in 0..cols {
            out.push(h(r, c).and_then(|m| {
                Some([
                    d(h(r, c - 1), m, h(r, c + 1))?,
                    d(h(r - 1, c), m, h(r + 1, c))?,
                ])
            }));
        }
    }
    out
}

pub struct Checker<'a> {
    pub grid: &'a Grid,
    grads: Vec<Option<[f64; 2]>>,
    e: Expect,
}

/// Pitch and roll in degrees from the `anchors.md` formulas.
pub fn tilt_deg(grad: [f64; 2], heading_deg: f64) -> (f64, f64) {
    let th = heading_deg.to_radians();
    let f = [th.cos(), th.sin()];
    let l = [-th.sin(), th.cos()];
    let gf = grad[0] * f[0] + grad[1] * f[1];
    let gl = grad[0] * l[0] + grad[1] * l[1];
    let pitch = gf.atan();
    let roll = (gl / ((1.0 + gf * gf + gl * gl) * (1.0 + gf * gf)).sqrt()).asin();
    (pitch.to_degrees(), roll.to_degrees())
}

fn wrap_deg(a: f64) -> f64 {
    let v = a.rem_euclid(360.0);
    if v > 180.0 { v - 360.0 } else { v }
}

/// Curvature of the circle through three points (0 when collinear).
pub fn menger(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    let cross = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
    let ab = (b[0] - a[0]).hypot(b[1] - a[1]);
    let bc = (c[0] - b[0]).hypot(c[1] - b[1]);
    let ca = (a[0] - c[0]).hypot(a[1] - c[1]);
    2.0 * cross.abs() / (ab * bc * ca)
}

/// The figures of a checked path.
#[derive(Debug, Default)]
pub struct Figures {
    pub max_curvature: f64,
    pub max_pitch_deg: f64,
    pub max_roll_deg: f64,
    pub reverse_poses: usize,
    pub turn_poses: usize,
    pub cusps: usize,
}

impl<'a> Checker<'a> {
    pub fn new(grid: &'a Grid, e: Expect) -> Self {
        Self {
            grads: gradients(grid),
            grid,
            e,
        }
    }

    fn traversable(&self, r: usize, c: usize) -> bool {
        let i = self.grid.index(r, c);
        match self.grads[i] {
            Some(g) => g[0].hypot(g[1]).atan().to_degrees() <= self.e.max_slope_deg + 1e-9,
            None => false,
        }
    }

    /// Gradient at a point from the cells with a non-zero bilinear weight, all of
    /// which must be traversable.
    fn ground(&self, x: f64, y: f64) -> Result<[f64; 2], String> {
        let s = self.grid.cell_size();
        let o = self.grid.origin();
        let (fr, fc) = ((y - o[1]) / s, (x - o[0]) / s);
        let (rmax, cmax) = ((self.grid.rows() - 1) as f64, (self.grid.cols() - 1) as f64);
        if fr < -1e-9 || fc < -1e-9 || fr > rmax + 1e-9 || fc > cmax + 1e-9 {
            return Err(format!("({x}, {y}) is off the grid"));
        }
        let (fr, fc) = (fr.clamp(0.0, rmax), fc.clamp(0.0, cmax));
        let (r0, c0) = (fr.floor() as usize, fc.floor() as usize);
        let (tr, tc) = (fr - r0 as f64, fc - c0 as f64);
        let mut g = [0.0; 2];
        for (r, wr) in [(r0, 1.0 - tr), (r0 + 1, tr)] {
            for (c, wc) in [(c0, 1.0 - tc), (c0 + 1, tc)] {
                if wr * wc == 0.0 {
                    continue;
                }
                if !self.traversable(r, c) {
                    return Err(format!(
                        "({x}, {y}) touches cell ({r},{c}), not traversable"
                    ));
                }
                let gc = self.grads[self.grid.index(r, c)].unwrap();
                g[0] += wr * wc * gc[0];
                g[1] += wr * wc * gc[1];
            }
        }
        Ok(g)
    }

    fn nearest(&self, x: f64, y: f64) -> (usize, usize) {
        self.grid.nearest_cell(x, y).expect("on the grid")
    }

    /// Checks everything issue 6 asks of a path; panics naming the first breach.
    pub fn check(&self, out: &PlanOutput) -> Figures {
        let e = &self.e;
        if let Some(h) = &out.hybrid {
            eprintln!(
                "expanded {} in {:.2} ms, length {:.2} m, {h:?}",
                out.stats.expanded, out.stats.plan_ms, out.path.length_m
            );
        }
        let poses: &[Pose] = out.poses.as_deref().expect("hybrid results carry poses");
        assert!(!poses.is_empty());
        let mut fig = Figures::default();
        // Starts at the start pose.
        let p0 = &poses[0];
        assert!((p0.x - e.start[0]).abs() < 1e-9 && (p0.y - e.start[1]).abs() < 1e-9);
        assert!(
            wrap_deg(p0.heading_deg - e.start[2]).abs() < 1e-6,
            "start heading {}",
            p0.heading_deg
        );
        // Ends within tolerance.
        let last = poses.last().unwrap();
        let d = (last.x - e.goal[0]).hypot(last.y - e.goal[1]);
        assert!(
            d <= e.pos_tol + 1e-9,
            "ends {d} m from the goal, tolerance {}",
            e.pos_tol
        );
        if !e.goal_headings_deg.is_empty() {
            let err = e
                .goal_headings_deg
                .iter()
                .map(|h| wrap_deg(last.heading_deg - h).abs())
                .fold(f64::INFINITY, f64::min);
            assert!(
                err <= e.head_tol_deg + 1e-6,
                "ends {err} deg off the goal heading"
            );
        }
        // points are the poses' distinct positions, dense.
        let mut distinct: Vec<[f64; 2]> = Vec::new();
        for p in poses {
            if distinct.last().is_none_or(|q| q[0] != p.x || q[1] != p.y) {
                distinct.push([p.x, p.y]);
            }
        }
        assert_eq!(distinct.len(), out.path.points.len());
        for (a, b) in distinct.iter().zip(&out.path.points) {
            assert!(a[0] == b[0] && a[1] == b[1]);
        }
        let spacing = 0.25f64.min(self.grid.cell_size() / 2.0) + 1e-9;
        for w in out.path.points.windows(2) {
            let d = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
            assert!(d <= spacing, "points {d} m apart");
        }
        // Every pose: on traversable ground, tilt within limits at its heading, and
        // moves between nearest cells that are valid grid moves.
        for (i, p) in poses.iter().enumerate() {
            let g = self
                .ground(p.x, p.y)
                .unwrap_or_else(|m| panic!("pose {i}: {m}"));
            let (pitch, roll) = tilt_deg(g, p.heading_deg);
            assert!(
                pitch.abs() <= e.max_pitch_deg + 1e-7,
                "pose {i} pitch {pitch}"
            );
            assert!(roll.abs() <= e.max_roll_deg + 1e-7, "pose {i} roll {roll}");
            assert!((pitch - p.pitch_deg).abs() < 1e-6 && (roll - p.roll_deg).abs() < 1e-6);
            fig.max_pitch_deg = fig.max_pitch_deg.max(pitch.abs());
            fig.max_roll_deg = fig.max_roll_deg.max(roll.abs());
            assert!(
                p.curvature.abs() <= 1.0 / e.radius + 1e-12,
                "reported curvature"
            );
            match p.direction {
                Direction::Reverse => fig.reverse_poses += 1,
                Direction::TurnInPlace => fig.turn_poses += 1,
                Direction::Forward => {}
            }
            if i == 0 {
                continue;
            }
            let q = &poses[i - 1];
            let (a, b) = (self.nearest(q.x, q.y), self.nearest(p.x, p.y));
            if a != b {
                assert!(
                    a.0.abs_diff(b.0) <= 1 && a.1.abs_diff(b.1) <= 1,
                    "cells {a:?} -> {b:?}"
                );
                let za = self.grid.height(a.0, a.1).unwrap();
                let zb = self.grid.height(b.0, b.1).unwrap();
                if let Some(m) = e.max_step_m {
                    assert!((zb - za).abs() <= m + 1e-12, "step {} at pose {i}", zb - za);
                }
                if a.0 != b.0 && a.1 != b.1 {
                    assert!(
                        self.traversable(a.0, b.1) && self.traversable(b.0, a.1),
                        "corner cut at pose {i}"
                    );
                }
            }
            // Heading agrees with the motion: the chord of an arc points along the
            // mean of its end headings, backwards in reverse.
            let (dx, dy) = (p.x - q.x, p.y - q.y);
            match p.direction {
                Direction::TurnInPlace => assert!(dx == 0.0 && dy == 0.0, "turn in place moved"),
                dir => {
                    let chord = dy.atan2(dx).to_degrees();
                    let mean = q.heading_deg + wrap_deg(p.heading_deg - q.heading_deg) / 2.0;
                    let want = if dir == Direction::Reverse {
                        mean + 180.0
                    } else {
                        mean
                    };
                    assert!(
                        wrap_deg(chord - want).abs() < 1e-5,
                        "pose {i}: travels {chord} deg, faces {mean}"
                    );
                }
            }
        }
        // Curvature from the points, per run of one direction (cusps and turns in
        // place split runs), including the pose a run starts from.
        let mut run: Vec<[f64; 2]> = vec![[poses[0].x, poses[0].y]];
        let mut dir = poses.get(1).map_or(Direction::Forward, |p| p.direction);
        let flush = |run: &mut Vec<[f64; 2]>, fig: &mut Figures| {
            for w in run.windows(3) {
                let k = menger(w[0], w[1], w[2]);
                fig.max_curvature = fig.max_curvature.max(k);
                assert!(
                    k <= (1.0 / e.radius) * (1.0 + 1e-6) + 1e-9,
                    "curvature {k} > 1/{}",
                    e.radius
                );
            }
        };
        for (i, p) in poses.iter().enumerate().skip(1) {
            if p.direction != dir {
                flush(&mut run, &mut fig);
                if p.direction != Direction::TurnInPlace && dir != Direction::TurnInPlace {
                    fig.cusps += 1;
                }
                let q = &poses[i - 1];
                run = vec![[q.x, q.y]];
                dir = p.direction;
            }
            if p.direction != Direction::TurnInPlace {
                run.push([p.x, p.y]);
            }
        }
        flush(&mut run, &mut fig);
        // The cost is reference-v1 along the ground, so at least the 3-D length less
        // the normal term's share: never below the horizontal length.
        assert!(
            out.path.cost + 1e-9 >= out.path.length_m,
            "{} < {}",
            out.path.cost,
            out.path.length_m
        );
        assert!(out.path.cells.is_none());
        assert!(!out.path.optimal);
        fig
    }
}

pub fn heading_deg(x: f64) -> f64 {
    x.rem_euclid(2.0 * PI).to_degrees()
}
