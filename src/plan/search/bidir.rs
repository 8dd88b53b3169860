//! Bidirectional A* on two threads: one search from the start, one from the goal,
//! each with its own cost words and open list. It is the engine's A* run twice over
//! a [`SearchSpace`] that is [`SearchSpace::REVERSIBLE`] (so the search from the
//! goal walks the same moves at the same costs), with the symmetric pruning of NBA*
//! (Pijls and Post, 2009):
//!
//! - every state a side takes off its open list is checked against the other side's
//!   cost for it: their sum is a path, and the cheapest, `L`, is kept;
//! - a popped state `x` is not expanded when `g(x) + h(x) >= L` or
//!   `g(x) - h'(x) + F' >= L` (`h'` the other side's heuristic, `F'` a key it took
//!   off its list): no path through `x` can then beat `L`.
//!
//! A side ends the pair when it takes its own goal off the list, when its keys
//! reach `L`, or when its list runs dry; `L` is then the optimum.
//!
//! The sides run in lockstep rounds of [`ROUND`] pops each and meet between rounds.
//! Within a round a side reads nothing the other is writing: only its own cost
//! words and what both agreed at the last meeting (`L`, the other's last key, the
//! other's expansions). At the meeting, when neither writes, each looks up the
//! other's costs of the states it popped in the round, and both fold the two
//! offers in the same fixed order. So every round is a function of the last
//! meeting alone, and the result, path and tie-breaks included, is the same
//! whichever side runs faster, and the same on one thread (where no second thread
//! can be started, the sides take turns). Why `L` is optimal with the other side's
//! key and `L` a round old, see `ARCHITECTURE.md`. Comparisons against `L` leave a
//! relative slack of 1e-10 for rounding in the keys.

use super::budget::{Budget, POLL_EVERY, StopReason};
use super::engine::walk_back;
use super::queue::{BucketQueue, KeyedList, RadixQueue};
use super::report::{Outcome, Report};
use super::space::{SearchSpace, Visit, each_bit, mask8, prefetch};
use super::store::Book;
use super::words::{CLOSED_BIT, Words, atomic, improves, mark, rec_g};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

/// Keys within this relative distance of `L` are not taken as proof: rounding in
/// g + h is some 1e-13 relative, so this never prunes an optimal path.
const SLACK: f64 = 1.0 + 1e-10;

/// Pops per side between meetings (some 0.3 ms of search). A meeting costs a
/// look-up per popped state and two waits for the other side; a longer round
/// costs at most a round of extra search at the end, with `L` found a round late.
pub const ROUND: usize = 4096;

/// A meeting count that says the other side has gone (it panicked).
const GONE: u64 = u64::MAX;

/// A side's cost of `s` at a meeting (infinity where it has none yet). A zero word
/// is an unreached state: each side's origin is its first pop, closed (a nonzero
/// word) before the first meeting.
#[inline(always)]
fn cost_in(words: &[AtomicU64], s: u32) -> f64 {
    let w = words[s as usize].load(Ordering::Relaxed);
    if w == 0 { f64::INFINITY } else { rec_g(w) }
}

/// How one side ended.
#[derive(Debug, Clone, Copy, PartialEq)]
enum End {
    /// It proved `L` optimal (or infinite: nothing reachable).
    Proved,
    Exhausted,
    Stopped(StopReason),
}

/// What a side brings to a meeting.
#[derive(Debug, Clone, Copy)]
struct Offer {
    /// The cheapest path through a state it popped this round, and that state.
    cost: f64,
    meet: u32,
    /// The key it last took off its list.
    key: f64,
    expanded: u64,
    end: Option<End>,
}

/// What both sides know after a meeting: the same values on both.
#[derive(Debug, Clone, Copy)]
struct Agreed {
    best: f64,
    meet: u32,
    front: [f64; 2],
    expanded: [u64; 2],
    ends: [Option<End>; 2],
}

impl Agreed {
    const START: Agreed = Agreed {
        best: f64::INFINITY,
        meet: u32::MAX,
        front: [0.0; 2],
        expanded: [0; 2],
        ends: [None; 2],
    };

    /// Folds in the sides' offers, side 0's first; an equal cost keeps the earlier.
    fn fold(mut self, offers: [Offer; 2]) -> Agreed {
        for (k, o) in offers.into_iter().enumerate() {
            if o.cost < self.best {
                (self.best, self.meet) = (o.cost, o.meet);
            }
            self.front[k] = o.key;
            self.expanded[k] = o.expanded;
            self.ends[k] = o.end;
        }
        self
    }

