//! The raster-wide Dijkstra of [`settle`](super::settle), each bucket settled by
//! several threads at once ([`settle_all`]).
//!
//! Buckets are a little narrower than the least move, so every state in the
//! current bucket has its final cost (its cheapest predecessor lies in an earlier
//! bucket) and no state in it can lower another there: a bucket's states may be
//! expanded in any order, on any thread. The threads share the cost words as
//! atomics: a relaxation is a compare-and-swap that only ever lowers a word
//! (non-negative f64s order as their bits), so each word ends at the minimum over
//! the moves into it, whatever the order; a state is claimed by setting its closed
//! bit, once. Each thread files what it lowers in a ring of its own; per bucket
//! the threads agree on the next bucket, publish their lists of it, and take
//! chunks of those lists, their own first, until all are done.
//!
//! Which predecessor a state keeps must not depend on that order either: when a
//! state is settled, it takes the payload of the lowest move (in the order the
//! space offers them) to an expanded neighbour whose cost plus that move's is
//! exactly its own, reversed ([`SearchSpace::reversed`]; the space is
//! reversible, so the move back costs the same bits). Such a neighbour lies in an
//! earlier bucket, settled before this one began. A state the start's own move
//! gives its cost keeps that move's payload. So costs, payloads and the expansion
//! count are the same on any number of threads, one included.

use super::budget::{Budget, StopReason};
use super::queue::LAST_BUCKET;
use super::report::{Outcome, Report};
use super::rings::{Barrier, Breaker, NONE, Ring};
use super::space::{SearchSpace, Visit, each_bit, mask8, prefetch};
use super::store::Book;
use super::words::{CLOSED_BIT, Words, atomic, atomic_bytes, improves, mark, rec_g};
use std::sync::atomic::{AtomicBool, AtomicU8, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Mutex, RwLock};
use std::time::{Duration, Instant};

/// The most threads a search takes unless told otherwise: past that the states of
/// a bucket are too few to share (a Dijkstra front is a ring of cells).
pub const MAX_DEFAULT_THREADS: usize = 4;

/// The threads a search takes by default: the machine's, at most
/// [`MAX_DEFAULT_THREADS`].
pub fn default_threads() -> usize {
    std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(MAX_DEFAULT_THREADS)
}

/// States a thread takes from a list at a time: few enough that the threads end
/// a bucket together, enough that the shared cursor is rarely contended.
const CHUNK: usize = 64;

/// A value on a cache line of its own (two, for the adjacent-line prefetcher).
#[repr(align(128))]
struct Padded<T>(T);

/// Buckets over which thread 0 weighs its waits at the barriers.
const WINDOW: u32 = 64;

/// The share of a window's time thread 0 may wait at the barriers before the
/// helpers retire. With the cores to itself it should wait little (a bucket's
/// last chunk, a few per cent by estimate, not measured); at 0.5 a compile on the
/// other core left two threads some 15 % slower than one on this 2-core box.
const MOST_WAITING: f64 = 0.25;

/// Thread 0's watch on the barriers: where it spends much of a window waiting
/// although the buckets were large enough to share, the other threads are not
/// getting a core (the machine is busy with other work), and every bucket waits
/// for them: they retire, and thread 0 goes on alone, as fast as one thread goes.
struct Watch {
    on: bool,
    /// Tests only: retire after this many buckets whatever the waits.
    force: Option<u32>,
    buckets: u32,
    /// States of the window's buckets (as thread 0 estimates them: its own
    /// list's times the threads), the time waited, and when the window began.
    states: usize,
    waited: Duration,
    since: Instant,
}

impl Watch {
    fn new(on: bool, force: Option<u32>) -> Self {
        Self {
            on,
            force,
            buckets: 0,
            states: 0,
            waited: Duration::ZERO,
            since: Instant::now(),
        }
    }

    /// The barrier's wait, timed.
    fn wait(&mut self, barrier: &Barrier) -> bool {
        if !self.on {
            return barrier.wait();
        }
        let t0 = Instant::now();
        let ok = barrier.wait();
        self.waited += t0.elapsed();
        ok
    }

