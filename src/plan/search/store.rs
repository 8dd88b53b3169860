//! Per-state bookkeeping of one search behind one trait ([`Store`]), in two
//! layouts: [`Dense`] flat arrays over every state (the grid), and [`Sparse`], an
//! open-addressing table over the reached states only (SE(2) bins, see
//! [`SearchSpace::SPARSE`](super::space::SearchSpace::SPARSE)). What a store
//! keeps after the search is its [`Book`], which the report reads.

use super::space::prefetch;
use super::words::{CLOSED_BIT, Words, improves, rec_g};

pub(super) const NO_PARENT: u32 = u32::MAX;

/// A sparse node's state byte (the dense layout keeps it in the cost word).
const OPEN: u8 = 1;
pub(super) const CLOSED: u8 = 2;

/// Per-state bookkeeping of one search: g, parent, state byte and payload. `Slot`
/// is where a state's record lives (its index in the dense layout).
pub(super) trait Store<P: Copy + Default> {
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
    /// See [`SearchSpace::prefetch`](super::space::SearchSpace::prefetch).
    #[inline(always)]
    fn prefetch(&self, _s: u32) {}
}

/// What the store kept, in either layout.
#[derive(Debug)]
pub(super) enum Book<P> {
    Dense {
        rec: Words,
        /// Empty for a reversible space (its paths are walked back from costs).
        parent: Vec<u32>,
        payload: Vec<P>,
        start: u32,
    },
    Sparse(Sparse<P>),
}

/// Flat arrays over all states: the grid's layout, where most states get reached.
pub(super) struct Dense<P> {
    /// Cost and open/closed flag, see [`CLOSED_BIT`].
    rec: Words,
    /// Empty when the space is
    /// [`SearchSpace::REVERSIBLE`](super::space::SearchSpace::REVERSIBLE).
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
            parent: self.parent,
            payload: self.payload,
            start: self.start,
        }
    }
}

#[derive(Debug, Clone, Copy)]
pub(super) struct SparseNode<P> {
    id: u32,
    pub(super) state: u8,
    parent: u32,
    pub(super) g: f64,
    pub(super) payload: P,
}

/// Reached states only: `nodes` in order of first reach, and an open-addressing
/// table (linear probing, at most half full) from state to index in `nodes`.
#[derive(Debug)]
pub(super) struct Sparse<P> {
    keys: Vec<u32>,
    index: Vec<u32>,
    mask: usize,
    pub(super) nodes: Vec<SparseNode<P>>,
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
    pub(super) fn find(&self, s: u32) -> Option<usize> {
        let mut i = self.home(s);
        loop {
            match self.keys[i] {
                k if k == s => return Some(self.index[i] as usize),
                EMPTY => return None,
                _ => i = (i + 1) & self.mask,
            }
        }
    }

    /// The parent recorded with a reached state.
    pub(super) fn parent_of(&self, s: u32) -> Option<u32> {
        self.find(s).map(|k| self.nodes[k].parent)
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
