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

use budget::POLL_EVERY;
pub use budget::{Budget, CancelToken, Progress, StopReason};
use queue::{BucketQueue, HeapQueue, OpenList, RadixQueue};
use space::each_bit;
pub(crate) use space::{EveryMove, mask8, prefetch};
pub use space::{SearchSpace, Visit};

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

/// A search's cost words, from and back to a per-thread spare. A large search's
/// array is tens of MB: a fresh one is faulted in page by page and unmapped again
/// when it is dropped, which costs more than clearing a reused one. Each planner
/// thread keeps the two largest arrays it has used (a two-sided search takes two),
/// each up to [`SPARE_MAX_BYTES`].
///
/// Only the pages a search writes are ever touched: every write of a word marks
/// its 4 KiB page in `dirty`, and reuse clears just those pages. So a search that
/// stays in a corridor of a large map neither faults in nor clears the rest, and
/// the process keeps only the pages its searches reached (a corner-to-corner A*
/// reaches a band around the diagonal). The array is not advised onto huge pages
/// for the same reason: a 2 MiB page would make 64 rows of a 4096-wide map
/// resident for one cell.
#[derive(Debug)]
struct Words {
    /// Zero outside the dirty pages; as long as it was allocated.
    buf: Vec<u64>,
    /// The search's states: `buf[..n]`.
    n: usize,
    /// One bit per [`PAGE_WORDS`] words of `buf`.
    dirty: Vec<u64>,
    /// Which array of a search this is (0, or 1 for the goal side of a two-sided
    /// search): a reused array goes back to the same role, so each side rewrites
    /// the pages it wrote last time instead of spreading over the other's.
    role: u8,
}

/// Words per dirty bit: one 4 KiB page.
const PAGE_WORDS: usize = 512;

/// Largest array a thread keeps for reuse: a 4096 x 4096 terrain's (128 MiB).
const SPARE_MAX_BYTES: usize = 128 << 20;

/// A kept array between searches: `Words` without its `Drop` (which refills the
/// spares, and must not run again while the thread's spares are torn down).
#[derive(Debug, Default)]
struct Spare {
    buf: Vec<u64>,
    dirty: Vec<u64>,
    role: u8,
}

const EMPTY_SPARE: Spare = Spare {
    buf: Vec::new(),
    dirty: Vec::new(),
    role: 0,
};

thread_local! {
    static SPARE: std::cell::RefCell<[Spare; 2]> =
        const { std::cell::RefCell::new([EMPTY_SPARE, EMPTY_SPARE]) };
}

/// Marks the page of word `i` as written.
#[inline(always)]
fn mark(dirty: &mut [u64], i: usize) {
    let p = i / PAGE_WORDS;
    dirty[p / 64] |= 1 << (p % 64);
}

impl Words {
    /// `n` zero words: the thread's spare of the same `role` if it is large
    /// enough, else its smallest that is (with the written pages cleared), else a
    /// fresh array.
    fn zeroed_as(n: usize, role: u8) -> Self {
        let spare = SPARE.with(|s| {
            let mut s = s.borrow_mut();
            let fit = (0..2)
                .filter(|&k| s[k].buf.len() >= n)
                .min_by_key(|&k| (s[k].role != role, s[k].buf.len()));
            fit.map(|k| std::mem::take(&mut s[k]))
        });
        match spare {
            Some(Spare { buf, dirty, .. }) => {
                let mut w = Self {
                    buf,
                    n,
                    dirty,
                    role,
                };
                w.clean();
                w
            }
            None => Self {
                buf: vec![0; n],
                n,
                dirty: vec![0; n.div_ceil(PAGE_WORDS).div_ceil(64)],
                role,
            },
        }
    }

    fn zeroed(n: usize) -> Self {
        Self::zeroed_as(n, 0)
    }

    /// Zeroes the written pages.
    fn clean(&mut self) {
        let len = self.buf.len();
        for (k, bits) in self.dirty.iter_mut().enumerate() {
            let mut b = std::mem::take(bits);
            while b != 0 {
                let p = k * 64 + b.trailing_zeros() as usize;
                self.buf[p * PAGE_WORDS..((p + 1) * PAGE_WORDS).min(len)].fill(0);
                b &= b - 1;
            }
        }
    }