    fn over(&self) -> bool {
        self.ends.iter().any(Option::is_some)
    }
}

/// One side: A* from `origin` over `own`, pruning against the other side. On
/// cache lines of its own: the two sides' states sit side by side, and what one
/// writes on every pop (its list, its counts) must not take a line from the other.
#[repr(align(128))]
struct Side<'a, S, Q> {
    k: usize,
    own: &'a S,
    other: &'a S,
    mine: &'a [AtomicU64],
    dirty: &'a mut [u64],
    open: Q,
    /// The states taken off the list this round (stale entries aside), with costs.
    popped: Vec<(u32, f64)>,
    expanded: u64,
    key: f64,
    end: Option<End>,
}

impl<'a, S: SearchSpace<Payload = ()>, Q: KeyedList> Side<'a, S, Q> {
    fn new(
        k: usize,
        (own, other): (&'a S, &'a S),
        origin: u32,
        (mine, dirty): (&'a [AtomicU64], &'a mut [u64]),
        mut open: Q,
    ) -> Self {
        open.push(own.heuristic(origin, &()), 0.0, origin);
        // The origin's word is written (closed) without a relaxation.
        mark(dirty, origin as usize);
        Side {
            k,
            own,
            other,
            mine,
            dirty,
            open,
            popped: Vec::with_capacity(ROUND),
            expanded: 0,
            key: 0.0,
            end: None,
        }
    }

    /// Up to [`ROUND`] pops, against what was agreed at the last meeting.
    fn round(&mut self, a: &Agreed, budget: &Budget) {
        let k = self.k;
        let l = a.best * SLACK;
        let f_other = a.front[1 - k];
        for _ in 0..ROUND {
            let Some((key, x)) = self.open.pop_entry() else {
                self.end = Some(End::Exhausted);
                return;
            };
            let w = self.mine[x as usize].load(Ordering::Relaxed);
            if w & CLOSED_BIT != 0 {
                continue; // stale entry
            }
            self.mine[x as usize].store(w | CLOSED_BIT, Ordering::Relaxed);
            let g = f64::from_bits(w);
            // The first entry of a state to come off is its latest: key = g + h(x).
            let key = f64::from_bits(key);
            self.key = key;
            // Every popped state is looked up on the other side at the meeting (the
            // proof needs it of a pruned one; finding `L` is what starts pruning).
            // The goal is the other side's origin, where its cost is 0.
            self.popped.push((x, g));
            if self.own.is_goal(x) || key >= l {
                self.end = Some(End::Proved);
                return;
            }
            // h' >= 0, so only where g + F' reaches L can the other side's bound prune.
            if g + f_other >= l && g - self.other.heuristic(x, &()) + f_other >= l {
                continue; // pruned: no path through `x` beats `L`
            }
            for next in [self.open.peek2(), self.open.peek()].into_iter().flatten() {
                prefetch(self.mine, next as usize);
                self.own.prefetch(next);
            }
            self.expanded += 1;
            if self.expanded.is_multiple_of(POLL_EVERY) {
                let total = self.expanded + a.expanded[1 - k];
                budget.progress.set(total);
                let over = budget.max_expansions.is_some_and(|m| total > m);
                let stop = budget
                    .interruption()
                    .or(over.then_some(StopReason::ExpansionLimit));
                if let Some(r) = stop {
                    self.end = Some(End::Stopped(r));
                    return;
                }
            }
            self.own.expand_into(
                x,
                &(),
                &mut SideRelax {
                    own: self.own,
                    mine: self.mine,
                    dirty: &mut *self.dirty,
                    open: &mut self.open,
                    g,
                },
            );
        }
    }

    /// This round's offer, the other side's costs read (`theirs`) while it is not
    /// writing them: the first of equally cheap meetings.
    fn offer(&mut self, theirs: &[AtomicU64]) -> Offer {
        const AHEAD: usize = 16;
        let (mut cost, mut meet) = (f64::INFINITY, u32::MAX);
        for (j, &(x, g)) in self.popped.iter().enumerate() {
            if let Some(&(ahead, _)) = self.popped.get(j + AHEAD) {
                prefetch(theirs, ahead as usize);
            }
            let c = g + cost_in(theirs, x);
            if c < cost {
                (cost, meet) = (c, x);
            }
        }
        self.popped.clear();
        Offer {
            cost,
            meet,
            key: self.key,
            expanded: self.expanded,
            end: self.end,
        }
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
        _: impl Fn(usize),
        h: impl Fn(usize) -> f64,
    ) {
        let better = mask8(|m| {
            improves(
                self.mine[next[m] as usize].load(Ordering::Relaxed),
                self.g + step[m],
            )
        });
        each_bit(valid & better, |m| self.relax(next[m], step[m], |_| h(m)));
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
        mark(self.dirty, y as usize);
        self.open.push(cand + h(self.own), cand, y);
    }
}

