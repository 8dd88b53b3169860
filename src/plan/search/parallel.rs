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
use super::queue::{LAST_BUCKET, next_set_bucket};
use super::report::{Outcome, Report};
use super::space::{SearchSpace, Visit, each_bit, mask8, prefetch};
use super::store::Book;
use super::words::{CLOSED_BIT, Words, atomic, atomic_bytes, improves, mark, rec_g};
use std::sync::RwLock;
use std::sync::atomic::{AtomicBool, AtomicU8, AtomicU64, AtomicUsize, Ordering};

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

/// Buckets in a thread's ring: keys up to this many buckets above the current one
/// are filed directly (a grid move costs a few).
const RING: usize = 1 << 8;

/// States a thread takes from a list at a time: few enough that the threads end
/// a bucket together, enough that the shared cursor is rarely contended.
const CHUNK: usize = 64;

/// Spins at a barrier before each wait yields the core (the machine may be
/// shared, and the thread being waited for descheduled).
const SPINS: u32 = 1 << 10;

/// No bucket: a thread's ring is empty.
const NONE: u64 = u64::MAX;

/// A value on a cache line of its own (two, for the adjacent-line prefetcher).
#[repr(align(128))]
struct Padded<T>(T);

/// A barrier that spins before it yields, and that a thread which panics breaks
/// (so the others stop instead of waiting forever).
struct Barrier {
    arrived: AtomicUsize,
    round: AtomicUsize,
    /// Threads taking part (less the ones that could not be started).
    parties: AtomicUsize,
    broken: AtomicBool,
}

impl Barrier {
    fn new(parties: usize) -> Self {
        Self {
            arrived: AtomicUsize::new(0),
            round: AtomicUsize::new(0),
            parties: AtomicUsize::new(parties),
            broken: AtomicBool::new(false),
        }
    }

    /// Waits for every party; false where the barrier is broken.
    fn wait(&self) -> bool {
        let round = self.round.load(Ordering::Acquire);
        if self.arrived.fetch_add(1, Ordering::AcqRel) + 1 == self.parties.load(Ordering::Acquire) {
            self.arrived.store(0, Ordering::Relaxed);
            self.round.store(round + 1, Ordering::Release);
        } else {
            let mut spins = 0;
            while self.round.load(Ordering::Acquire) == round {
                if self.broken.load(Ordering::Relaxed) {
                    return false;
                }
                if spins < SPINS {
                    spins += 1;
                    std::hint::spin_loop();
                } else {
                    std::thread::yield_now();
                }
            }
        }
        !self.broken.load(Ordering::Relaxed)
    }
}

/// Breaks the barrier if its thread unwinds.
struct Breaker<'a>(&'a Barrier);

impl Drop for Breaker<'_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.0.broken.store(true, Ordering::Relaxed);
        }
    }
}

/// One thread's queued states by bucket: buckets `from .. from + RING` at their
/// bucket modulo the ring, later ones in an overflow list.
struct Ring {
    slots: Vec<Vec<u32>>,
    bits: [u64; RING / 64],
    overflow: Vec<(u64, u32)>,
    overflow_min: u64,
    /// The current bucket: nothing queued here is below it.
    from: u64,
}

impl Ring {
    fn new() -> Self {
        Self {
            slots: (0..RING).map(|_| Vec::new()).collect(),
            bits: [0; RING / 64],
            overflow: Vec::new(),
            overflow_min: NONE,
            from: 0,
        }
    }

    #[inline(always)]
    fn file(&mut self, b: u64, state: u32) {
        debug_assert!(b >= self.from);
        if b - self.from >= RING as u64 {
            self.overflow.push((b, state));
            self.overflow_min = self.overflow_min.min(b);
            return;
        }
        let slot = (b as usize) & (RING - 1);
        self.slots[slot].push(state);
        self.bits[slot / 64] |= 1 << (slot % 64);
    }

    /// The first bucket with states queued here ([`NONE`] if none).
    fn first(&self) -> u64 {
        let here = (self.from as usize) & (RING - 1);
        let ring = if self.bits[here / 64] >> (here % 64) & 1 != 0 {
            Some(self.from)
        } else {
            next_set_bucket(&self.bits, self.from)
        };
        ring.unwrap_or(NONE).min(self.overflow_min)
    }

    /// Makes `b` (no later than [`Ring::first`]) current and swaps its states into
    /// `into` (empty), which leaves its allocation to the ring.
    fn take(&mut self, b: u64, into: &mut Vec<u32>) {
        debug_assert!(b >= self.from && b <= self.first() && into.is_empty());
        self.from = b;
        let slot = (b as usize) & (RING - 1);
        if self.bits[slot / 64] >> (slot % 64) & 1 != 0 {
            std::mem::swap(into, &mut self.slots[slot]);
            self.bits[slot / 64] &= !(1 << (slot % 64));
        }
        if self.overflow_min == b {
            let mut rest = std::mem::take(&mut self.overflow);
            self.overflow_min = NONE;
            for (kb, state) in rest.drain(..) {
                if kb == b {
                    into.push(state);
                } else {
                    self.file(kb, state);
                }
            }
            if self.overflow.is_empty() {
                self.overflow = rest;
            }
        }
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
        loop {
            self.next[t].0.store(ring.first(), Ordering::Relaxed);
            if t == 0 {
                self.poll();
            }
            // Everyone's next bucket and the stop are agreed here; each thread
            // reads them before the next barrier, and nothing writes them until
            // every thread is past it.
            if !self.barrier.wait() || self.stop.load(Ordering::Relaxed) != 0 {
                break;
            }
            let b = self.next.iter().map(|n| n.0.load(Ordering::Relaxed)).min();
            let Some(b) = b.filter(|&b| b != NONE) else {
                break;
            };
            {
                let mut list = self.lists[t].write().unwrap_or_else(|e| e.into_inner());
                list.clear();
                ring.take(b, &mut list);
            }
            self.cursors[t].0.store(0, Ordering::Relaxed);
            if !self.barrier.wait() {
                break;
            }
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
        if !self.from_start(s, w) {
            debug_assert!(from.is_some(), "no predecessor of state {s}");
            if let Some(p) = from {
                self.payload[s as usize].store(p, Ordering::Relaxed);
            }
        }
        true
    }

    /// Whether the start's own move gives `s` its cost (word `w`).
    #[inline(always)]
    fn from_start(&self, s: u32, w: u64) -> bool {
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