    #[inline(always)]
    fn set(&mut self, i: usize, w: u64) {
        self.buf[..self.n][i] = w;
        mark(&mut self.dirty, i);
    }

    /// The words and the dirty map, for a writer that marks its own writes.
    fn parts(&mut self) -> (&mut [u64], &mut [u64]) {
        (&mut self.buf[..self.n], &mut self.dirty)
    }
}

impl Drop for Words {
    fn drop(&mut self) {
        if self.buf.len() * 8 > SPARE_MAX_BYTES {
            return;
        }
        let w = Spare {
            buf: std::mem::take(&mut self.buf),
            dirty: std::mem::take(&mut self.dirty),
            role: self.role,
        };
        // `try_with`: a thread that is exiting has no spare left to fill.
        let _ = SPARE.try_with(|s| {
            let mut s = s.borrow_mut();
            // Replace the spare of the same role where this one is no smaller,
            // else the smaller spare.
            let len = |k: usize| s[k].buf.len();
            let k = (0..2)
                .find(|&k| s[k].role == w.role && len(k) > 0 && len(k) <= w.buf.len())
                .unwrap_or(usize::from(len(1) < len(0)));
            if len(k) <= w.buf.len() {
                s[k] = w;
            }
        });
    }
}

impl std::ops::Deref for Words {
    type Target = [u64];
    fn deref(&self) -> &[u64] {
        &self.buf[..self.n]
    }
}

const OPEN: u8 = 1;
const CLOSED: u8 = 2;

/// The dense layout keeps a state's cost and its open/closed flag in one word, so
/// the expansion that reads one gets the other from the same cache line: 0 is
/// unseen (and the open start, whose cost is 0), a set top bit is closed, anything
/// else is an open state's cost as f64 bits. Costs are never negative, so the sign
/// bit is free.
const CLOSED_BIT: u64 = 1 << 63;

/// Whether cost `g` would improve a state whose word is `w`, without a branch.
/// Non-negative f64s order as their bits; the start is closed before anything is
/// relaxed, so a 0 here is unseen.
#[inline(always)]
fn improves(w: u64, g: f64) -> bool {
    (w & CLOSED_BIT == 0) & ((w == 0) | (g.to_bits() < w))
}

#[inline(always)]
fn rec_g(w: u64) -> f64 {
    f64::from_bits(w & !CLOSED_BIT)
}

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
    fn reused_words_come_back_zero_and_only_written_pages_are_cleared() {
        let n = 10 * PAGE_WORDS + 7;
        let mut w = Words::zeroed(n);
        for i in [0, 5, PAGE_WORDS, 3 * PAGE_WORDS + 1, n - 1] {
            w.set(i, 42);
        }
        // Pages 0, 1, 3 and the last are marked; the others were never written.
        assert_eq!(w.dirty[0], 0b1011 | 1 << 10);
        let ptr = w.buf.as_ptr();
        drop(w);
        // The spare comes back (same allocation), clean, for any size that fits.
        for m in [n, 2 * PAGE_WORDS, 1] {
            let mut w = Words::zeroed(m);
            assert_eq!(w.buf.as_ptr(), ptr);
            assert_eq!(w.len(), m);
            assert!(w.buf.iter().all(|&x| x == 0) && w.dirty.iter().all(|&d| d == 0));
            w.set(m - 1, 7);
        }
        // Larger than the spare: a fresh array.
        assert_ne!(Words::zeroed(n + PAGE_WORDS).buf.as_ptr(), ptr);
        // Two arrays of one size come back each to its own role, in either order.
        let (a, b) = (Words::zeroed_as(n, 0), Words::zeroed_as(n, 1));
        let (pa, pb) = (a.buf.as_ptr(), b.buf.as_ptr());
        drop(b);
        drop(a);
        for _ in 0..3 {
            let (b, a) = (Words::zeroed_as(n, 1), Words::zeroed_as(n, 0));
            assert_eq!((a.buf.as_ptr(), b.buf.as_ptr()), (pa, pb));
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
