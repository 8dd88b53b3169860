//! What a node type implements to be searched ([`SearchSpace`]), how the engine
//! is handed its moves ([`Visit`]), and the branch-free and prefetch helpers the
//! spaces and the engine share in their inner loops.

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

    /// As [`SearchSpace::expand`], to a visitor that may take several moves at
    /// once ([`Visit::offer_eight`]). Default: each move on its own.
    #[inline(always)]
    fn expand_into(&self, state: u32, payload: &Self::Payload, v: &mut impl Visit<Self::Payload>) {
        self.expand(state, payload, &mut |j, step, p| v.offer(j, step, p));
    }

    /// Opt-in: keep bookkeeping for reached states only. True when a search is
    /// expected to reach few of the `num_states()` states, as in SE(2), where 72
    /// heading bins over 147k cells make 10.6M states of which a plan touches
    /// thousands: dense arrays (with a payload that is not all-zero bytes) would take
    /// longer to fill than the search takes to run. The engine then finds its records
    /// through an open-addressing hash table grown by doubling. Default false: the
    /// grid's dense arrays, untouched.
    const SPARSE: bool = false;

    /// Opt-in: giving a goal state a cost ends the search at once, instead of when
    /// that state comes off the open list. Hybrid-A* wants this (Dolgov et al., Nav2,
    /// MATLAB): the first feasible analytic shot at the goal is taken, which is what
    /// makes it fast; the path is then not A*-optimal. Default false: plain A*.
    const GOAL_ON_GENERATION: bool = false;

    /// A hint: `state` is likely the next to be expanded, so the space may start
    /// loading what [`SearchSpace::expand`] will read for it. Default: nothing.
    #[inline(always)]
    fn prefetch(&self, _state: u32) {}

    /// Names to `f` the states other than `state` whose records expanding `state`
    /// will read (its neighbours off the cache line of its own), so the engine can
    /// fetch those ahead too. Default: none.
    #[inline(always)]
    fn prefetch_records(&self, _state: u32, _f: impl FnMut(u32)) {}

    /// Opt-in: every move has a reverse move of the bit-identical cost (the grid:
    /// the cost model is symmetric, and its arithmetic is too). The engine then keeps
    /// no parent per state, 4 B per cell less to zero and write: it walks a path back
    /// from the goal through the expanded neighbours whose cost plus the move's
    /// equals the current cost exactly. Default false: parents are stored.
    const REVERSIBLE: bool = false;

    /// Opt-in: the search ends (as exhausted) when the cost of the state it takes
    /// next is above this; a cost-distance search with a bound stops there instead
    /// of settling the whole map. Default: no bound, compiled away.
    #[inline(always)]
    fn cost_cutoff(&self) -> f64 {
        f64::INFINITY
    }

    /// Opt-in: some states are dead ends at some costs ([`SearchSpace::pruned`]).
    const PRUNES: bool = false;

    /// A state settled at cost `g` that must not be expanded: a cost-distance
    /// search under a budget, where a state reached only above it is unreachable
    /// and nothing may be reached through it. Read only with `PRUNES`.
    #[inline(always)]
    fn pruned(&self, _state: u32, _g: f64) -> bool {
        false
    }

    /// About how far above the smallest open key a newly queued key can land: an
    /// edge's cost plus the heuristic's drop across it, so with a consistent
    /// heuristic every open key lies within this of the smallest. Where a space
    /// can say, the monotone open list is a ring of buckets this wide in all
    /// ([`queue::BucketQueue`](super::queue::BucketQueue)); a key beyond it is
    /// still ordered exactly, only later moved. Default `None`: a radix heap,
    /// which needs no bound.
    fn key_span(&self) -> Option<f64> {
        None
    }

    /// Opt-in, for a space searched without a heuristic (Dijkstra) whose moves
    /// all cost more than twice this, but for the start's own: the open list may
    /// then settle keys a bucket of this width at a time, each bucket's states in
    /// any order ([`settle::SettleQueue`](super::settle::SettleQueue), no heap). The
    /// costs are an ordered search's, bit for bit; of several predecessors giving
    /// a state exactly the same cost, the one recorded may differ. Default `None`.
    fn settle_width(&self) -> Option<f64> {
        None
    }

    /// For the parallel settle ([`parallel`](super::parallel)) of a reversible
    /// space: the payload a state keeps when its cost comes over the reverse of a
    /// move that [`SearchSpace::expand`] offers it with payload `p`. Default: `p`.
    #[inline(always)]
    fn reversed(&self, p: Self::Payload) -> Self::Payload {
        p
    }
}

/// What a search does with the moves out of a state ([`SearchSpace::expand_into`]).
pub trait Visit<P> {
    /// A move to `next` of cost `step`.
    fn offer(&mut self, next: u32, step: f64, payload: P);

    /// Eight moves at once, those with bit m of `valid` set: `next[m]` at cost
    /// `step[m]` with payload `payload(m)` (the others' entries are to be
    /// ignored), with `h(m)` the heuristic of `next[m]` as
    /// [`SearchSpace::heuristic`] gives it, cheaper. A visitor that can test its
    /// records for all eight without a branch each overrides this.
    #[inline(always)]
    fn offer_eight(
        &mut self,
        next: &[u32; 8],
        step: &[f64; 8],
        valid: u8,
        payload: impl Fn(usize) -> P,
        _h: impl Fn(usize) -> f64,
    ) {
        each_bit(valid, |m| self.offer(next[m], step[m], payload(m)));
    }
}

/// The mask of the `m` in 0..8 where `f(m)` holds, computed without a branch.
#[inline(always)]
pub(crate) fn mask8(mut f: impl FnMut(usize) -> bool) -> u8 {
    (0..8).fold(0, |bits, m| bits | u8::from(f(m)) << m)
}

/// Calls `f` with the index of every set bit of `bits`, lowest first.
#[inline(always)]
pub(crate) fn each_bit(mut bits: u8, mut f: impl FnMut(usize)) {
    while bits != 0 {
        f(bits.trailing_zeros() as usize);
        bits &= bits - 1;
    }
}

/// A visitor that takes every move: a plain `emit` callback.
pub(crate) struct EveryMove<F>(pub F);

impl<P, F: FnMut(u32, f64, P)> Visit<P> for EveryMove<F> {
    #[inline(always)]
    fn offer(&mut self, next: u32, step: f64, payload: P) {
        (self.0)(next, step, payload)
    }
}

/// Asks the CPU to start loading the cache line of `slice[i]` (nothing if `i` is
/// out of range, or off x86-64). A large search spends much of its time waiting for
/// the records of the state it just popped; fetching the next one's while the
/// current one is expanded hides some of that wait (a few per cent at 2048^2).
#[inline(always)]
pub(crate) fn prefetch<T>(slice: &[T], i: usize) {
    #[cfg(target_arch = "x86_64")]
    if let Some(x) = slice.get(i) {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        // SAFETY: a prefetch is only a hint; it never faults, and the pointer is
        // to a live element anyway.
        #[allow(unused_unsafe)]
        unsafe {
            _mm_prefetch::<_MM_HINT_T0>((x as *const T).cast::<i8>())
        };
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (slice, i);
}
