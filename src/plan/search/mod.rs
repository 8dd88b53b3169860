//! One best-first search engine. Node types plug in through [`SearchSpace`]: the
//! grid of `reference-v1` and the SE(2) bins of Hybrid-A* (`plan::hybrid`). States
//! are dense indices, so the engine keeps its bookkeeping in flat arrays (a word of
//! cost and open/closed flag, and a parent unless the space is reversible) sized
//! once per search: nothing is hashed or allocated per expansion. A
//! space whose searches touch only a sliver of its states (SE(2): cells x heading
//! bins) opts into the sparse layout instead, an open-addressing table over the
//! reached states only, see [`SearchSpace::SPARSE`].

pub mod bidir;
mod budget;
pub mod queue;
mod space;
mod words;

use budget::POLL_EVERY;
pub use budget::{Budget, CancelToken, Progress, StopReason};
use queue::{BucketQueue, HeapQueue, OpenList, RadixQueue};
use space::each_bit;
pub(crate) use space::{EveryMove, mask8, prefetch};
pub use space::{SearchSpace, Visit};
use words::{CLOSED_BIT, Words, improves, rec_g};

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
    book: Book<P>,
}

/// What the store kept, in either layout.
#[derive(Debug)]
enum Book<P> {
    Dense {
        rec: Words,
        payload: Vec<P>,
        start: u32,
    },
    Sparse(Sparse<P>),
}

const OPEN: u8 = 1;
const CLOSED: u8 = 2;

