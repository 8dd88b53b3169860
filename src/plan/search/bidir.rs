//! Bidirectional A* on two threads: one search from the start, one from the goal,
//! each with its own cost words and open list, which read (never write) each
//! other's. It is the engine's A* run twice over a [`SearchSpace`] that is
//! [`SearchSpace::REVERSIBLE`] (so the search from the goal walks the same moves at
//! the same costs), with three additions, after the symmetric pruning of NBA*
//! (Pijls and Post, 2009):
//!
//! - every state a side takes off its open list is checked against the other side's
//!   cost for it: their sum is a path, and the cheapest, `L`, is kept;
//! - every 64 pops a side publishes the key it just took off its open list (`F`);
//! - a popped state `x` is not expanded when `g(x) + h(x) >= L` or
//!   `g(x) - h'(x) + F' >= L` (`h'` and `F'` the other side's heuristic and key): no
//!   path through `x` can then beat `L`.
//!
//! A side stops the pair when it takes its own goal off the list, when its keys
//! reach `L`, or when its list runs dry; `L` is then the optimum. Why this holds
//! with the two sides running at any relative speed (or the start's side alone,
//! when no thread can be started: it is then plain A*), see `ARCHITECTURE.md`. In short: a state is pruned only on a key the other side
//! really took off its list, published with release ordering after the costs it had
//! written, and read with acquire before the pruning side looks up the other's cost
//! of that state; so each pruning that could hide an optimal path points at an
//! earlier event that either finds that path or contradicts the open lists' order.
//! Comparisons against `L` leave a relative slack of 1e-10 for rounding in the keys.
//!
//! Ties between equally cheap paths may fall either way from run to run (which side
//! meets the other first depends on timing); the cost does not.

use super::queue::{BucketQueue, KeyedList, RadixQueue};
use super::{
    Book, Budget, CLOSED_BIT, Outcome, POLL_EVERY, Report, SearchSpace, StopReason, Visit, Words,
    improves, rec_g,
};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

/// Keys within this relative distance of `L` are not taken as proof: rounding in
/// g + h is some 1e-13 relative, so this never prunes an optimal path.
const SLACK: f64 = 1.0 + 1e-10;

/// Pops between publications of a side's key (and reads of the other's): each
/// publication moves a cache line between the cores. An older key is a lower
/// bound still, so it only prunes less.
const PUBLISH_EVERY: u64 = 64;

/// A search's cost words as atomics, so the other side may read them while this one
/// writes. Same size and bits as `u64` (and here the same alignment); the exclusive
/// borrow keeps out any plain access while the atomic view lives.
fn atomic(words: &mut [u64]) -> &[AtomicU64] {
    const { assert!(std::mem::align_of::<AtomicU64>() == std::mem::align_of::<u64>()) };
    // SAFETY: see above.
    unsafe { &*(words as *mut [u64] as *const [AtomicU64]) }
}

/// A value on a cache line of its own: what one side writes often must not share a
/// line with what the other reads (each write would take the line from it).
#[repr(align(128))]
struct Line<T>(T);

impl<T> std::ops::Deref for Line<T> {
    type Target = T;
    fn deref(&self) -> &T {
        &self.0
    }
}

struct Shared<'a> {
    words: [&'a [AtomicU64]; 2],
    starts: [u32; 2],
    /// Each side's key at its last publication, as f64 bits.
    front: [Line<AtomicU64>; 2],
    /// `L` as f64 bits, for the cheap reads; `meet` holds it with its state.
    best: Line<AtomicU64>,
    meet: Mutex<(f64, u32)>,
    done: Line<AtomicBool>,
    expanded: [Line<AtomicU64>; 2],
}

impl Shared<'_> {
    /// Side `k`'s cost of `s` (infinity where it has none yet).
    #[inline(always)]
    fn g(&self, k: usize, s: u32) -> f64 {
        let w = self.words[k][s as usize].load(Ordering::Relaxed);
        if w == 0 && s != self.starts[k] {
            f64::INFINITY
        } else {
            rec_g(w)
        }
    }

    #[inline(always)]
    fn best(&self) -> f64 {
        f64::from_bits(self.best.load(Ordering::Relaxed))
    }

    /// A path of cost `cost` through `s` exists: keep it if it is the cheapest.
    #[inline]
    fn offer(&self, cost: f64, s: u32) {
        if cost < self.best() {
            let mut m = self.meet.lock().unwrap_or_else(|e| e.into_inner());
            if cost < m.0 {
                *m = (cost, s);
                self.best.store(cost.to_bits(), Ordering::Relaxed);
            }
        }
    }
}