    /// At a window's end: whether to go on alone (else a new window begins).
    fn alone(&mut self) -> bool {
        if !self.on {
            return false;
        }
        self.buckets += 1;
        if self.force.is_some_and(|f| self.buckets >= f) {
            return true;
        }
        if self.buckets < WINDOW || self.force.is_some() {
            return false;
        }
        let shared = self.states >= WINDOW as usize * 4 * CHUNK;
        let waiting = self.waited.as_secs_f64() > MOST_WAITING * self.since.elapsed().as_secs_f64();
        *self = Self::new(true, None);
        shared && waiting
    }
}

/// What the threads share: the space, the words, the lists and the agreement.
struct Crew<'a, S> {
    space: &'a S,
    words: &'a [AtomicU64],
    payload: &'a [AtomicU8],
    /// Buckets per unit cost.
    scale: f64,
    cutoff: f64,
    /// (state, cost bits) of the start's moves, by state, and their largest cost.
    by_start: Vec<(u32, u64)>,
    start_max: u64,
    budget: &'a Budget,
    barrier: Barrier,
    /// Per thread: the first bucket of its ring, then its list of the bucket
    /// agreed, and how far into that list the threads have taken.
    next: Vec<Padded<AtomicU64>>,
    lists: Vec<RwLock<Vec<u32>>>,
    cursors: Vec<Padded<AtomicUsize>>,
    /// Why the search stops ([`stop_code`]); 0 to go on.
    stop: AtomicU8,
    expanded: AtomicU64,
    /// Set by thread 0 for the helpers to hand their rings over and leave.
    retire: AtomicBool,
    handoff: Mutex<Vec<(u64, u32)>>,
    /// Tests only: thread 0 goes on alone after this many buckets.
    force_alone: Option<u32>,
}

fn stop_code(r: StopReason) -> u8 {
    match r {
        StopReason::Cancelled => 1,
        StopReason::Deadline => 2,
        StopReason::ExpansionLimit => 3,
    }
}

fn stop_reason(code: u8) -> Option<StopReason> {
    match code {
        1 => Some(StopReason::Cancelled),
        2 => Some(StopReason::Deadline),
        3 => Some(StopReason::ExpansionLimit),
        _ => None,
    }
}