impl<P: Copy + Default> Report<P> {
    /// Best known cost of a state (`INFINITY` where never reached).
    pub fn g(&self, s: u32) -> f64 {
        match &self.book {
            Book::Dense { rec, start, .. } => match rec[s as usize] {
                0 if s != *start => f64::INFINITY,
                w => rec_g(w),
            },
            Book::Sparse(t) => t.find(s).map_or(f64::INFINITY, |k| t.nodes[k].g),
        }
    }
    /// Payload stored with a reached state's best cost.
    pub fn payload(&self, s: u32) -> Option<P> {
        match &self.book {
            Book::Dense {
                rec,
                payload,
                start,
            } => (rec[s as usize] != 0 || s == *start).then(|| payload[s as usize]),
            Book::Sparse(t) => t.find(s).map(|k| t.nodes[k].payload),
        }
    }
    /// Whether a state was expanded.
    pub fn closed(&self, s: u32) -> bool {
        match &self.book {
            Book::Dense { rec, .. } => rec[s as usize] & CLOSED_BIT != 0,
            Book::Sparse(t) => t.find(s).is_some_and(|k| t.nodes[k].state == CLOSED),
        }
    }
    /// Number of expanded states.
    pub fn closed_count(&self) -> usize {
        match &self.book {
            Book::Dense { rec, .. } => rec.iter().filter(|&&w| w & CLOSED_BIT != 0).count(),
            Book::Sparse(t) => t.nodes.iter().filter(|n| n.state == CLOSED).count(),
        }
    }
    /// Number of states that were given a cost at least once.
    pub fn reached_count(&self) -> usize {
        match &self.book {
            Book::Dense { rec, start, .. } => {
                let seen = rec.iter().filter(|&&w| w != 0).count();
                // The start is reached even while its word still reads 0 (open, cost 0).
                seen + usize::from(rec[*start as usize] == 0)
            }
            Book::Sparse(t) => t.nodes.len(),
        }
    }
    /// The payloads of `Outcome::Found`'s path, in path order (empty otherwise).
    pub fn path_payloads(&self) -> Vec<P> {
        match &self.outcome {
            Outcome::Found { path, .. } => path
                .iter()
                .map(|&s| self.payload(s).unwrap_or_default())
                .collect(),
            _ => Vec::new(),
        }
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

/// Per-state bookkeeping of one search: g, parent, state byte and payload. `Slot`
/// is where a state's record lives (its index in the dense layout).
trait Store<P: Copy + Default> {
    /// Room for `n` states; parents are recorded only with `keep_parents`.
    fn with_states(n: usize, keep_parents: bool) -> Self;
    /// Records the start: cost 0, no parent, open.
    fn seed(&mut self, s: u32, payload: P);
    /// The record of `s` and its best cost, unless `s` is closed (a stale entry:
    /// the state was expanded from a cheaper entry already).
    fn live(&self, s: u32) -> Option<(usize, f64)>;
    fn close(&mut self, slot: usize);
    fn payload_at(&self, slot: usize) -> P;
    fn parent(&self, s: u32) -> u32;
    /// Cost of `s` if it has been expanded.
    fn closed_cost(&self, s: u32) -> Option<f64>;
    /// Payload recorded with the best cost of `s` (default where never reached).
    fn payload_of(&self, s: u32) -> P;
    /// Records `g` for `s` unless `s` is closed or already has a cost <= `g`. True
    /// when recorded.
    fn relax(&mut self, s: u32, g: f64, parent: u32, payload: P) -> bool;
    /// False only where [`Store::relax`] with cost `g` would refuse.
    #[inline(always)]
    fn wants(&self, _s: u32, _g: f64) -> bool {
        true
    }
    fn into_book(self) -> Book<P>;
    /// See [`SearchSpace::prefetch`].
    #[inline(always)]
    fn prefetch(&self, _s: u32) {}
}

/// Flat arrays over all states: the grid's layout, where most states get reached.
struct Dense<P> {
    /// Cost and open/closed flag, see [`CLOSED_BIT`].
    rec: Words,
    /// Empty when the space is [`SearchSpace::REVERSIBLE`].
    parent: Vec<u32>,
    payload: Vec<P>,
    start: u32,
}

impl<P: Copy + Default> Store<P> for Dense<P> {
    fn with_states(n: usize, keep_parents: bool) -> Self {
        // All zero-initialised, so the allocator hands out untouched pages and a
        // search that stays in a corridor of a large map only pays for the pages it
        // touches. `parent` is meaningful only where `rec` is not 0.
        Self {
            rec: Words::zeroed(n),
            parent: if keep_parents {
                crate::hugepages::zeroed(n)
            } else {
                Vec::new()
            },
            payload: vec![P::default(); n],
            start: NO_PARENT,
        }
    }
    #[inline]
    fn seed(&mut self, s: u32, payload: P) {
        let i = s as usize;
        self.rec.set(i, 0);
        if let Some(p) = self.parent.get_mut(i) {
            *p = NO_PARENT;
        }
        self.payload[i] = payload;
        self.start = s;
    }
    #[inline]
    fn live(&self, s: u32) -> Option<(usize, f64)> {
        let i = s as usize;
        let w = self.rec[i];
        // Only reached states are ever queued, so 0 here is the open start.
        (w & CLOSED_BIT == 0).then(|| (i, f64::from_bits(w)))
    }
    #[inline]
    fn close(&mut self, slot: usize) {
        // Its page is marked already: the state was seeded or relaxed.
        self.rec.buf[slot] |= CLOSED_BIT;
    }
    #[inline]
    fn payload_at(&self, slot: usize) -> P {
        self.payload[slot]
    }
    #[inline]
    fn parent(&self, s: u32) -> u32 {
        self.parent.get(s as usize).copied().unwrap_or(NO_PARENT)
    }
    fn closed_cost(&self, s: u32) -> Option<f64> {
        let w = self.rec[s as usize];
        (w & CLOSED_BIT != 0).then(|| rec_g(w))
    }
    fn payload_of(&self, s: u32) -> P {
        self.payload[s as usize]
    }
    #[inline]
    fn relax(&mut self, s: u32, g: f64, parent: u32, payload: P) -> bool {
        let i = s as usize;
        if !improves(self.rec[i], g) {
            return false;
        }
        self.rec.set(i, g.to_bits());
        if let Some(p) = self.parent.get_mut(i) {
            *p = parent;
        }
        self.payload[i] = payload;
        true
    }
    #[inline(always)]
    fn wants(&self, s: u32, g: f64) -> bool {
        improves(self.rec[s as usize], g)
    }
    #[inline(always)]
    fn prefetch(&self, s: u32) {
        prefetch(&self.rec, s as usize);
    }
    fn into_book(self) -> Book<P> {
        Book::Dense {
            rec: self.rec,
            payload: self.payload,
            start: self.start,
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct SparseNode<P> {
    id: u32,
    state: u8,
    parent: u32,
    g: f64,
    payload: P,
}

/// Reached states only: `nodes` in order of first reach, and an open-addressing
/// table (linear probing, at most half full) from state to index in `nodes`.
#[derive(Debug)]
struct Sparse<P> {
    keys: Vec<u32>,
    index: Vec<u32>,
    mask: usize,
    nodes: Vec<SparseNode<P>>,
}

/// Empty table slot (no state is `u32::MAX`: that is `NO_PARENT`).
const EMPTY: u32 = u32::MAX;

impl<P: Copy + Default> Sparse<P> {
    #[inline]
    fn home(&self, s: u32) -> usize {
        // Fibonacci hashing: consecutive states (neighbouring bins) spread out.
        (s.wrapping_mul(0x9E37_79B9) as usize) & self.mask
    }

    #[inline]
    fn find(&self, s: u32) -> Option<usize> {
        let mut i = self.home(s);
        loop {
            match self.keys[i] {
                k if k == s => return Some(self.index[i] as usize),
                EMPTY => return None,
                _ => i = (i + 1) & self.mask,
            }
        }
    }

    fn insert(&mut self, s: u32, at: u32) {
        let mut i = self.home(s);
        while self.keys[i] != EMPTY {
            i = (i + 1) & self.mask;
        }
        self.keys[i] = s;
        self.index[i] = at;
    }

    fn grow(&mut self) {
        let size = (self.mask + 1) * 2;
        self.keys = vec![EMPTY; size];
        self.index = vec![0; size];
        self.mask = size - 1;
        for at in 0..self.nodes.len() {
            let s = self.nodes[at].id;
            self.insert(s, at as u32);
        }
    }

    fn add(&mut self, s: u32, g: f64, parent: u32, payload: P) {
        if 2 * (self.nodes.len() + 1) > self.mask + 1 {
            self.grow();
        }
        // At most `num_states` nodes, and states are u32.
        let at = self.nodes.len() as u32;
        self.nodes.push(SparseNode {
            id: s,
            state: OPEN,
            parent,
            g,
            payload,
        });
        self.insert(s, at);
    }
}

impl<P: Copy + Default> Store<P> for Sparse<P> {
    /// Sparse nodes always carry their parent (the hybrid space is not reversible).
    fn with_states(_n: usize, _keep_parents: bool) -> Self {
        let size = 1 << 12;
        Self {
            keys: vec![EMPTY; size],
            index: vec![0; size],
            mask: size - 1,
            nodes: Vec::with_capacity(size / 2),
        }
    }
    fn seed(&mut self, s: u32, payload: P) {
        match self.find(s) {
            Some(k) => {
                let n = &mut self.nodes[k];
                (n.state, n.parent, n.g, n.payload) = (OPEN, NO_PARENT, 0.0, payload);
            }
            None => self.add(s, 0.0, NO_PARENT, payload),
        }
    }
    #[inline]
    fn live(&self, s: u32) -> Option<(usize, f64)> {
        let k = self.find(s)?;
        let n = &self.nodes[k];
        (n.state != CLOSED).then_some((k, n.g))
    }
    #[inline]
    fn close(&mut self, slot: usize) {
        self.nodes[slot].state = CLOSED;
    }
    #[inline]
    fn payload_at(&self, slot: usize) -> P {
        self.nodes[slot].payload
    }
    #[inline]
    fn parent(&self, s: u32) -> u32 {
        self.find(s).map_or(NO_PARENT, |k| self.nodes[k].parent)
    }
    fn closed_cost(&self, s: u32) -> Option<f64> {
        let n = &self.nodes[self.find(s)?];
        (n.state == CLOSED).then_some(n.g)
    }
    fn payload_of(&self, s: u32) -> P {
        self.find(s)
            .map_or_else(P::default, |k| self.nodes[k].payload)
    }
    #[inline]
    fn relax(&mut self, s: u32, g: f64, parent: u32, payload: P) -> bool {
        match self.find(s) {
            Some(k) => {
                let n = &mut self.nodes[k];
                if n.state == CLOSED || g >= n.g {
                    return false;
                }
                (n.state, n.parent, n.g, n.payload) = (OPEN, parent, g, payload);
                true
            }
            None => {
                self.add(s, g, parent, payload);
                true
            }
        }
    }
    fn into_book(self) -> Book<P> {
        Book::Sparse(self)
    }
}

/// The states from `from` back to `start` in a reversible space, without parents:
/// some expanded neighbour gave each state its cost, and its own cost plus the
/// (reverse, identical) move's is exactly that cost. Costs fall strictly along the
/// walk (moves cost more than 0), so it ends at the start.
fn walk_back<S: SearchSpace>(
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
        p: S::Payload,
        h: impl Fn(usize) -> f64,
    ) {
        let better = mask8(|m| self.store.wants(next[m], self.g + step[m]));
        each_bit(valid & better, |m| {
            self.relax(next[m], step[m], p, |_| h(m))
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
        if space.is_goal(state) {
            break Outcome::Found {
                path: path_to(&store, state, gs),
                cost: gs,
            };
        }
        store.close(slot);
        // Two ahead as well: about one pop in two is a stale entry, so the next
        // state expanded is often the one after the next entry (4096^2: 4-9 %).
        for next in [open.peek2(), open.peek()].into_iter().flatten() {
            store.prefetch(next);
            space.prefetch(next);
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
