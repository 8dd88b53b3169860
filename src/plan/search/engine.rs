//! The engine: [`best_first`] over any [`SearchSpace`], one loop per space,
//! layout and open list, chosen at compile time. A state is expanded at most once;
//! a reversible space's path is walked back from the costs ([`walk_back`]), which
//! the two-sided search uses too.

use super::budget::{Budget, POLL_EVERY, StopReason};
use super::queue::{BucketQueue, HeapQueue, OpenList, RadixQueue};
use super::report::{Outcome, Report};
use super::settle::SettleQueue;
use super::space::{SearchSpace, Visit, each_bit, mask8};
use super::store::{Dense, NO_PARENT, Sparse, Store};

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

/// The states from `from` back to `start` in a reversible space, without parents:
/// some expanded neighbour gave each state its cost, and its own cost plus the
/// (reverse, identical) move's is exactly that cost. Costs fall strictly along the
/// walk (moves cost more than 0), so it ends at the start.
pub(super) fn walk_back<S: SearchSpace>(
    space: &S,
    start: u32,
    from: u32,
    from_cost: f64,
    closed_cost: impl Fn(u32) -> Option<f64>,
    payload_of: impl Fn(u32) -> S::Payload,
) -> Vec<u32> {
    let (mut path, mut cur, mut cost) = (vec![from], from, from_cost);
    while cur != start {
        let mut prev = None;
        space.expand(cur, &payload_of(cur), &mut |j, step, _| {
            if prev.is_none()
                && let Some(gj) = closed_cost(j)
                && gj + step == cost
                && gj < cost
            {
                prev = Some((j, gj));
            }
        });
        let Some((j, gj)) = prev else {
            // Only a space that is not in fact reversible gets here.
            debug_assert!(false, "no predecessor of state {cur}");
            break;
        };
        (cur, cost) = (j, gj);
        path.push(cur);
    }
    path
}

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
    // Compile-time choices: each space gets only its own loop, and the grid's pays
    // for none of the opt-in items.
    let (p, st, b) = (start_payload, settings, budget);
    let radix = settings.consistent && settings.weight == 1.0;
    if !S::SPARSE
        && radix
        && let Some(width) = space.settle_width()
    {
        return run::<S, _, Dense<_>>(space, start, p, st, b, SettleQueue::new(width));
    }
    match (S::SPARSE, radix, space.key_span()) {
        (false, true, Some(span)) => {
            run::<S, _, Dense<_>>(space, start, p, st, b, BucketQueue::new(span))
        }
        (false, true, None) => run::<S, _, Dense<_>>(space, start, p, st, b, RadixQueue::default()),
        (false, false, _) => run::<S, _, Dense<_>>(space, start, p, st, b, HeapQueue::default()),
        (true, true, _) => run::<S, _, Sparse<_>>(space, start, p, st, b, RadixQueue::default()),
        (true, false, _) => run::<S, _, Sparse<_>>(space, start, p, st, b, HeapQueue::default()),
    }
}

/// The engine's visitor for one expansion of `from` (cost `g`): relaxes each move
/// it is offered and queues the states whose cost fell.
struct Relax<'a, S, St, Q> {
    space: &'a S,
    store: &'a mut St,
    open: &'a mut Q,
    from: u32,
    g: f64,
    weight: f64,
    /// GOAL_ON_GENERATION: the goal state and cost that ended the search.
    shot: &'a mut Option<(u32, f64)>,
}

impl<S: SearchSpace, St: Store<S::Payload>, Q: OpenList> Visit<S::Payload> for Relax<'_, S, St, Q> {
    #[inline(always)]
    fn offer(&mut self, next: u32, step: f64, p: S::Payload) {
        self.relax(next, step, p, |space| space.heuristic(next, &p));
    }

    #[inline(always)]
    fn offer_eight(
        &mut self,
        next: &[u32; 8],
        step: &[f64; 8],
        valid: u8,
        p: impl Fn(usize) -> S::Payload,
        h: impl Fn(usize) -> f64,
    ) {
        let better = mask8(|m| self.store.wants(next[m], self.g + step[m]));
        each_bit(valid & better, |m| {
            self.relax(next[m], step[m], p(m), |_| h(m))
        });
    }
}

