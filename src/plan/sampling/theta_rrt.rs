//! Theta*-RRT (Palmieri, Koenig & Arras, ICRA 2016).
//!
//! 1. An any-angle path on the grid: Lazy Theta* (Nash et al. 2010) over the
//!    traversable cells, line of sight = a valid straight edge ([`Field::segment`]),
//!    cost = horizontal length. Segments are capped at [`GUIDE_MAX_SEGMENT_CELLS`]
//!    cells so one line-of-sight check stays cheap on large grids.
//! 2. An RRT in SE(2) whose samples are drawn mostly from a band around that path
//!    (with headings along it), the rest from the goal and the whole grid.
//! 3. Steering drives forward along a circular arc toward the sample, its curvature
//!    clamped to `1 / min_turning_radius_m`, for at most one step; so every path is
//!    G1-continuous with curvature within the bound by construction. An arc that
//!    breaks a limit part way is refused whole unless `planner.extension` is
//!    `partial` (then it keeps its valid part; not the default: cut arcs pile up
//!    against slopes). Nearest
//!    neighbours are found in (x, y, w cos theta, w sin theta), w = max(radius, step/2).
//!
//! It stops at the first path (single query), as in the paper.

use super::extend;
use super::tree::Tree;
use super::validity::{Field, Rejections};
use crate::plan::request::Extension;

use super::run::{Found, LoopResult, Piece, Run, dist};
use super::stats::{CostSample, SamplingStop};
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::f64::consts::{FRAC_PI_2, TAU};

/// Longest guide segment, in cells.
pub const GUIDE_MAX_SEGMENT_CELLS: f64 = 64.0;
/// Share of the non-goal samples drawn around the guide.
const GUIDE_SHARE: f64 = 0.8;
/// Largest angle one chord of an edge's arc turns, radians (5 degrees).
const ARC_CHORD: f64 = 5.0 * std::f64::consts::PI / 180.0;

/// The last node, the arc (curvature, length) from it to the goal (none when it is at
/// the goal) and that arc's cost.
type Reached = (u32, Option<(f64, f64)>, f64);

/// A pose in the plane.
#[derive(Debug, Clone, Copy)]
struct Pose {
    x: f64,
    y: f64,
    th: f64,
}

/// Lazy Theta* from start to goal cell; `None` when the goal is unreachable (or the
/// budget stops it).
pub fn guide_path(
    field: &Field,
    start: (usize, usize),
    goal: (usize, usize),
    cancel: &dyn Fn() -> bool,
) -> Option<Vec<[f64; 2]>> {
    let grid = &field.terrain().grid;
    let (rows, cols) = (grid.rows(), grid.cols());
    let n = rows * cols;
    let xy = |i: usize| {
        let (x, y) = grid.xy(i / cols, i % cols);
        [x, y]
    };
    let (s, g) = (grid.index(start.0, start.1), grid.index(goal.0, goal.1));
    let gp = xy(g);
    let max_seg = GUIDE_MAX_SEGMENT_CELLS * field.cell_size();
    let mut gc = vec![f64::INFINITY; n];
    let mut parent = vec![u32::MAX; n];
    let mut closed = vec![false; n];
    let mut open = BinaryHeap::new();
    let key = |f: f64, i: usize| Reverse((f.to_bits(), i as u32));
    gc[s] = 0.0;
    parent[s] = s as u32;
    open.push(key(dist(xy(s), gp), s));
    let ok = |r: isize, c: isize| {
        r >= 0
            && c >= 0
            && (r as usize) < rows
            && (c as usize) < cols
            && field.cell_passable(r as usize, c as usize)
    };
    let neighbours = |u: usize| {
        let (r, c) = ((u / cols) as isize, (u % cols) as isize);
        let mut v = Vec::with_capacity(8);
        for (dr, dc) in crate::plan::cost::MOVES {
            let (nr, nc) = (r + dr, c + dc);
            if ok(nr, nc) && (dr == 0 || dc == 0 || (ok(r, nc) && ok(nr, c))) {
                v.push(nr as usize * cols + nc as usize);
            }
        }
        v
    };
    let mut expanded = 0u64;
    while let Some(Reverse((_, u))) = open.pop() {
        let u = u as usize;
        if closed[u] {
            continue;
        }
        expanded += 1;
        if expanded.is_multiple_of(1024) && cancel() {
            return None;
        }
        // Lazy Theta*: verify the assumed line of sight now, else take the best
        // closed neighbour as parent.
        let pu = parent[u] as usize;
        if pu != u && field.segment(xy(pu), xy(u)).is_err() {
            let mut best = (f64::INFINITY, u32::MAX);
            for v in neighbours(u) {
                if closed[v] {
                    let c = gc[v] + dist(xy(v), xy(u));
                    if c < best.0 {
                        best = (c, v as u32);
                    }
                }
            }
            if best.1 != u32::MAX {
                (gc[u], parent[u]) = best;
            }
        }
        if u == g {
            let mut path = vec![xy(g)];
            let mut c = g;
            while parent[c] as usize != c {
                c = parent[c] as usize;
                path.push(xy(c));
            }
            path.reverse();
            return Some(path);
        }
        closed[u] = true;
        for v in neighbours(u) {
            if closed[v] {
                continue;
            }
            let p = parent[u] as usize;
            let (via, cost) = if dist(xy(p), xy(v)) <= max_seg {
                (p, gc[p] + dist(xy(p), xy(v)))
            } else {
                (u, gc[u] + dist(xy(u), xy(v)))
            };
            if cost < gc[v] {
                gc[v] = cost;
                parent[v] = via as u32;
                open.push(key(cost + dist(xy(v), gp), v));
            }
        }
    }
    None
}

