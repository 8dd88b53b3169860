//! RRT* (Karaman & Frazzoli 2011) and, with `informed`, Informed RRT* (Gammell et al.
//! 2014), on the thesis's RRT limits.
//!
//! Each iteration steers from the nearest node by at most one step (cut back to its
//! valid part when it breaks a limit part way, `planner.extension`), chooses the
//! cheapest valid parent among its neighbours, then rewires those neighbours through
//! the new node where that is cheaper. The neighbours (`planner.rewiring`) are by
//! default the `k = ceil(k_rrt ln(n + 1))` nearest nodes, `k_rrt = 1.1 e (1 + 1/d)`,
//! as OMPL's RRT* has them; with `radius`, the nodes within
//! `r = min(step, gamma * (ln n / n)^(1/2))`, `gamma` 1.1 x the bound of Karaman &
//! Frazzoli, `2 (1 + 1/d)^(1/d) (mu_free / zeta_d)^(1/d)` with d = 2 and mu_free the
//! area of the traversable cells. The run is anytime: it keeps improving until
//! `max_iterations` or the time limit, and records each improvement of the best cost.
//!
//! The turn limit is kept as an invariant of the whole tree: a parent is chosen only
//! if the turn at it stays within `max_turn_deg`, and a node is rewired only if the
//! turns into all of its children (and to the goal, if it is the goal's parent) stay
//! within it. So the best cost never increases and every branch is a valid path.
//!
//! Candidate parents and rewires are screened by a lower bound before any edge is
//! traced: the cost at the node plus the straight 3-D distance between the endpoints
//! (no edge along the ground is shorter, and the normal term is never negative).

use super::run::{LoopResult, Run, dist, sub};
use super::setup::{SamplingParams, k_nearest};
use super::stats::{CostSample, SamplingStop};
use super::tree::{ROOT, Tree};
use super::validity::{Field, Reject, Rejections, Trace, turn_ok};
use super::{extend, informed};
use crate::plan::request::{Extension, Rewiring};

/// A candidate parent: node, lower bound of the cost through it, its traced edge.
type Candidate = (u32, f64, Option<Trace>);

/// The nodes tried as parents of `new` and rewired through it (nearest first).
fn neighbours(tree: &Tree<2>, new: [f64; 2], gamma: f64, p: &SamplingParams) -> Vec<(f64, u32)> {
    match p.rewiring {
        Rewiring::KNearest => tree.nearest_n(&new, k_nearest(tree.len())),
        Rewiring::Radius => {
            let n = (tree.len() + 1) as f64;
            tree.within(&new, p.step.min(gamma * (n.ln() / n).sqrt()))
        }
    }
}

/// The cheapest valid parent of `new` among `near` (the nearest node) and
/// `near_set`, screened by the lower bound cost + 3-D distance, as (parent, edge
/// cost, total); and why the nearest node's edge was refused, if it was. The traces
/// are left in `scratch` for rewiring.
#[allow(clippy::too_many_arguments)]
fn choose_parent(
    field: &Field,
    tree: &Tree<2>,
    zs: &[f64],
    new: [f64; 2],
    z_new: f64,
    near: u32,
    near_set: &[(f64, u32)],
    scratch: &mut Vec<Candidate>,
    cos_turn: f64,
) -> (Option<(u32, f64, f64)>, Option<Reject>) {
    let lb = |d2: f64, za: f64, zb: f64| (d2 + (zb - za) * (zb - za)).sqrt();
    scratch.clear();
    let d2n = dist(tree.pos[near as usize], new).powi(2);
    scratch.push((
        near,
        tree.cost[near as usize] + lb(d2n, zs[near as usize], z_new),
        None,
    ));
    for &(d2, c) in near_set {
        if c != near {
            scratch.push((
                c,
                tree.cost[c as usize] + lb(d2, zs[c as usize], z_new),
                None,
            ));
        }
    }
    scratch.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
    let mut chosen: Option<(u32, f64, f64)> = None;
    let mut near_reason = None;
    for s in scratch.iter_mut() {
        if chosen.is_some_and(|c| s.1 >= c.2) {
            break;
        }
        let pc = tree.pos[s.0 as usize];
        if !turn_ok(tree.incoming(s.0), sub(new, pc), cos_turn) {
            if s.0 == near {
                near_reason = Some(Reject::Turn);
            }
            continue;
        }
        match field.segment(pc, new) {
            Ok(e) => {
                s.2 = Some(e);
                let c = tree.cost[s.0 as usize] + e.cost;
                if chosen.is_none_or(|b| c < b.2) {
                    chosen = Some((s.0, e.cost, c));
                }
            }
            Err(r) if s.0 == near => near_reason = Some(r),
            Err(_) => {}
        }
    }
    (chosen, near_reason)
}