impl<S: SearchSpace<Payload = u8> + Sync> Crew<'_, S> {
    #[inline(always)]
    fn bucket(&self, f: f64) -> u64 {
        let x = f * self.scale;
        // `as` truncates, a monotone map; NaN fails the comparison.
        if x < LAST_BUCKET as f64 {
            x as u64
        } else {
            LAST_BUCKET
        }
    }

    /// Thread `t`'s part of the search, with its ring and dirty map; its count of
    /// expansions.
    fn work(&self, t: usize, ring: &mut Ring, dirty: &mut [u64]) -> u64 {
        let _breaker = Breaker(&self.barrier);
        let threads = self.lists.len();
        let mut mine = 0;
        let mut watch = Watch::new(threads > 1 && t == 0, self.force_alone);
        loop {
            self.next[t].0.store(ring.first(), Ordering::Relaxed);
            if t == 0 {
                self.poll();
                if watch.alone() {
                    self.retire.store(true, Ordering::Relaxed);
                }
            }
            // Everyone's next bucket and the stop are agreed here; each thread
            // reads them before the next barrier, and nothing writes them until
            // every thread is past it.
            if !watch.wait(&self.barrier) || self.stop.load(Ordering::Relaxed) != 0 {
                break;
            }
            if self.retire.load(Ordering::Relaxed) {
                if t != 0 {
                    self.hand_over(t, ring);
                    return mine;
                }
                self.take_over(ring);
                watch = Watch::new(false, None);
                continue;
            }
            let b = self.next.iter().map(|n| n.0.load(Ordering::Relaxed)).min();
            let Some(b) = b.filter(|&b| b != NONE) else {
                break;
            };
            let states = {
                let mut list = self.lists[t].write().unwrap_or_else(|e| e.into_inner());
                list.clear();
                ring.take(b, &mut list);
                list.len()
            };
            self.cursors[t].0.store(0, Ordering::Relaxed);
            if !watch.wait(&self.barrier) {
                break;
            }
            watch.states += states * threads;
            let before = mine;
            for k in 0..threads {
                let owner = (t + k) % threads;
                let list = self.lists[owner].read().unwrap_or_else(|e| e.into_inner());
                let cursor = &self.cursors[owner].0;
                loop {
                    let at = cursor.fetch_add(CHUNK, Ordering::Relaxed);
                    if at >= list.len() {
                        break;
                    }
                    for i in at..(at + CHUNK).min(list.len()) {
                        if let Some(&ahead) = list.get(i + 2) {
                            self.prefetch(ahead);
                        }
                        mine += u64::from(self.settle(list[i], ring, dirty));
                    }
                }
            }
            self.expanded.fetch_add(mine - before, Ordering::Relaxed);
        }
        mine
    }

    /// A helper's last act: its ring to thread 0, then the barrier thread 0 waits
    /// at for all of them.
    fn hand_over(&self, t: usize, ring: &mut Ring) {
        self.next[t].0.store(NONE, Ordering::Relaxed);
        self.lists[t]
            .write()
            .unwrap_or_else(|e| e.into_inner())
            .clear();
        ring.drain_into(&mut self.handoff.lock().unwrap_or_else(|e| e.into_inner()));
        self.barrier.wait();
    }

    /// Thread 0 goes on alone: it waits for the helpers' rings and files their
    /// states in its own (all at or after the current bucket).
    fn take_over(&self, ring: &mut Ring) {
        self.barrier.wait();
        self.barrier.parties.store(1, Ordering::Release);
        self.retire.store(false, Ordering::Relaxed);
        let mut handed = self.handoff.lock().unwrap_or_else(|e| e.into_inner());
        for (b, s) in handed.drain(..) {
            ring.file(b, s);
        }
    }

    /// Publishes the progress and decides whether to stop (thread 0, between
    /// buckets).
    fn poll(&self) {
        // The start was expanded before the threads began.
        let done = 1 + self.expanded.load(Ordering::Relaxed);
        self.budget.progress.set(done);
        let limit = self.budget.max_expansions.is_some_and(|m| done > m);
        let reason = self
            .budget
            .interruption()
            .or(limit.then_some(StopReason::ExpansionLimit));
        if let Some(r) = reason {
            self.stop.store(stop_code(r), Ordering::Relaxed);
        }
    }

    #[inline(always)]
    fn prefetch(&self, s: u32) {
        prefetch(self.words, s as usize);
        self.space.prefetch(s);
        self.space
            .prefetch_records(s, |j| prefetch(self.words, j as usize));
    }

    /// Settles `s` if it is still open and this thread claims it; whether it was
    /// expanded.
    #[inline(always)]
    fn settle(&self, s: u32, ring: &mut Ring, dirty: &mut [u64]) -> bool {
        let word = &self.words[s as usize];
        let w = word.load(Ordering::Relaxed);
        // Closed: settled from another entry (a stale one, or another thread's).
        if w & CLOSED_BIT != 0 {
            return false;
        }
        // Its cost is final (it is in the current bucket): nothing writes it now
        // but a claim.
        let g = f64::from_bits(w);
        if g > self.cutoff || word.fetch_or(CLOSED_BIT, Ordering::Relaxed) & CLOSED_BIT != 0 {
            return false;
        }
        if S::PRUNES && self.space.pruned(s, g) {
            return false;
        }
        let mut v = Settle {
            crew: self,
            ring,
            dirty,
            g,
            from: None,
        };
        // Its own payload is what this expansion finds; reading it would be a
        // cache miss for nothing (the space's expansion does not look at it).
        self.space.expand_into(s, &0, &mut v);
        let from = v.from;
        if !self.given_by_start(s, w) {
            debug_assert!(from.is_some(), "no predecessor of state {s}");
            if let Some(p) = from {
                self.payload[s as usize].store(p, Ordering::Relaxed);
            }
        }
        true
    }

    /// Whether the start's own move gives `s` its cost (word `w`).
    #[inline(always)]
    fn given_by_start(&self, s: u32, w: u64) -> bool {
        w <= self.start_max
            && self
                .by_start
                .binary_search_by_key(&s, |e| e.0)
                .is_ok_and(|k| self.by_start[k].1 == w)
    }

    /// Lowers the cost of `next` to `g` unless it has one as low; files it if so.
    #[inline(always)]
    fn lower(&self, next: u32, g: f64, ring: &mut Ring, dirty: &mut [u64]) {
        let word = &self.words[next as usize];
        let mut w = word.load(Ordering::Relaxed);
        while improves(w, g) {
            match word.compare_exchange_weak(w, g.to_bits(), Ordering::Relaxed, Ordering::Relaxed) {
                Ok(_) => {
                    mark(dirty, next as usize);
                    ring.file(self.bucket(g), next);
                    return;
                }
                Err(now) => w = now,
            }
        }
    }

    /// Whether a neighbour with word `w` is an expanded predecessor over a move of
    /// cost `step` of the state of cost `g`.
    #[inline(always)]
    fn is_pred(&self, n: u32, w: u64, step: f64, g: f64) -> bool {
        w & CLOSED_BIT != 0
            && rec_g(w) + step == g
            && !(S::PRUNES && self.space.pruned(n, rec_g(w)))
    }
}

