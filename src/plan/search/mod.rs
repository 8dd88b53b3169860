//! One best-first search engine. Node types plug in through [`SearchSpace`]: the
//! grid of `reference-v1` today, SE(2) poses later. States are dense indices, so
//! the engine keeps its bookkeeping in flat arrays (g, parent, closed) sized once
//! per search: nothing is hashed or allocated per expansion.

use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering as AtomicOrdering};
use std::time::Instant;

/// A state space the engine can search. `Payload` is per-state data that the space
/// needs back when the state is expanded (a continuous pose for SE(2) bins); the
/// engine stores it when a state's cost improves. The grid uses `()`.
pub trait SearchSpace {
    type Payload: Copy + Default;

    /// Number of states; valid states are `0..num_states()`.
    fn num_states(&self) -> usize;

    /// Estimated cost to the goal (0 for Dijkstra).
    fn heuristic(&self, state: u32, payload: &Self::Payload) -> f64;

    fn is_goal(&self, state: u32) -> bool;

    /// Calls `emit(next, step_cost, payload)` for every successor of `state`.
    fn expand(
        &self,
        state: u32,
        payload: &Self::Payload,
        emit: &mut impl FnMut(u32, f64, Self::Payload),
    );
}

/// Shared flag that stops a search (and anything else that polls it) early.
#[derive(Debug, Clone, Default)]
pub struct CancelToken(Arc<AtomicBool>);

impl CancelToken {
    pub fn new() -> Self {
        Self::default()
    }
    pub fn cancel(&self) {
        self.0.store(true, AtomicOrdering::Relaxed);
    }
    pub fn is_cancelled(&self) -> bool {
        self.0.load(AtomicOrdering::Relaxed)
    }
}

/// Expansion count that a search publishes while it runs, for progress reports.
#[derive(Debug, Clone, Default)]
pub struct Progress(Arc<AtomicU64>);

impl Progress {
    pub fn get(&self) -> u64 {
        self.0.load(AtomicOrdering::Relaxed)
    }
    pub(crate) fn set(&self, n: u64) {
        self.0.store(n, AtomicOrdering::Relaxed);
    }
}

/// Limits and hooks for one search.
#[derive(Debug, Clone, Default)]
pub struct Budget {
    /// Stop after this many expansions.
    pub max_expansions: Option<u64>,
    /// Stop at this instant.
    pub deadline: Option<Instant>,
    pub cancel: CancelToken,
    pub progress: Progress,
}

/// How often (in expansions) the budget and progress are looked at.
const POLL_EVERY: u64 = 1024;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    Cancelled,
    Deadline,
    ExpansionLimit,
}

/// How a search ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// A goal state was taken off the queue: `path` runs start to goal.
    Found { path: Vec<u32>, cost: f64 },
    /// The queue ran dry: no goal is reachable.
    Exhausted,
    /// The budget ran out first.
    Stopped(StopReason),
}

/// The outcome plus the search's bookkeeping, for explaining failures.
#[derive(Debug)]
pub struct Report<P> {
    pub outcome: Outcome,
    pub expanded: u64,
    /// Best known cost per state (`INFINITY` where never reached).
    pub g: Vec<f64>,
    /// Payload stored with each state's best cost.
    pub payload: Vec<P>,
}

/// Search settings that are not part of the space.
#[derive(Debug, Clone, Copy)]
pub struct Settings {
    /// Heuristic weight w >= 1 (weighted A*: cost <= w * optimal with a consistent h).
    pub weight: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Self { weight: 1.0 }
    }
}

#[derive(Clone, Copy)]
struct Entry {
    f: f64,
    g: f64,
    state: u32,
}