/// A node within the goal tolerance that has a valid edge to the goal.
struct GoalLink {
    node: u32,
    /// Cost of the edge to the goal (0 when the node is at the goal).
    edge: f64,
}

pub fn run(run: &mut Run, informed: bool) -> LoopResult {
    let p = run.params;
    let cos_turn = p.cos_max_turn();
    let (start, goal) = (run.start, run.goal);
    let mut tree: Tree<2> = Tree::new(start, start);
    let mut children: Vec<Vec<u32>> = vec![Vec::new()];
    // Heights of the nodes, for the lower bound.
    let mut zs: Vec<f64> = vec![run.field.height(start).unwrap_or(0.0)];
    let lb = |d2: f64, za: f64, zb: f64| (d2 + (zb - za) * (zb - za)).sqrt();
    let mut rej = Rejections::default();
    let mut links: Vec<GoalLink> = Vec::new();
    // (goal parent, its goal edge cost, total cost).
    let mut best: Option<(u32, f64, f64)> = None;
    let mut history: Vec<CostSample> = Vec::new();
    let mut first_solution = None;
    let gamma = 1.1 * 2.0 * 1.5f64.sqrt() * (run.field.free_area() / std::f64::consts::PI).sqrt();
    let mut iterations = 0;
    let mut stop = Ok(SamplingStop::IterationLimit);
    if dist(start, goal) == 0.0 {
        links.push(GoalLink { node: 0, edge: 0.0 });
    }
    let mut scratch: Vec<Candidate> = Vec::new();
    let cell = run.field.cell_size();
    loop {
        // Best path after the previous iteration (and before the first).
        if !links.is_empty() {
            let mut cand = best;
            for l in &links {
                let c = tree.cost[l.node as usize] + l.edge;
                if cand.is_some_and(|b| c >= b.2) {
                    continue;
                }
                let pos = tree.pos[l.node as usize];
                if l.edge > 0.0 && !turn_ok(tree.incoming(l.node), sub(goal, pos), cos_turn) {
                    continue;
                }
                cand = Some((l.node, l.edge, c));
            }
            if cand != best {
                let c = cand.unwrap();
                let ms = run.elapsed_ms();
                if best.is_none() {
                    first_solution = Some((iterations, ms));
                }
                let last = history
                    .last()
                    .map_or(f64::INFINITY, |h: &CostSample| h.cost);
                if c.2 < last * (1.0 - 1e-9) {
                    history.push(CostSample {
                        iteration: iterations,
                        elapsed_ms: ms,
                        cost: c.2,
                    });
                }
                best = cand;
            }
        }
        if iterations >= run.max_iterations {
            break;
        }
        if best.is_some_and(|b| b.2 == 0.0) {
            stop = Ok(SamplingStop::GoalReached); // start == goal: nothing to improve
            break;
        }
        if let Err(e) = run.poll(iterations) {
            stop = Err(e);
            break;
        }
        iterations += 1;
        let sample = match best {
            None if run.unit() < p.goal_bias => goal,
            Some((_, _, c_best)) if informed => informed::sample(run, c_best),
            _ => run.uniform_point(),
        };
        let (near, _) = tree.nearest(&sample);
        let xn = tree.pos[near as usize];
        let d = dist(xn, sample);
        if d == 0.0 {
            continue;
        }
        let mut new = if d <= p.step {
            sample
        } else {
            [
                xn[0] + p.step * (sample[0] - xn[0]) / d,
                xn[1] + p.step * (sample[1] - xn[1]) / d,
            ]
        };
        if tree.nearest(&new).1 == 0.0 {
            continue;
        }
        // Choose the parent: the cheapest valid edge among the neighbours and the
        // nearest node. If none works and the nearest's edge broke a limit part way,
        // the extension is cut back to its valid part and the parent chosen again.
        let attempt = |new: [f64; 2], scratch: &mut Vec<Candidate>| {
            let near_set = neighbours(&tree, new, gamma, p);
            let z_new = run.field.height(new).unwrap_or(0.0);
            let (chosen, reason) = choose_parent(
                &run.field, &tree, &zs, new, z_new, near, &near_set, scratch, cos_turn,
            );
            (near_set, z_new, chosen, reason)
        };
        let (mut near_set, mut z_new, mut chosen, near_reason) = attempt(new, &mut scratch);
        if chosen.is_none()
            && p.extension == Extension::Partial
            && let Some(reason) = near_reason
            && let Ok((q, _)) =
                extend::straight(xn, new, cell, reason, |a, b| run.field.segment(a, b))
            && tree.nearest(&q).1 > 0.0
        {
            new = q;
            (near_set, z_new, chosen, _) = attempt(new, &mut scratch);
        }
        let Some((parent, parent_edge, _)) = chosen else {
            rej.count(near_reason.unwrap_or(Reject::Turn));
            continue;
        };
        let i = tree.add(new, new, parent, parent_edge);
        zs.push(z_new);
        children[parent as usize].push(i);
        children.push(Vec::new());
        // Rewire the neighbours through the new node where that is cheaper.
        let in_dir = sub(new, tree.pos[parent as usize]);
        let mut stack: Vec<u32> = Vec::new();
        for &(d2, m) in &near_set {
            if m == parent
                || m == 0
                || tree.cost[i as usize] + lb(d2, z_new, zs[m as usize]) >= tree.cost[m as usize]
            {
                continue;
            }
            let pm = tree.pos[m as usize];
            let out = sub(pm, new);
            if !turn_ok(in_dir, out, cos_turn)
                || children[m as usize]
                    .iter()
                    .any(|&ch| !turn_ok(out, sub(tree.pos[ch as usize], pm), cos_turn))
                || best.is_some_and(|b| {
                    b.0 == m && b.1 > 0.0 && !turn_ok(out, sub(goal, pm), cos_turn)
                })
            {
                continue;
            }
            let traced = scratch.iter().find(|s| s.0 == m).and_then(|s| s.2);
            let e = match traced {
                Some(e) => e,
                None => match run.field.segment(new, pm) {
                    Ok(e) => e,
                    Err(_) => continue,
                },
            };
            let c = tree.cost[i as usize] + e.cost;
            if c >= tree.cost[m as usize] {
                continue;
            }
            let old = tree.parent[m as usize] as usize;
            let k = children[old].iter().position(|&x| x == m).unwrap();
            children[old].swap_remove(k);
            children[i as usize].push(m);
            tree.reparent(m, i, e.cost);
            stack.clear();
            stack.push(m);
            while let Some(x) = stack.pop() {
                for &ch in &children[x as usize] {
                    tree.refresh_cost(ch);
                    stack.push(ch);
                }
            }
        }
        // A new way to the goal?
        let dg = dist(new, goal);
        if dg == 0.0 {
            links.push(GoalLink { node: i, edge: 0.0 });
        } else if dg <= p.goal_tolerance {
            if !turn_ok(in_dir, sub(goal, new), cos_turn) {
                rej.count(Reject::Turn);
            } else {
                match run.field.segment(new, goal) {
                    Ok(e) => links.push(GoalLink {
                        node: i,
                        edge: e.cost,
                    }),
                    Err(r) => rej.count(r),
                }
            }
        }
    }
    let found = best.map(|(node, _, _)| super::rrt::found_from_branch(&tree, node, goal));
    debug_assert!(tree.parent[0] == ROOT);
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