impl<S: SearchSpace, St: Store<S::Payload>, Q: OpenList> Relax<'_, S, St, Q> {
    #[inline(always)]
    fn relax(&mut self, next: u32, step: f64, p: S::Payload, h: impl FnOnce(&S) -> f64) {
        if S::GOAL_ON_GENERATION && self.shot.is_some() {
            return;
        }
        let cand = self.g + step;
        if self.store.relax(next, cand, self.from, p) {
            if S::GOAL_ON_GENERATION && self.space.is_goal(next) {
                *self.shot = Some((next, cand));
                return;
            }
            self.open
                .push(cand + self.weight * h(self.space), cand, next);
        }
    }
}

fn run<S: SearchSpace, Q: OpenList, St: Store<S::Payload>>(
    space: &S,
    start: u32,
    start_payload: S::Payload,
    settings: Settings,
    budget: &Budget,
    mut open: Q,
) -> Report<S::Payload> {
    let mut store = St::with_states(space.num_states(), !S::REVERSIBLE);
    let w = settings.weight;

    store.seed(start, start_payload);
    open.push(w * space.heuristic(start, &start_payload), 0.0, start);
    let mut expanded: u64 = 0;
    // GOAL_ON_GENERATION: the goal state and cost that ended the search.
    let mut shot: Option<(u32, f64)> = None;
    let path_to = |store: &St, goal: u32, goal_cost: f64| {
        let mut path = if S::REVERSIBLE {
            walk_back(
                space,
                start,
                goal,
                goal_cost,
                |j| store.closed_cost(j),
                |j| store.payload_of(j),
            )
        } else {
            let mut path = vec![goal];
            let mut cur = goal;
            while store.parent(cur) != NO_PARENT {
                cur = store.parent(cur);
                path.push(cur);
            }
            path
        };
        path.reverse();
        path
    };

    let outcome = loop {
        let Some(state) = open.pop() else {
            break Outcome::Exhausted;
        };
        let Some((slot, gs)) = store.live(state) else {
            continue; // stale entry
        };
        if gs > space.cost_cutoff() {
            // In key order nothing cheaper is left; otherwise only this one is
            // past the bound (nothing beyond it is expanded, so the list drains).
            if Q::IN_ORDER {
                break Outcome::Exhausted;
            }
            continue;
        }
        if space.is_goal(state) {
            break Outcome::Found {
                path: path_to(&store, state, gs),
                cost: gs,
            };
        }
        store.close(slot);
        if S::PRUNES && space.pruned(state, gs) {
            continue;
        }
        // Two ahead as well: about one pop in two is a stale entry, so the next
        // state expanded is often the one after the next entry (4096^2: 4-9 %).
        for next in [open.peek2(), open.peek()].into_iter().flatten() {
            store.prefetch(next);
            space.prefetch(next);
            space.prefetch_records(next, |s| store.prefetch(s));
        }
        expanded += 1;
        if expanded.is_multiple_of(POLL_EVERY) {
            budget.progress.set(expanded);
            if let Some(r) = budget.interruption() {
                break Outcome::Stopped(r);
            }
        }
        if budget.max_expansions.is_some_and(|m| expanded > m) {
            break Outcome::Stopped(StopReason::ExpansionLimit);
        }
        let here = store.payload_at(slot);
        space.expand_into(
            state,
            &here,
            &mut Relax {
                space,
                store: &mut store,
                open: &mut open,
                from: state,
                g: gs,
                weight: w,
                shot: &mut shot,
            },
        );
        if S::GOAL_ON_GENERATION
            && let Some((goal, cost)) = shot
        {
            break Outcome::Found {
                path: path_to(&store, goal, cost),
                cost,
            };
        }
    };
    budget.progress.set(expanded);
    Report {
        outcome,
        expanded,
        book: store.into_book(),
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

    /// The same line in the sparse layout, carrying the predecessor as payload.
    struct SparseLine(Line);
    impl SearchSpace for SparseLine {
        type Payload = u32;
        fn num_states(&self) -> usize {
            self.0.num_states()
        }
        fn heuristic(&self, _: u32, _: &u32) -> f64 {
            0.0
        }
        fn is_goal(&self, s: u32) -> bool {
            self.0.is_goal(s)
        }
        fn expand(&self, s: u32, _: &u32, emit: &mut impl FnMut(u32, f64, u32)) {
            self.0.expand(s, &(), &mut |n, c, ()| emit(n, c, s));
        }
        const SPARSE: bool = true;
    }

    #[test]
    fn sparse_layout_finds_the_same_paths_and_keeps_their_payloads() {
        let b = Budget::default();
        for (jump, path, cost) in [(3.5, vec![0, 4], 3.5), (9.0, vec![0, 1, 2, 3, 4], 4.0)] {
            for settings in [
                Settings::default(),
                Settings {
                    weight: 1.0,
                    consistent: false,
                },
            ] {
                let r = best_first(&SparseLine(Line { n: 5, jump }), 0, 7, settings, &b);
                assert_eq!(
                    r.outcome,
                    Outcome::Found {
                        path: path.clone(),
                        cost
                    }
                );
                // Start keeps its own payload; every other state names its parent.
                let mut want = vec![7];
                want.extend(path.windows(2).map(|w| w[0]));
                assert_eq!(r.path_payloads(), want);
                assert_eq!(r.reached_count(), 5);
                assert_eq!(r.g(3), 3.0);
                assert!(r.closed(0) && !r.closed(4));
                assert_eq!(r.payload(2), Some(1));
            }
        }
        // Many states, so the table grows several times.
        let n = 20_000;
        let r = best_first(
            &SparseLine(Line { n, jump: 1e9 }),
            0,
            0,
            Settings::default(),
            &b,
        );
        let d = best_first(&Line { n, jump: 1e9 }, 0, (), Settings::default(), &b);
        assert_eq!(r.outcome, d.outcome);
        assert_eq!(r.closed_count(), d.closed_count());
        for s in [0, 1, 777, n - 2] {
            assert_eq!(r.g(s), d.g(s));
        }
        assert_eq!(d.g(n - 1), (n - 1) as f64);
    }

    /// The line, taking the goal the moment it gets a cost.
    struct EagerLine(Line);
    impl SearchSpace for EagerLine {
        type Payload = ();
        fn num_states(&self) -> usize {
            self.0.num_states()
        }
        fn heuristic(&self, _: u32, _: &()) -> f64 {
            0.0
        }
        fn is_goal(&self, s: u32) -> bool {
            self.0.is_goal(s)
        }
        fn expand(&self, s: u32, _: &(), emit: &mut impl FnMut(u32, f64, ())) {
            self.0.expand(s, &(), emit);
        }
        const GOAL_ON_GENERATION: bool = true;
    }

    #[test]
    fn eager_goals_end_the_search_at_the_first_shot() {
        let b = Budget::default();
        // The shortcut 0 -> 4 costs 9, the line 4: plain A* waits for the line,
        // an eager search takes the shortcut it saw first, after one expansion.
        let r = best_first(
            &EagerLine(Line { n: 5, jump: 9.0 }),
            0,
            (),
            Settings::default(),
            &b,
        );
        assert_eq!(
            r.outcome,
            Outcome::Found {
                path: vec![0, 4],
                cost: 9.0
            }
        );
        assert_eq!(r.expanded, 1);
    }
}