impl PartialEq for Entry {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Entry {
    /// Max-heap order: smallest f first; among equal f the larger g (deeper) first,
    /// which cuts expansions on open ground without touching optimality.
    fn cmp(&self, o: &Self) -> Ordering {
        o.f.total_cmp(&self.f)
            .then_with(|| self.g.total_cmp(&o.g))
            .then_with(|| o.state.cmp(&self.state))
    }
}

const NO_PARENT: u32 = u32::MAX;

/// Best-first search from `start`: A* when the space has a heuristic, Dijkstra when
/// it returns 0, weighted A* with `settings.weight > 1`. A state is expanded at most
/// once (closed set), which keeps A* optimal under a consistent heuristic.
pub fn best_first<S: SearchSpace>(
    space: &S,
    start: u32,
    start_payload: S::Payload,
    settings: Settings,
    budget: &Budget,
) -> Report<S::Payload> {
    let n = space.num_states();
    let mut g = vec![f64::INFINITY; n];
    let mut parent = vec![NO_PARENT; n];
    let mut closed = vec![false; n];
    let mut payload = vec![S::Payload::default(); n];
    let mut open = BinaryHeap::new();
    let w = settings.weight;

    g[start as usize] = 0.0;
    payload[start as usize] = start_payload;
    open.push(Entry {
        f: w * space.heuristic(start, &start_payload),
        g: 0.0,
        state: start,
    });
    let mut expanded: u64 = 0;

    let outcome = loop {
        let Some(Entry { g: gs, state, .. }) = open.pop() else {
            break Outcome::Exhausted;
        };
        let si = state as usize;
        if closed[si] || gs > g[si] {
            continue; // stale entry
        }
        if space.is_goal(state) {
            let mut path = vec![state];
            let mut cur = state;
            while parent[cur as usize] != NO_PARENT {
                cur = parent[cur as usize];
                path.push(cur);
            }
            path.reverse();
            break Outcome::Found { path, cost: gs };
        }
        closed[si] = true;
        expanded += 1;
        if expanded.is_multiple_of(POLL_EVERY) {
            budget.progress.set(expanded);
            if budget.cancel.is_cancelled() {
                break Outcome::Stopped(StopReason::Cancelled);
            }
            if budget.deadline.is_some_and(|d| Instant::now() >= d) {
                break Outcome::Stopped(StopReason::Deadline);
            }
        }
        if budget.max_expansions.is_some_and(|m| expanded > m) {
            break Outcome::Stopped(StopReason::ExpansionLimit);
        }
        let here = payload[si];
        space.expand(state, &here, &mut |next, step, p| {
            let ni = next as usize;
            if closed[ni] {
                return;
            }
            let cand = gs + step;
            if cand < g[ni] {
                g[ni] = cand;
                parent[ni] = state;
                payload[ni] = p;
                open.push(Entry {
                    f: cand + w * space.heuristic(next, &p),
                    g: cand,
                    state: next,
                });
            }
        });
    };
    budget.progress.set(expanded);
    Report {
        outcome,
        expanded,
        g,
        payload,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A line of states 0..n with unit steps and a shortcut 0 -> n-1 of cost `jump`.
    struct Line {
        n: u32,
        jump: f64,
    }
    impl SearchSpace for Line {
        type Payload = ();
        fn num_states(&self) -> usize {
            self.n as usize
        }
        fn heuristic(&self, _: u32, _: &()) -> f64 {
            0.0
        }
        fn is_goal(&self, s: u32) -> bool {
            s == self.n - 1
        }
        fn expand(&self, s: u32, _: &(), emit: &mut impl FnMut(u32, f64, ())) {
            if s + 1 < self.n {
                emit(s + 1, 1.0, ());
            }
            if s == 0 {
                emit(self.n - 1, self.jump, ());
            }
        }
    }

    #[test]
    fn finds_the_cheaper_of_two_routes() {
        let b = Budget::default();
        let r = best_first(&Line { n: 5, jump: 3.5 }, 0, (), Settings::default(), &b);
        assert_eq!(
            r.outcome,
            Outcome::Found {
                path: vec![0, 4],
                cost: 3.5
            }
        );
        let r = best_first(&Line { n: 5, jump: 9.0 }, 0, (), Settings::default(), &b);
        assert_eq!(
            r.outcome,
            Outcome::Found {
                path: vec![0, 1, 2, 3, 4],
                cost: 4.0
            }
        );
    }

    #[test]
    fn honours_cancellation_and_expansion_limits() {
        let b = Budget {
            max_expansions: Some(2),
            ..Budget::default()
        };
        let r = best_first(&Line { n: 50, jump: 99.0 }, 0, (), Settings::default(), &b);
        assert_eq!(r.outcome, Outcome::Stopped(StopReason::ExpansionLimit));
        let b = Budget::default();
        b.cancel.cancel();
        let r = best_first(&Line { n: 5000, jump: 1e9 }, 0, (), Settings::default(), &b);
        assert_eq!(r.outcome, Outcome::Stopped(StopReason::Cancelled));
    }
}