/// The visitor of one expansion of a state of cost `g`: lowers its neighbours and
/// looks among them for its predecessor.
struct Settle<'c, 'a, S> {
    crew: &'c Crew<'a, S>,
    ring: &'c mut Ring,
    dirty: &'c mut [u64],
    g: f64,
    from: Option<u8>,
}

impl<S: SearchSpace<Payload = u8> + Sync> Visit<u8> for Settle<'_, '_, S> {
    #[inline(always)]
    fn offer(&mut self, next: u32, step: f64, p: u8) {
        let c = self.crew;
        let w = c.words[next as usize].load(Ordering::Relaxed);
        if self.from.is_none() && c.is_pred(next, w, step, self.g) {
            self.from = Some(c.space.reversed(p));
        } else if improves(w, self.g + step) {
            c.lower(next, self.g + step, self.ring, self.dirty);
        }
    }

    #[inline(always)]
    fn offer_eight(
        &mut self,
        next: &[u32; 8],
        step: &[f64; 8],
        valid: u8,
        p: impl Fn(usize) -> u8,
        _h: impl Fn(usize) -> f64,
    ) {
        let (c, g) = (self.crew, self.g);
        let w: [u64; 8] =
            std::array::from_fn(|m| c.words[next[m] as usize].load(Ordering::Relaxed));
        if self.from.is_none() {
            let closed = mask8(|m| w[m] & CLOSED_BIT != 0) & valid;
            each_bit(closed, |m| {
                if self.from.is_none() && c.is_pred(next[m], w[m], step[m], g) {
                    self.from = Some(c.space.reversed(p(m)));
                }
            });
        }
        let better = mask8(|m| improves(w[m], g + step[m]));
        each_bit(valid & better, |m| {
            c.lower(next[m], g + step[m], self.ring, self.dirty)
        });
    }
}

/// The start's expansion, on the calling thread before the others start: plain
/// relaxations, each kept with its payload.
struct Start<'c, 'a, S> {
    crew: &'c Crew<'a, S>,
    ring: &'c mut Ring,
    dirty: &'c mut [u64],
    moves: Vec<(u32, u64)>,
}

impl<S: SearchSpace<Payload = u8> + Sync> Visit<u8> for Start<'_, '_, S> {
    fn offer(&mut self, next: u32, step: f64, p: u8) {
        let c = self.crew;
        // The start costs 0, so a move's cost is its state's.
        if improves(c.words[next as usize].load(Ordering::Relaxed), step) {
            c.lower(next, step, self.ring, self.dirty);
            c.payload[next as usize].store(p, Ordering::Relaxed);
            self.moves.push((next, step.to_bits()));
        }
    }
}

/// A Dijkstra over every state of a reversible space with a
/// [`SearchSpace::settle_width`], without goals, from `start` (payload
/// `start_payload`), on `threads` threads (this one and `threads - 1` scoped
/// ones, fewer where they cannot be started): the report of [`super::best_first`]
/// with the costs bit for bit, the payloads by the rule in the module's doc. A
/// state costing more than [`SearchSpace::cost_cutoff`] is not expanded. The
/// space's expansions are handed payload 0, so they must not depend on it.
pub fn settle_all<S: SearchSpace<Payload = u8> + Sync>(
    space: &S,
    start: u32,
    start_payload: u8,
    threads: usize,
    budget: &Budget,
) -> Report<u8> {
    settle_all_on(space, start, start_payload, threads, budget, None)
}