/// How one side ended.
#[derive(Debug, Clone, Copy, PartialEq)]
enum End {
    /// It proved `L` optimal (or infinite: nothing reachable).
    Proved,
    Exhausted,
    Stopped(StopReason),
    /// The other side ended first.
    Yielded,
}

/// One side: A* from `starts[k]` over `own`, pruning against the other side.
fn side<S: SearchSpace<Payload = ()>, Q: KeyedList>(
    k: usize,
    own: &S,
    other: &S,
    sh: &Shared,
    dirty: &mut [u64],
    budget: &Budget,
    mut open: Q,
) -> (End, u64) {
    let mine = sh.words[k];
    let start = sh.starts[k];
    open.push(own.heuristic(start, &()), 0.0, start);
    // The start's word is written (closed) without a relaxation.
    super::mark(dirty, start as usize);
    let mut expanded = 0u64;
    let (mut pops, mut f_other) = (0u64, 0.0f64);
    let stop = |end: End, expanded: u64| {
        sh.done.store(true, Ordering::Relaxed);
        (end, expanded)
    };
    loop {
        if sh.done.load(Ordering::Relaxed) {
            return (End::Yielded, expanded);
        }
        let Some((key, x)) = open.pop_entry() else {
            return stop(End::Exhausted, expanded);
        };
        let w = mine[x as usize].load(Ordering::Relaxed);
        if w & CLOSED_BIT != 0 {
            continue; // stale entry
        }
        mine[x as usize].store(w | CLOSED_BIT, Ordering::Relaxed);
        let g = f64::from_bits(w);
        // The first entry of a state to come off is its latest: key = g + h(x).
        let key = f64::from_bits(key);
        pops += 1;
        if pops % PUBLISH_EVERY == 0 {
            // Release: every cost written so far is visible to whoever reads this key.
            sh.front[k].store(key.to_bits(), Ordering::Release);
            // Acquire, before the other's costs are read (see the module doc).
            f_other = f64::from_bits(sh.front[1 - k].load(Ordering::Acquire));
        }
        if own.is_goal(x) {
            // The goal is the other side's start, where its cost is 0.
            sh.offer(g, x);
            return stop(End::Proved, expanded);
        }
        // Every pop looks for the other side here (the proof needs it before a
        // pruning; finding `L` early is what makes pruning start).
        let g_other = sh.g(1 - k, x);
        if g_other.is_finite() {
            sh.offer(g + g_other, x);
        }
        let l = sh.best() * SLACK;
        if key >= l {
            return stop(End::Proved, expanded);
        }
        // h' >= 0, so only where g + F' reaches L can the other side's bound prune.
        if g + f_other >= l && g - other.heuristic(x, &()) + f_other >= l {
            continue; // pruned: no path through `x` beats `L`
        }
        if let Some(next) = open.peek2() {
            super::prefetch(mine, next as usize);
            own.prefetch(next);
        }
        if let Some(next) = open.peek() {
            super::prefetch(mine, next as usize);
            super::prefetch(sh.words[1 - k], next as usize);
            own.prefetch(next);
        }
        expanded += 1;
        if expanded.is_multiple_of(POLL_EVERY) {
            sh.expanded[k].store(expanded, Ordering::Relaxed);
            let total = expanded + sh.expanded[1 - k].load(Ordering::Relaxed);
            budget.progress.set(total);
            if budget.cancel.is_cancelled() {
                return stop(End::Stopped(StopReason::Cancelled), expanded);
            }
            if budget.deadline.is_some_and(|d| Instant::now() >= d) {
                return stop(End::Stopped(StopReason::Deadline), expanded);
            }
            if budget.max_expansions.is_some_and(|m| total > m) {
                return stop(End::Stopped(StopReason::ExpansionLimit), expanded);
            }
        }
        own.expand_into(
            x,
            &(),
            &mut SideRelax {
                own,
                mine,
                dirty,
                open: &mut open,
                g,
            },
        );
    }
}

/// One side's visitor for an expansion at cost `g`, over its own cost words.
struct SideRelax<'a, S, Q> {
    own: &'a S,
    mine: &'a [AtomicU64],
    dirty: &'a mut [u64],
    open: &'a mut Q,
    g: f64,
}

impl<S: SearchSpace<Payload = ()>, Q: KeyedList> Visit<()> for SideRelax<'_, S, Q> {
    #[inline(always)]
    fn offer(&mut self, y: u32, step: f64, (): ()) {
        self.relax(y, step, |own| own.heuristic(y, &()));
    }

    #[inline(always)]
    fn offer_eight(
        &mut self,
        next: &[u32; 8],
        step: &[f64; 8],
        valid: u8,
        (): (),
        h: impl Fn(usize) -> f64,
    ) {
        let better = super::mask8(|m| {
            improves(
                self.mine[next[m] as usize].load(Ordering::Relaxed),
                self.g + step[m],
            )
        });
        super::each_bit(valid & better, |m| self.relax(next[m], step[m], |_| h(m)));
    }
}