/// A point and direction at arc length `t` along a polyline.
fn along(path: &[[f64; 2]], mut t: f64) -> ([f64; 2], f64) {
    let segs = path.len().saturating_sub(1);
    for k in 0..segs {
        let (a, b) = (path[k], path[k + 1]);
        let l = dist(a, b);
        if t <= l || k + 1 == segs {
            let f = if l > 0.0 {
                (t / l).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let q = [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])];
            return (q, (b[1] - a[1]).atan2(b[0] - a[0]));
        }
        t -= l;
    }
    (path[0], 0.0)
}

/// The pose after driving `t` along the arc of curvature `k` from `p`.
fn drive(p: Pose, k: f64, t: f64) -> Pose {
    if k.abs() < 1e-12 {
        Pose {
            x: p.x + t * p.th.cos(),
            y: p.y + t * p.th.sin(),
            th: p.th,
        }
    } else {
        let th = p.th + k * t;
        Pose {
            x: p.x + (th.sin() - p.th.sin()) / k,
            y: p.y - (th.cos() - p.th.cos()) / k,
            th,
        }
    }
}

/// The arc from `p` as a polyline fine enough for its chords to follow it.
fn arc_polyline(p: Pose, k: f64, len: f64, chord: f64) -> Vec<[f64; 2]> {
    let by_angle = (k.abs() * len / ARC_CHORD).ceil();
    let m = by_angle.max((len / chord).ceil()).max(1.0) as usize;
    (0..=m)
        .map(|i| {
            let q = drive(p, k, len * i as f64 / m as f64);
            [q.x, q.y]
        })
        .collect()
}

/// Curvature and length of the forward arc from `p` toward point `t`, at most `step`
/// long, with |curvature| <= `kmax`; `exact` when the arc ends at `t`.
fn steer(p: Pose, t: [f64; 2], kmax: f64, step: f64) -> Option<(f64, f64, bool)> {
    let (dx, dy) = (t[0] - p.x, t[1] - p.y);
    let d2 = dx * dx + dy * dy;
    if d2 == 0.0 {
        return None;
    }
    let fwd = p.th.cos() * dx + p.th.sin() * dy;
    let lat = -p.th.sin() * dx + p.th.cos() * dy;
    let alpha = lat.atan2(fwd);
    // The circle through p (tangent to its heading) and t.
    let k_need = 2.0 * lat / d2;
    if alpha.abs() <= FRAC_PI_2 && k_need.abs() <= kmax {
        let len = if k_need.abs() < 1e-12 {
            d2.sqrt()
        } else {
            2.0 * alpha / k_need
        };
        return Some(if len <= step {
            (k_need, len, true)
        } else {
            (k_need, step, false)
        });
    }
    let k = if kmax.is_finite() {
        kmax.copysign(alpha)
    } else {
        k_need
    };
    Some((k, step, false))
}