/// A value on a cache line of its own: what one side writes must not share a line
/// with what the other reads.
#[repr(align(128))]
struct Line<T>(T);

/// Where the two threads meet: how many meetings each has reached, and its offer.
struct Meeting {
    reached: [Line<AtomicU64>; 2],
    offers: [Mutex<Option<Offer>>; 2],
}

impl Meeting {
    /// Side `k` reaches meeting `n` and waits for the other; false if it has gone.
    /// Release and acquire: what each wrote before is visible to the other after.
    fn reach(&self, k: usize, n: u64) -> bool {
        self.reached[k].0.store(n, Ordering::Release);
        let mut waits = 0u32;
        loop {
            let theirs = self.reached[1 - k].0.load(Ordering::Acquire);
            if theirs >= n {
                return theirs != GONE;
            }
            // Spin while the other is surely running; give the core away when it
            // seems not to be (a loaded machine), rather than burn it.
            waits = waits.saturating_add(1);
            if waits < 1 << 10 {
                std::hint::spin_loop();
            } else if waits < 1 << 14 {
                std::thread::yield_now();
            } else {
                std::thread::sleep(Duration::from_micros(50));
            }
        }
    }
}

/// Tells the other side this one has gone, when it unwinds.
struct Leave<'a>(&'a AtomicU64);

impl Drop for Leave<'_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.0.store(GONE, Ordering::Release);
        }
    }
}

/// Side `side.k`'s thread: rounds and meetings until a side ends. None when the
/// other side has gone.
fn drive<S: SearchSpace<Payload = ()>, Q: KeyedList>(
    side: &mut Side<'_, S, Q>,
    theirs: &[AtomicU64],
    m: &Meeting,
    budget: &Budget,
) -> Option<Agreed> {
    let k = side.k;
    let _leave = Leave(&m.reached[k].0);
    let mut a = Agreed::START;
    for n in 1.. {
        side.round(&a, budget);
        // Both have stopped writing: read the other's costs.
        if !m.reach(k, 2 * n - 1) {
            return None;
        }
        let mine = side.offer(theirs);
        *m.offers[k].lock().unwrap_or_else(|e| e.into_inner()) = Some(mine);
        // Both offers are in; the next write to either comes after the other's next
        // round, so after it has read this one.
        if !m.reach(k, 2 * n) {
            return None;
        }
        let other = *m.offers[1 - k].lock().unwrap_or_else(|e| e.into_inner());
        let other = other.expect("an offer before the meeting");
        a = a.fold(if k == 0 { [mine, other] } else { [other, mine] });
        if a.over() {
            return Some(a);
        }
    }
    unreachable!("rounds end when a side does")
}

/// How many threads the two sides get. The result is the same either way.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Threads {
    /// The goal's side on a thread of its own (one thread where none can be had).
    Two,
    /// The sides take turns on the calling thread.
    One,
}

/// Bidirectional A* from `start` (over `forward`, whose goal is `goal`) and from
/// `goal` (over `backward`, whose goal is `start`), on two threads. Both spaces
/// must describe the same reversible graph, with consistent heuristics, one goal
/// state each and unit weight. The report's book is the forward side's.
pub fn bidirectional<S: SearchSpace<Payload = ()> + Sync>(
    forward: &S,
    backward: &S,
    start: u32,
    goal: u32,
    budget: &Budget,
) -> Report<()> {
    bidirectional_on(forward, backward, (start, goal), budget, Threads::Two)
}

