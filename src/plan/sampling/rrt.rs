//! RRT (LaValle 1998) exactly as the thesis ran it (`thesis.md`, planner 3):
//!
//! - with probability `goal_bias` sample the goal, otherwise a uniform point of the grid;
//! - nearest node by Euclidean distance;
//! - steer `x_new = x_near + step * (x_rand - x_near) / |x_rand - x_near|` (always a full
//!   step, as the formula says, even past a closer sample);
//! - reject a new node whose edge breaks the slope, height-step or turn limit (the turn
//!   is the angle between the new edge and the parent's edge); the edge is checked
//!   along its length at sub-cell spacing, where the thesis checked the new node;
//! - by default (`planner.extension: whole`) an extension is kept or refused whole;
//!   with `partial` it is cut back to its valid part;
//! - stop when a node lands within `goal_tolerance_m` of the goal and a valid final edge
//!   joins it to the goal; "path not found" after `max_iterations` otherwise.

use super::extend;
use super::run::{Found, LoopResult, Piece, Run, dist, sub};
use super::stats::{CostSample, SamplingStop};
use super::tree::{ROOT, Tree};
use super::validity::{Rejections, turn_ok};
use crate::plan::request::Extension;

pub fn run(run: &mut Run) -> LoopResult {
    let p = run.params;
    let cos_turn = p.cos_max_turn();
    let (start, goal) = (run.start, run.goal);
    let mut tree: Tree<2> = Tree::new(start, start);
    let mut rej = Rejections::default();
    let mut reached: Option<(u32, f64)> = None;
    let mut iterations = 0;
    let mut stop = Ok(SamplingStop::IterationLimit);
    if dist(start, goal) == 0.0 {
        reached = Some((0, 0.0));
        stop = Ok(SamplingStop::GoalReached);
    }
    while reached.is_none() && iterations < run.max_iterations {
        if let Err(e) = run.poll(iterations) {
            stop = Err(e);
            break;
        }
        iterations += 1;
        let sample = if run.unit() < p.goal_bias {
            goal
        } else {
            run.uniform_point()
        };
        let (near, _) = tree.nearest(&sample);
        let xn = tree.pos[near as usize];
        let d = dist(xn, sample);
        if d == 0.0 {
            continue;
        }
        let mut new = [
            xn[0] + p.step * (sample[0] - xn[0]) / d,
            xn[1] + p.step * (sample[1] - xn[1]) / d,
        ];
        if !turn_ok(tree.incoming(near), sub(new, xn), cos_turn) {
            rej.count(super::validity::Reject::Turn);
            continue;
        }
        let edge = match run.field.segment(xn, new) {
            Ok(e) => e,
            Err(r) if p.extension == Extension::Partial => {
                match extend::straight(xn, new, run.field.cell_size(), r, |a, b| {
                    run.field.segment(a, b)
                }) {
                    Ok((q, e)) => {
                        new = q;
                        e
                    }
                    Err(r) => {
                        rej.count(r);
                        continue;
                    }
                }
            }
            Err(r) => {
                rej.count(r);
                continue;
            }
        };
        if tree.nearest(&new).1 == 0.0 {
            continue; // already a node there
        }
        let i = tree.add(new, new, near, edge.cost);
        if dist(new, goal) <= p.goal_tolerance {
            if dist(new, goal) == 0.0 {
                reached = Some((i, 0.0));
            } else if !turn_ok(sub(new, xn), sub(goal, new), cos_turn) {
                rej.count(super::validity::Reject::Turn);
            } else {
                match run.field.segment(new, goal) {
                    Ok(e) => reached = Some((i, e.cost)),
                    Err(r) => rej.count(r),
                }
            }
            if reached.is_some() {
                stop = Ok(SamplingStop::GoalReached);
            }
        }
    }
    let mut history = Vec::new();
    let mut first_solution = None;
    let found = reached.map(|(last, goal_edge)| {
        let ms = run.elapsed_ms();
        let cost = tree.cost[last as usize] + goal_edge;
        first_solution = Some((iterations, ms));
        history.push(CostSample {
            iteration: iterations,
            elapsed_ms: ms,
            cost,
        });
        found_from_branch(&tree, last, goal)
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
        guide: None,
    }
}

/// The straight-edged path root -> `last` -> goal (no goal edge when `last` is at
/// the goal).
pub fn found_from_branch<const K: usize>(tree: &Tree<K>, last: u32, goal: [f64; 2]) -> Found {
    let branch = tree.branch(last);
    debug_assert!(tree.parent[branch[0] as usize] == ROOT);
    let mut vertices: Vec<[f64; 2]> = branch.iter().map(|&i| tree.pos[i as usize]).collect();
    if *vertices.last().unwrap() != goal {
        vertices.push(goal);
    }
    let pieces = vertices
        .windows(2)
        .map(|w| Piece::straight(w[0], w[1]))
        .collect();
    Found { vertices, pieces }
}