/// [`settle_all`], with the helpers retiring after `force_alone` buckets if given.
fn settle_all_on<S: SearchSpace<Payload = u8> + Sync>(
    space: &S,
    start: u32,
    start_payload: u8,
    threads: usize,
    budget: &Budget,
    force_alone: Option<u32>,
) -> Report<u8> {
    assert!(
        S::REVERSIBLE && !S::SPARSE,
        "the parallel settle needs a reversible dense space"
    );
    let half = space
        .settle_width()
        .expect("the parallel settle needs a settle width");
    // Every move costs at least twice the settle width; a sixteenth less is a
    // margin far above the rounding in the keys, so a move always lands a bucket on.
    let width = 2.0 * half * (15.0 / 16.0);
    let threads = threads.max(1);
    let n = space.num_states();
    let mut rec = Words::zeroed(n);
    let mut payload = vec![0u8; n];
    let (expanded, stop) = {
        let (words, dirty) = rec.parts();
        let dirty_words = dirty.len();
        let mut crew = Crew {
            space,
            words: atomic(words),
            payload: atomic_bytes(&mut payload),
            scale: 1.0 / width,
            cutoff: space.cost_cutoff(),
            by_start: Vec::new(),
            start_max: 0,
            budget,
            barrier: Barrier::new(threads),
            next: (0..threads).map(|_| Padded(AtomicU64::new(NONE))).collect(),
            lists: (0..threads).map(|_| RwLock::new(Vec::new())).collect(),
            cursors: (0..threads).map(|_| Padded(AtomicUsize::new(0))).collect(),
            stop: AtomicU8::new(0),
            expanded: AtomicU64::new(0),
            retire: AtomicBool::new(false),
            handoff: Mutex::new(Vec::new()),
            force_alone,
        };
        // The start, closed at cost 0 and expanded here (the engine's first pop).
        crew.words[start as usize].store(CLOSED_BIT, Ordering::Relaxed);
        crew.payload[start as usize].store(start_payload, Ordering::Relaxed);
        mark(dirty, start as usize);
        let mut ring = Ring::new();
        let mut first = Start {
            crew: &crew,
            ring: &mut ring,
            dirty: &mut *dirty,
            moves: Vec::new(),
        };
        space.expand_into(start, &start_payload, &mut first);
        let mut moves = first.moves;
        // A state the start offers twice keeps its cheapest move.
        moves.sort_unstable();
        moves.dedup_by_key(|e| e.0);
        crew.start_max = moves.iter().map(|e| e.1).max().unwrap_or(0);
        crew.by_start = moves;
        let crew = &crew;
        let mine = std::thread::scope(|scope| {
            let mut others = Vec::new();
            for t in 1..threads {
                let spawned = std::thread::Builder::new()
                    .name(format!("settle-{t}"))
                    .spawn_scoped(scope, move || {
                        let mut dirty = vec![0; dirty_words];
                        let done = crew.work(t, &mut Ring::new(), &mut dirty);
                        (done, dirty)
                    });
                match spawned {
                    Ok(h) => others.push(h),
                    Err(_) => {
                        // Those not started never come to the barrier; their lists
                        // stay empty and their next bucket NONE.
                        let missing = threads - t;
                        crew.barrier.parties.fetch_sub(missing, Ordering::AcqRel);
                        break;
                    }
                }
            }
            let mut done = crew.work(0, &mut ring, dirty);
            for h in others {
                let (k, theirs) = h.join().unwrap_or_else(|p| std::panic::resume_unwind(p));
                done += k;
                for (d, o) in dirty.iter_mut().zip(theirs) {
                    *d |= o;
                }
            }
            done
        });
        (1 + mine, crew.stop.load(Ordering::Relaxed))
    };
    budget.progress.set(expanded);
    let limit = budget.max_expansions.is_some_and(|m| expanded > m);
    let stopped = stop_reason(stop).or(limit.then_some(StopReason::ExpansionLimit));
    Report {
        outcome: stopped.map_or(Outcome::Exhausted, Outcome::Stopped),
        expanded,
        book: Book::Dense {
            rec,
            parent: Vec::new(),
            payload,
            start,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::search::{Settings, best_first};

    /// The eight moves, straight first; `OPPOSITE[m]` is the reverse of `m`.
    const MOVES: [(isize, isize); 8] = [
        (0, 1),
        (1, 0),
        (0, -1),
        (-1, 0),
        (1, 1),
        (1, -1),
        (-1, 1),
        (-1, -1),
    ];
    const OPPOSITE: [u8; 8] = [2, 3, 0, 1, 7, 6, 5, 4];

    /// A lattice whose move a -> b costs `len * (1 + w[a] + w[b])`, the same bits
    /// both ways; a NaN weight is a hole. Payload: the move's index.
    struct Lattice {
        rows: usize,
        cols: usize,
        w: Vec<f64>,
    }

    impl SearchSpace for Lattice {
        type Payload = u8;
        fn num_states(&self) -> usize {
            self.rows * self.cols
        }
        fn heuristic(&self, _: u32, _: &u8) -> f64 {
            0.0
        }
        fn is_goal(&self, _: u32) -> bool {
            false
        }
        fn expand(&self, s: u32, _: &u8, emit: &mut impl FnMut(u32, f64, u8)) {
            let (r, c) = (s as usize / self.cols, s as usize % self.cols);
            for (m, &(dr, dc)) in MOVES.iter().enumerate() {
                let (nr, nc) = (r as isize + dr, c as isize + dc);
                if nr < 0 || nc < 0 || nr as usize >= self.rows || nc as usize >= self.cols {
                    continue;
                }
                let j = nr as usize * self.cols + nc as usize;
                let len = if m < 4 { 1.0 } else { std::f64::consts::SQRT_2 };
                let step = len * (1.0 + (self.w[s as usize] + self.w[j]));
                if step.is_finite() {
                    emit(j as u32, step, m as u8);
                }
            }
        }
        const REVERSIBLE: bool = true;
        fn settle_width(&self) -> Option<f64> {
            Some(0.5)
        }
        fn reversed(&self, m: u8) -> u8 {
            OPPOSITE[m as usize]
        }
    }

    fn lattice(rows: usize, cols: usize, seed: u64) -> Lattice {
        let mut x = seed;
        let w = (0..rows * cols)
            .map(|_| {
                x = x
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let u = (x >> 11) as f64 / (1u64 << 53) as f64;
                if u < 0.05 { f64::NAN } else { 3.0 * u }
            })
            .collect();
        Lattice { rows, cols, w }
    }

    /// Costs, payloads and the expansion count of every state.
    fn raster(r: &Report<u8>, n: usize) -> (Vec<u64>, Vec<Option<u8>>, u64) {
        let costs = (0..n as u32).map(|s| r.g(s).to_bits()).collect();
        let payloads = (0..n as u32).map(|s| r.payload(s)).collect();
        (costs, payloads, r.expanded)
    }

    /// On 1 to 4 threads, and with the helpers retiring part way: the costs of the
    /// ordered search bit for bit, the same payloads, each by the rule (the first
    /// move, in the space's order, from a settled neighbour that gives the cost).
    #[test]
    fn any_threads_and_a_retirement_give_the_ordered_costs_and_the_same_payloads() {
        let b = Budget::default();
        for seed in 1..6 {
            let space = lattice(61, 47, seed);
            let n = space.num_states();
            let start = (n / 2) as u32;
            if space.w[start as usize].is_nan() {
                continue;
            }
            let ordered = best_first(&space, start, 9, Settings::default(), &b);
            let one = raster(&settle_all(&space, start, 9, 1, &b), n);
            for s in 0..n as u32 {
                assert_eq!(
                    one.0[s as usize],
                    ordered.g(s).to_bits(),
                    "seed {seed} state {s}"
                );
            }
            for (threads, alone) in [(2, None), (3, None), (4, None), (2, Some(3)), (3, Some(40))] {
                let r = settle_all_on(&space, start, 9, threads, &b, alone);
                assert!(
                    raster(&r, n) == one,
                    "seed {seed}: {threads} threads, alone {alone:?}"
                );
            }
            for s in (0..n as u32).filter(|&s| s != start && one.1[s as usize].is_some()) {
                let g = f64::from_bits(one.0[s as usize]);
                let mut first = None;
                space.expand(s, &0, &mut |j, step, m| {
                    let gj = f64::from_bits(one.0[j as usize]);
                    if first.is_none() && (j == start || gj > 0.0) && gj + step == g {
                        first = Some(OPPOSITE[m as usize]);
                    }
                });
                assert_eq!(first, one.1[s as usize], "seed {seed} state {s}");
            }
        }
    }
}
