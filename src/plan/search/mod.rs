//! One best-first search engine. Node types plug in through [`SearchSpace`]: the
//! grid of `reference-v1` today, SE(2) poses later. States are dense indices, so
//! the engine keeps its bookkeeping in flat arrays (g, parent, state) sized once
//! per search: nothing is hashed or allocated per expansion.

pub mod queue;

use queue::{HeapQueue, OpenList, RadixQueue};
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
    g: Vec<f64>,
    payload: Vec<P>,
    state: Vec<u8>,
}

const UNSEEN: u8 = 0;
const OPEN: u8 = 1;
const CLOSED: u8 = 2;

impl<P: Copy> Report<P> {
    /// Best known cost of a state (`INFINITY` where never reached).
    pub fn g(&self, s: u32) -> f64 {
        if self.state[s as usize] == UNSEEN {
            f64::INFINITY
        } else {
            self.g[s as usize]
        }
    }
    /// Payload stored with a reached state's best cost.
    pub fn payload(&self, s: u32) -> Option<P> {
        (self.state[s as usize] != UNSEEN).then(|| self.payload[s as usize])
    }
    /// Whether a state was expanded.
    pub fn closed(&self, s: u32) -> bool {
        self.state[s as usize] == CLOSED
    }
    /// Number of expanded states.
    pub fn closed_count(&self) -> usize {
        self.state.iter().filter(|&&x| x == CLOSED).count()
    }
}

/// Search settings that are not part of the space.
#[derive(Debug, Clone, Copy)]
pub struct Settings {
    /// Heuristic weight w >= 1 (weighted A*: cost <= w * optimal with a consistent h).
    pub weight: f64,
    /// The heuristic is consistent (h(a) <= c(a, b) + h(b)), so with weight 1 the
    /// keys taken off the open list never decrease and the radix heap applies.
    pub consistent: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            weight: 1.0,
            consistent: true,
        }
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
    if settings.consistent && settings.weight == 1.0 {
        run(
            space,
            start,
            start_payload,
            settings,
            budget,
            RadixQueue::default(),
        )
    } else {
        run(
            space,
            start,
            start_payload,
            settings,
            budget,
            HeapQueue::default(),
        )
    }
}

fn run<S: SearchSpace, Q: OpenList>(
    space: &S,
    start: u32,
    start_payload: S::Payload,
    settings: Settings,
    budget: &Budget,
    mut open: Q,
) -> Report<S::Payload> {
    let n = space.num_states();
    // All zero-initialised, so the allocator hands out untouched pages and a search
    // that stays in a corridor of a large map only pays for the pages it touches.
    // `g` and `parent` are meaningful only where `state` is not UNSEEN.
    let mut g = vec![0.0f64; n];
    let mut parent = vec![0u32; n];
    let mut state_of = vec![UNSEEN; n];
    let mut payload = vec![S::Payload::default(); n];
    let w = settings.weight;

    g[start as usize] = 0.0;
    parent[start as usize] = NO_PARENT;
    state_of[start as usize] = OPEN;
    payload[start as usize] = start_payload;
    open.push(w * space.heuristic(start, &start_payload), 0.0, start);
    let mut expanded: u64 = 0;

    let outcome = loop {
        let Some((gs, state)) = open.pop() else {
            break Outcome::Exhausted;
        };
        let si = state as usize;
        if state_of[si] == CLOSED || gs > g[si] {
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
        state_of[si] = CLOSED;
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
            let seen = state_of[ni];
            if seen == CLOSED {
                return;
            }
            let cand = gs + step;
            if seen == UNSEEN || cand < g[ni] {
                state_of[ni] = OPEN;
                g[ni] = cand;
                parent[ni] = state;
                payload[ni] = p;
                open.push(cand + w * space.heuristic(next, &p), cand, next);
            }
        });
    };
    budget.progress.set(expanded);
    Report {
        outcome,
        expanded,
        g,
        payload,
        state: state_of,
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