pub fn run(run: &mut Run) -> LoopResult {
    let p = run.params;
    let budget = run.budget;
    let cancel = || budget.interruption().is_some();
    let guide = {
        let grid = &run.field.terrain().grid;
        let cell = |q: [f64; 2]| grid.nearest_cell(q[0], q[1]).unwrap_or((0, 0));
        guide_path(&run.field, cell(run.start), cell(run.goal), &cancel)
    };
    let cell_size = run.field.cell_size();
    let radius = p.min_turning_radius.unwrap_or(0.0);
    let kmax = if radius > 0.0 {
        1.0 / radius
    } else {
        f64::INFINITY
    };
    let w = radius.max(p.step / 2.0);
    let key = |q: Pose| [q.x, q.y, w * q.th.cos(), w * q.th.sin()];
    let (start, goal) = (run.start, run.goal);
    let guide_len = guide
        .as_ref()
        .map_or(0.0, |g| g.windows(2).map(|w| dist(w[0], w[1])).sum());
    let th0 = match &guide {
        Some(g) if g.len() >= 2 => along(g, 0.0).1,
        _ => (goal[1] - start[1]).atan2(goal[0] - start[0]),
    };
    let th_goal = match &guide {
        Some(g) if g.len() >= 2 => along(g, guide_len).1,
        _ => th0,
    };
    let band = (2.0 * p.step).max(4.0 * cell_size);
    let chord = cell_size / 2.0;
    let root = Pose {
        x: start[0],
        y: start[1],
        th: th0,
    };
    let mut tree: Tree<4> = Tree::new(start, key(root));
    let mut heading = vec![th0];
    // Per node: curvature and length of the arc from its parent.
    let mut arc = vec![(0.0, 0.0)];
    let mut rej = Rejections::default();
    let mut iterations = 0;
    let mut stop = Ok(SamplingStop::IterationLimit);
    let mut reached: Option<Reached> = None;
    if dist(start, goal) == 0.0 {
        reached = Some((0, None, 0.0));
        stop = Ok(SamplingStop::GoalReached);
    }
    if guide.is_none() && reached.is_none() {
        // No grid path either (or the budget ran out computing it).
        if let Some(r) = budget.interruption() {
            stop = Err(r);
        }
    }
    let guide_pts: &[[f64; 2]] = guide.as_deref().unwrap_or(&[]);
    while !guide_pts.is_empty() && reached.is_none() && iterations < run.max_iterations {
        if let Err(e) = run.poll(iterations) {
            stop = Err(e);
            break;
        }
        iterations += 1;
        let u = run.unit();
        let target = if u < p.goal_bias {
            Pose {
                x: goal[0],
                y: goal[1],
                th: th_goal,
            }
        } else if u < p.goal_bias + (1.0 - p.goal_bias) * GUIDE_SHARE {
            let (q, th) = along(guide_pts, run.unit() * guide_len);
            let (rho, phi) = (band * run.unit().sqrt(), TAU * run.unit());
            Pose {
                x: q[0] + rho * phi.cos(),
                y: q[1] + rho * phi.sin(),
                th,
            }
        } else {
            let q = run.uniform_point();
            Pose {
                x: q[0],
                y: q[1],
                th: TAU * run.unit(),
            }
        };
        let (near, _) = tree.nearest(&key(target));
        let from = Pose {
            x: tree.pos[near as usize][0],
            y: tree.pos[near as usize][1],
            th: heading[near as usize],
        };
        let Some((k, mut len, _)) = steer(from, [target.x, target.y], kmax, p.step) else {
            continue;
        };
        let pts = arc_polyline(from, k, len, chord);
        let e = match run.field.trace(&pts) {
            Ok(e) => e,
            Err(r) => {
                // Partial: the arc's valid part, found on its length.
                let part = match p.extension {
                    Extension::Partial => extend::partial(len, cell_size, r, |t| {
                        run.field.trace(&arc_polyline(from, k, t * len, chord))
                    }),
                    Extension::Whole => Err(r),
                };
                match part {
                    Ok((t, e)) => {
                        len *= t;
                        e
                    }
                    Err(r) => {
                        rej.count(r);
                        continue;
                    }
                }
            }
        };
        let to = drive(from, k, len);
        if tree.nearest(&key(to)).1 == 0.0 {
            continue;
        }
        let i = tree.add([to.x, to.y], key(to), near, e.cost);
        heading.push(to.th);
        arc.push((k, len));
        if dist([to.x, to.y], goal) <= p.goal_tolerance {
            match steer(to, goal, kmax, f64::INFINITY) {
                Some((kg, lg, true)) => match run.field.trace(&arc_polyline(to, kg, lg, chord)) {
                    Ok(eg) => reached = Some((i, Some((kg, lg)), eg.cost)),
                    Err(r) => rej.count(r),
                },
                None => reached = Some((i, None, 0.0)),
                _ => {}
            }
            if reached.is_some() {
                stop = Ok(SamplingStop::GoalReached);
            }
        }
    }
    let mut history = Vec::new();
    let mut first_solution = None;
    let found = reached.map(|(last, goal_arc, goal_cost)| {
        let branch = tree.branch(last);
        let mut vertices = vec![start];
        let mut pieces = Vec::new();
        let pose = |j: u32| Pose {
            x: tree.pos[j as usize][0],
            y: tree.pos[j as usize][1],
            th: heading[j as usize],
        };
        let mut push = |from: Pose, k: f64, len: f64| {
            let pts = arc_polyline(from, k, len, chord);
            let end = drive(from, k, len);
            let dir = |th: f64| [th.cos(), th.sin()];
            vertices.push(*pts.last().unwrap());
            pieces.push(Piece {
                pts,
                start_dir: dir(from.th),
                end_dir: dir(end.th),
            });
        };
        for w in branch.windows(2) {
            let (k, len) = arc[w[1] as usize];
            push(pose(w[0]), k, len);
        }
        if let Some((k, len)) = goal_arc {
            push(pose(last), k, len);
        }
        // Land exactly on the goal (the arc ends there up to rounding).
        if let Some(v) = vertices.last_mut() {
            *v = goal;
        }
        if let Some(pc) = pieces.last_mut() {
            *pc.pts.last_mut().unwrap() = goal;
        }
        let cost = tree.cost[last as usize] + goal_cost;
        let ms = run.elapsed_ms();
        first_solution = Some((iterations, ms));
        history.push(CostSample {
            iteration: iterations,
            elapsed_ms: ms,
            cost,
        });
        Found { vertices, pieces }
    });
    LoopResult {
        found,
        iterations,
        stop,
        tree_size: tree.len() as u64,
        tree: run.tree_out(&tree),
        rejections: rej,
        first_solution,
        history,
        guide,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steering_respects_the_turning_radius_and_hits_reachable_targets() {
        let p = Pose {
            x: 0.0,
            y: 0.0,
            th: 0.0,
        };
        // Straight ahead: exact, straight.
        let (k, len, exact) = steer(p, [0.5, 0.0], 1.0, 1.0).unwrap();
        assert!(exact && k == 0.0 && (len - 0.5).abs() < 1e-12);
        // Gentle left: the arc ends on the target.
        let (k, len, exact) = steer(p, [2.0, 0.5], 1.0, 10.0).unwrap();
        assert!(exact && k > 0.0 && k <= 1.0);
        let q = drive(p, k, len);
        assert!((q.x - 2.0).abs() < 1e-9 && (q.y - 0.5).abs() < 1e-9);
        // Hard right behind: full lock, one step.
        let (k, len, exact) = steer(p, [-1.0, -1.0], 0.5, 1.0).unwrap();
        assert!(!exact && k == -0.5 && len == 1.0);
    }
}