impl<S: SearchSpace<Payload = ()>, Q: KeyedList> SideRelax<'_, S, Q> {
    #[inline(always)]
    fn relax(&mut self, y: u32, step: f64, h: impl FnOnce(&S) -> f64) {
        let cand = self.g + step;
        if !improves(self.mine[y as usize].load(Ordering::Relaxed), cand) {
            return;
        }
        self.mine[y as usize].store(cand.to_bits(), Ordering::Relaxed);
        super::mark(self.dirty, y as usize);
        self.open.push(cand + h(self.own), cand, y);
    }
}

/// Bidirectional A* from `start` (over `forward`, whose goal is `goal`) and from
/// `goal` (over `backward`, whose goal is `start`). Both spaces must describe the
/// same reversible graph, with consistent heuristics, one goal state each and unit
/// weight. The report's book is the forward side's.
pub fn bidirectional<S: SearchSpace<Payload = ()> + Sync>(
    forward: &S,
    backward: &S,
    start: u32,
    goal: u32,
    budget: &Budget,
) -> Report<()> {
    assert!(
        S::REVERSIBLE && !S::SPARSE,
        "bidirectional search needs a reversible dense space"
    );
    let n = forward.num_states();
    let mut fw = Words::zeroed(n);
    let mut bw = Words::zeroed_as(n, 1);
    let ((f_words, f_dirty), (b_words, b_dirty)) = (fw.parts(), bw.parts());
    let sh = Shared {
        words: [atomic(f_words), atomic(b_words)],
        starts: [start, goal],
        front: [Line(AtomicU64::new(0)), Line(AtomicU64::new(0))],
        best: Line(AtomicU64::new(f64::INFINITY.to_bits())),
        meet: Mutex::new((f64::INFINITY, u32::MAX)),
        done: Line(AtomicBool::new(false)),
        expanded: [Line(AtomicU64::new(0)), Line(AtomicU64::new(0))],
    };
    // The goal's side on a thread of its own rather than `rayon::join`: a pool
    // thread waiting in a join may pick up an unrelated job meanwhile, and the plan
    // would wait for that job to finish.
    // Where no thread can be had, the start's side runs alone: plain A*.
    let ends = std::thread::scope(|scope| {
        // Each side's open list, as the one-sided search would choose it.
        let run = |k: usize, own: &S, other: &S, dirty: &mut [u64]| match own.key_span() {
            Some(span) => side(k, own, other, &sh, dirty, budget, BucketQueue::new(span)),
            None => side(k, own, other, &sh, dirty, budget, RadixQueue::default()),
        };
        let back = std::thread::Builder::new()
            .name("plan-from-goal".into())
            .spawn_scoped(scope, move || run(1, backward, forward, b_dirty));
        let fore = run(0, forward, backward, f_dirty);
        let back = match back {
            Ok(h) => h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)),
            Err(_) => (End::Yielded, 0),
        };
        [fore, back]
    });
    let expanded = ends.iter().map(|e| e.1).sum();
    let (cost, m) = *sh.meet.lock().unwrap_or_else(|e| e.into_inner());
    budget.progress.set(expanded);
    let proved = ends
        .iter()
        .any(|e| matches!(e.0, End::Proved | End::Exhausted));
    let stopped = ends.iter().find_map(|e| match e.0 {
        End::Stopped(r) => Some(r),
        _ => None,
    });
    let outcome = match stopped {
        Some(r) if !proved => Outcome::Stopped(r),
        _ if !cost.is_finite() => Outcome::Exhausted,
        _ => {
            // Each half walks back through its own side's costs; the costs of the
            // meeting state may have fallen since it was offered, to a path no dearer.
            let cost_at = |w: &[u64], origin: u32| {
                if m == origin {
                    0.0
                } else {
                    rec_g(w[m as usize])
                }
            };
            let (g0, g1) = (cost_at(&fw, start), cost_at(&bw, goal));
            let closed = |w: &[u64], j: u32| {
                let x = w[j as usize];
                (x & CLOSED_BIT != 0).then(|| rec_g(x))
            };
            let mut path = super::walk_back(forward, start, m, g0, |j| closed(&fw, j), |_| ());
            path.reverse();
            let tail = super::walk_back(backward, goal, m, g1, |j| closed(&bw, j), |_| ());
            path.extend_from_slice(&tail[1..]);
            Outcome::Found {
                path,
                cost: g0 + g1,
            }
        }
    };
    Report {
        outcome,
        expanded,
        book: Book::Dense {
            rec: fw,
            payload: vec![(); n],
            start,
        },
    }
}