/// [`bidirectional`], on as many threads as asked.
pub fn bidirectional_on<S: SearchSpace<Payload = ()> + Sync>(
    forward: &S,
    backward: &S,
    (start, goal): (u32, u32),
    budget: &Budget,
    threads: Threads,
) -> Report<()> {
    assert!(
        S::REVERSIBLE && !S::SPARSE,
        "bidirectional search needs a reversible dense space"
    );
    let n = forward.num_states();
    let mut fw = Words::zeroed(n);
    let mut bw = Words::zeroed_as(n, 1);
    let ((f_words, f_dirty), (b_words, b_dirty)) = (fw.parts(), bw.parts());
    let ends = Ends {
        spaces: [(forward, backward), (backward, forward)],
        origins: [start, goal],
        words: [atomic(f_words), atomic(b_words)],
    };
    // Each side's open list, as the one-sided search would choose it.
    let agreed = match (forward.key_span(), backward.key_span()) {
        (Some(a), Some(b)) => ends.run(
            [f_dirty, b_dirty],
            [BucketQueue::new(a), BucketQueue::new(b)],
            budget,
            threads,
        ),
        _ => ends.run(
            [f_dirty, b_dirty],
            [RadixQueue::default(), RadixQueue::default()],
            budget,
            threads,
        ),
    };
    let expanded = agreed.expanded.iter().sum();
    budget.progress.set(expanded);
    let (cost, m) = (agreed.best, agreed.meet);
    let proved = agreed
        .ends
        .iter()
        .any(|e| matches!(e, Some(End::Proved | End::Exhausted)));
    let stopped = agreed.ends.iter().find_map(|e| match e {
        Some(End::Stopped(r)) => Some(*r),
        _ => None,
    });
    let outcome = match stopped {
        Some(r) if !proved => Outcome::Stopped(r),
        _ if !cost.is_finite() => Outcome::Exhausted,
        _ => {
            // Each half walks back through its own side's costs; the costs of the
            // meeting state may have fallen since it was offered, to a path no dearer
            // (an origin's word is closed at cost 0).
            let (g0, g1) = (rec_g(fw[m as usize]), rec_g(bw[m as usize]));
            let closed = |w: &[u64], j: u32| {
                let x = w[j as usize];
                (x & CLOSED_BIT != 0).then(|| rec_g(x))
            };
            let mut path = walk_back(forward, start, m, g0, |j| closed(&fw, j), |_| ());
            path.reverse();
            let tail = walk_back(backward, goal, m, g1, |j| closed(&bw, j), |_| ());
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
            parent: Vec::new(),
            payload: vec![(); n],
            start,
        },
    }
}

/// What the two sides are over: side `k` searches `spaces[k].0` from `origins[k]`
/// (pruning with `spaces[k].1`) and writes `words[k]`.
struct Ends<'a, S> {
    spaces: [(&'a S, &'a S); 2],
    origins: [u32; 2],
    words: [&'a [AtomicU64]; 2],
}

impl<'a, S: SearchSpace<Payload = ()> + Sync> Ends<'a, S> {
    /// Runs the two sides to the end, with these open lists, each reading the
    /// other's words at the meetings.
    fn run<Q: KeyedList + Send>(
        &self,
        [d0, d1]: [&'a mut [u64]; 2],
        [q0, q1]: [Q; 2],
        budget: &Budget,
        threads: Threads,
    ) -> Agreed {
        let side = |k: usize, dirty, open| {
            let (space, words) = (self.spaces[k], self.words[k]);
            Side::new(k, space, self.origins[k], (words, dirty), open)
        };
        let (mut fore, mut back) = (side(0, d0, q0), side(1, d1, q1));
        let [w0, w1] = self.words;
        if threads == Threads::Two {
            let m = Meeting {
                reached: [Line(AtomicU64::new(0)), Line(AtomicU64::new(0))],
                offers: [Mutex::new(None), Mutex::new(None)],
            };
            // The goal's side on a thread of its own rather than `rayon::join`: a
            // pool thread waiting in a join may pick up an unrelated job meanwhile,
            // and the plan would wait for that job to finish.
            let two = std::thread::scope(|scope| {
                let (m, back) = (&m, &mut back);
                let other = std::thread::Builder::new()
                    .name("plan-from-goal".into())
                    .spawn_scoped(scope, move || drive(back, w0, m, budget))
                    .ok()?;
                let mine = drive(&mut fore, w1, m, budget);
                let theirs = other
                    .join()
                    .unwrap_or_else(|p| std::panic::resume_unwind(p));
                // A side sees the other gone only when it panicked, resumed above.
                Some(mine.or(theirs).expect("both sides end at the same meeting"))
            });
            if let Some(a) = two {
                return a;
            }
            // No thread could be started (nothing has run yet): take turns.
        }
        let mut a = Agreed::START;
        loop {
            fore.round(&a, budget);
            back.round(&a, budget);
            a = a.fold([fore.offer(w1), back.offer(w0)]);
            if a.over() {
                return a;
            }
        }
    }
}
