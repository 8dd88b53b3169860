//! Open lists for the engine.
//!
//! With a consistent heuristic and weight 1, the keys A* takes off its open list
//! never decrease (Dijkstra's property), so a radix heap applies: O(1) push and
//! amortised O(levels) pop. Float keys map to u64 by their bit pattern
//! (order-preserving for non-negative values). The radix levels look only at the
//! keys' high bits and the lowest level is an exact four-ary heap, so the order is
//! exact, ties included; a key a hair below the last one taken (rounding in g + h)
//! simply joins that exact level. Weighted or inconsistent heuristics break
//! monotonicity, so those searches use the binary heap.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// What the engine needs of an open list.
pub trait OpenList {
    /// Entries come off in key order. False for [`SettleQueue`](super::settle::SettleQueue), which gives a
    /// bucket's states in any order: the engine then cannot end a bounded search at
    /// the first key past its bound, and skips such states instead.
    const IN_ORDER: bool = true;
    /// Queues `state` under key `f`; `g` only breaks ties where a queue can.
    fn push(&mut self, f: f64, g: f64, state: u32);
    /// The state of the smallest-f entry; `None` when empty. The engine reads the
    /// state's cost from its own records, so entries stay small.
    fn pop(&mut self) -> Option<u32>;
    /// The state [`OpenList::pop`] would return now, where that is cheap to know, so
    /// the engine can fetch its records while it expands the current state.
    fn peek(&self) -> Option<u32> {
        None
    }

    /// The state popped after [`OpenList::peek`]'s, unless a cheaper one is pushed
    /// meanwhile; `None` where unknown or cheap to know only in part.
    fn peek2(&self) -> Option<u32> {
        None
    }
}

/// A monotone open list that gives back the key an entry was queued under, which
/// the two-sided search publishes as its front.
pub trait KeyedList: OpenList {
    /// The smallest entry: its key (as f64 bits) and state.
    fn pop_entry(&mut self) -> Option<(u64, u32)>;
}

/// Four-ary min-heap over `(key, state)` with f64 keys as their bits (order-preserving
/// for non-negative values): exact order for any keys, and the next state is
/// always known ([`OpenList::peek`]), which lets the engine prefetch it. Four
/// children per node keep the heap shallow and each sift step within a cache line.
#[derive(Default)]
pub struct QuadHeap {
    heap: Vec<(u64, u32)>,
}

impl QuadHeap {
    #[inline]
    fn is_empty(&self) -> bool {
        self.heap.is_empty()
    }

    /// Pushes under a key already turned into its bits.
    #[inline]
    fn push_bits(&mut self, key: u64, state: u32) {
        let item = (key, state);
        let h = &mut self.heap;
        let mut i = h.len();
        h.push(item);
        while i > 0 {
            let p = (i - 1) / 4;
            if h[p].0 <= item.0 {
                break;
            }
            h[i] = h[p];
            i = p;
        }
        h[i] = item;
    }
}

impl OpenList for QuadHeap {
    #[inline]
    fn push(&mut self, f: f64, _g: f64, state: u32) {
        debug_assert!(f >= 0.0 || f.is_nan());
        self.push_bits(f.to_bits(), state);
    }

    #[inline]
    fn pop(&mut self) -> Option<u32> {
        self.pop_entry().map(|e| e.1)
    }

    #[inline]
    fn peek(&self) -> Option<u32> {
        self.heap.first().map(|e| e.1)
    }

    /// The smallest of the root's children: the next after the root.
    #[inline]
    fn peek2(&self) -> Option<u32> {
        let h = &self.heap;
        let end = h.len().min(5);
        (1..end).min_by_key(|&j| h[j].0).map(|j| h[j].1)
    }
}

impl QuadHeap {
    /// The smallest entry, key (as bits) and state.
    #[inline]
    fn pop_entry(&mut self) -> Option<(u64, u32)> {
        let h = &mut self.heap;
        let top = *h.first()?;
        let last = h.pop().expect("non-empty");
        let n = h.len();
        if n == 0 {
            return Some(top);
        }
        // Sift the last item down from the root through the hole.
        let mut i = 0;
        loop {
            let c = 4 * i + 1;
            if c >= n {
                break;
            }
            let end = (c + 4).min(n);
            let mut m = c;
            for j in c + 1..end {
                if h[j].0 < h[m].0 {
                    m = j;
                }
            }
            if h[m].0 >= last.0 {
                break;
            }
            h[i] = h[m];
            i = m;
        }
        h[i] = last;
        Some(top)
    }
}

/// Low key bits the radix levels ignore: keys that agree above them (within about
/// one part in 2^20, 1 mm at a cost of 1 km) share level 0, which orders them
/// exactly. Fewer levels means fewer moves per entry, which is what a radix heap
/// spends its time on with f64 keys (52 mantissa bits, so up to 52 moves each).
const SHIFT: u32 = 32;
const LEVELS: usize = (64 - SHIFT) as usize + 1;

/// Monotone priority queue over non-negative f64 keys: a radix heap on the keys'
/// high bits, whose level 0 (every entry that agrees with the last key taken off
/// above the ignored bits) is a [`QuadHeap`] on the exact keys. So the order is
/// exact, pushes are O(1) and pops amortised O(levels) plus a small heap's log.
pub struct RadixQueue {
    /// High bits of the last level-0 refill; every queued key is at least this.
    last: u64,
    near: QuadHeap,
    buckets: Vec<Vec<(u64, u32)>>,
    /// Bit l set where level l (>= 1) may be non-empty, so a refill finds the
    /// lowest one with one instruction instead of a scan over the levels.
    nonempty: u64,
    len: usize,
}

impl Default for RadixQueue {
    fn default() -> Self {
        Self {
            last: 0,
            near: QuadHeap::default(),
            buckets: (0..LEVELS).map(|_| Vec::new()).collect(),
            nonempty: 0,
            len: 0,
        }
    }
}

#[inline]
fn level(high: u64, last: u64) -> usize {
    (64 - (high ^ last).leading_zeros()) as usize
}

impl OpenList for RadixQueue {
    #[inline]
    fn push(&mut self, f: f64, _g: f64, state: u32) {
        debug_assert!(f >= 0.0 || f.is_nan());
        let key = f.to_bits();
        // A key whose high bits fall a hair below `last` (rounding in g + h) joins
        // level 0, where it is ordered exactly among its near-equals.
        let high = (key >> SHIFT).max(self.last);
        let l = level(high, self.last);
        if l == 0 {
            self.near.push_bits(key, state);
        } else {
            self.buckets[l].push((key, state));
            self.nonempty |= 1 << l;
        }
        self.len += 1;
        if self.near.is_empty() {
            self.refill();
        }
    }

    #[inline]
    fn pop(&mut self) -> Option<u32> {
        self.pop_entry().map(|e| e.1)
    }

    #[inline]
    fn peek(&self) -> Option<u32> {
        self.near.peek()
    }
}

impl KeyedList for RadixQueue {
    #[inline]
    fn pop_entry(&mut self) -> Option<(u64, u32)> {
        let top = self.near.pop_entry()?;
        self.len -= 1;
        // Refill at once rather than on the next pop, so `peek` always knows the
        // next state. Keys pushed later with high bits below the new `last` land in
        // level 0, which is exactly ordered and below every other level, so the
        // order stays exact.
        if self.near.is_empty() && self.len > 0 {
            self.refill();
        }
        Some(top)
    }
}

impl RadixQueue {
    /// Moves the lowest non-empty level down: its smallest high bits become `last`
    /// and the entries that share them go to level 0.
    fn refill(&mut self) {
        if self.nonempty == 0 {
            return;
        }
        let i = self.nonempty.trailing_zeros() as usize;
        self.nonempty &= !(1 << i);
        let mut moved = std::mem::take(&mut self.buckets[i]);
        self.last = moved
            .iter()
            .map(|e| e.0 >> SHIFT)
            .min()
            .expect("non-empty bucket");
        for &(key, state) in &moved {
            let l = level(key >> SHIFT, self.last);
            if l == 0 {
                self.near.push_bits(key, state);
            } else {
                self.buckets[l].push((key, state));
                self.nonempty |= 1 << l;
            }
        }
        // Hand the allocation back so the bucket does not grow again from zero.
        moved.clear();
        if self.buckets[i].is_empty() {
            self.buckets[i] = moved;
        }
    }
}

/// Buckets in a [`BucketQueue`]'s ring. Their width is the space's key span over
/// this, so a bucket holds a few entries on the grids measured (about 2 at 2048^2)
/// and the ring's heads take 64 KiB.
const RING: usize = 1 << 14;
const NIL: u32 = u32::MAX;

/// One ring entry; `next` links the entries of a bucket (or the free list).
#[derive(Clone, Copy)]
struct Node {
    key: u64,
    state: u32,
    next: u32,
}

/// Monotone priority queue for spaces that bound how far above the smallest open key
/// a new key can land ([`super::SearchSpace::key_span`]): a ring of fixed-width
/// buckets over the next `span` of keys (Dial's buckets), whose current bucket is a
/// [`QuadHeap`] on the exact keys. Each entry is written once into its bucket and
/// moved once into the heap, where a radix heap moves it once per level it falls
/// through (~5 times on the 2048^2 bench). The order stays exact, ties included:
/// buckets are a monotone function of the key and are emptied in order, and a key
/// at or below the current bucket (rounding in g + h) joins the heap. Keys past the
/// ring (an edge dearer than the span assumed) wait in an overflow list, moved into
/// the ring when the ring reaches them.
pub struct BucketQueue {
    /// Buckets per unit key.
    scale: f64,
    /// The bucket `near` holds; every queued key's bucket is at least this.
    cur: u64,
    near: QuadHeap,
    /// First node of each ring bucket, for buckets `cur + 1 .. cur + RING`.
    heads: Vec<u32>,
    /// Bit set where a ring bucket is non-empty.
    bits: Vec<u64>,
    nodes: Vec<Node>,
    free: u32,
    overflow: Vec<(u64, u32)>,
    overflow_min: u64,
    len: usize,
}

/// Buckets beyond any finite key of interest; infinite and NaN keys share it (and the
/// heap orders them by their bits, as [`RadixQueue`] does).
pub(super) const LAST_BUCKET: u64 = 1 << 62;

impl BucketQueue {
    /// A queue for keys that land at most about `span` above the smallest queued one.
    pub fn new(span: f64) -> Self {
        debug_assert!(span > 0.0 && span.is_finite());
        Self {
            scale: RING as f64 / span,
            cur: 0,
            near: QuadHeap::default(),
            heads: vec![NIL; RING],
            bits: vec![0; RING / 64],
            nodes: Vec::new(),
            free: NIL,
            overflow: Vec::new(),
            overflow_min: u64::MAX,
            len: 0,
        }
    }

    #[inline]
    fn bucket(&self, key: u64) -> u64 {
        let x = f64::from_bits(key) * self.scale;
        // `as` truncates, a monotone map; NaN fails the comparison.
        if x < LAST_BUCKET as f64 {
            x as u64
        } else {
            LAST_BUCKET
        }
    }

    /// Files an entry under its bucket `b > cur`.
    #[inline]
    fn file(&mut self, b: u64, key: u64, state: u32) {
        if b - self.cur >= RING as u64 {
            self.overflow.push((key, state));
            self.overflow_min = self.overflow_min.min(b);
            return;
        }
        let slot = (b as usize) & (RING - 1);
        let node = Node {
            key,
            state,
            next: self.heads[slot],
        };
        let at = if self.free != NIL {
            let at = self.free;
            self.free = self.nodes[at as usize].next;
            self.nodes[at as usize] = node;
            at
        } else {
            self.nodes.push(node);
            (self.nodes.len() - 1) as u32
        };
        self.heads[slot] = at;
        self.bits[slot / 64] |= 1 << (slot % 64);
    }

    /// Moves ring bucket `b` (which must be `cur`) into the heap.
    fn take(&mut self, b: u64) {
        let slot = (b as usize) & (RING - 1);
        let mut at = std::mem::replace(&mut self.heads[slot], NIL);
        self.bits[slot / 64] &= !(1 << (slot % 64));
        while at != NIL {
            let n = self.nodes[at as usize];
            self.near.push_bits(n.key, n.state);
            self.nodes[at as usize].next = self.free;
            self.free = at;
            at = n.next;
        }
    }

    /// The first non-empty ring bucket after `cur`.
    fn next_in_ring(&self) -> Option<u64> {
        next_set_bucket(&self.bits, self.cur)
    }

    /// Makes the next non-empty bucket current and fills the heap from it.
    fn advance(&mut self) {
        let ring = self.next_in_ring();
        if self.overflow.is_empty() || ring.is_some_and(|b| b < self.overflow_min) {
            if let Some(b) = ring {
                self.cur = b;
                self.take(b);
            }
            return;
        }
        // The overflow's lowest bucket comes first. Every ring bucket is at or after
        // it and within RING of it, so the ring stays valid around the new `cur`.
        let b = self.overflow_min;
        self.cur = b;
        if ring == Some(b) {
            self.take(b);
        }
        let mut rest = std::mem::take(&mut self.overflow);
        self.overflow_min = u64::MAX;
        for (key, state) in rest.drain(..) {
            let kb = self.bucket(key);
            if kb <= b {
                self.near.push_bits(key, state);
            } else {
                self.file(kb, key, state);
            }
        }
        if self.overflow.is_empty() {
            self.overflow = rest;
        }
    }
}

impl KeyedList for BucketQueue {
    #[inline]
    fn pop_entry(&mut self) -> Option<(u64, u32)> {
        let top = self.near.pop_entry()?;
        self.len -= 1;
        // Refill at once, so `peek` always knows the next state.
        if self.near.is_empty() && self.len > 0 {
            self.advance();
        }
        Some(top)
    }
}

impl OpenList for BucketQueue {
    #[inline]
    fn push(&mut self, f: f64, _g: f64, state: u32) {
        debug_assert!(f >= 0.0 || f.is_nan());
        let key = f.to_bits();
        let b = self.bucket(key);
        if self.len == 0 {
            self.cur = b;
        }
        if b <= self.cur {
            self.near.push_bits(key, state);
        } else {
            self.file(b, key, state);
        }
        self.len += 1;
        if self.near.is_empty() {
            self.advance();
        }
    }

    #[inline]
    fn pop(&mut self) -> Option<u32> {
        self.pop_entry().map(|e| e.1)
    }

    #[inline]
    fn peek(&self) -> Option<u32> {
        self.near.peek()
    }

    #[inline]
    fn peek2(&self) -> Option<u32> {
        self.near.peek2()
    }
}

#[derive(Clone, Copy)]
struct Entry {
    f: f64,
    g: f64,
    state: u32,
}

impl PartialEq for Entry {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Entry {
    /// Max-heap order: smallest f first; among equal f the larger g (deeper) first.
    fn cmp(&self, o: &Self) -> Ordering {
        o.f.total_cmp(&self.f)
            .then_with(|| self.g.total_cmp(&o.g))
            .then_with(|| o.state.cmp(&self.state))
    }
}

/// General priority queue (binary heap) for non-monotone keys.
#[derive(Default)]
pub struct HeapQueue(BinaryHeap<Entry>);

impl OpenList for HeapQueue {
    #[inline]
    fn push(&mut self, f: f64, g: f64, state: u32) {
        self.0.push(Entry { f, g, state });
    }
    #[inline]
    fn pop(&mut self) -> Option<u32> {
        self.0.pop().map(|e| e.state)
    }
}

/// The first bucket after `cur` whose bit is set in a ring of `64 * bits.len()`
/// buckets (a power of two), where bucket `b` sits at slot `b` modulo the ring:
/// shared by the bucket queues.
pub(super) fn next_set_bucket(bits: &[u64], cur: u64) -> Option<u64> {
    let words = bits.len();
    let ring = words * 64;
    let here = (cur as usize) & (ring - 1);
    let from = (here + 1) & (ring - 1);
    let (w0, b0) = (from / 64, from % 64);
    for step in 0..=words {
        let w = (w0 + step) % words;
        let mut word = bits[w];
        if step == 0 {
            word &= !0u64 << b0;
        }
        if word != 0 {
            let slot = w * 64 + word.trailing_zeros() as usize;
            let ahead = (slot + ring - here) & (ring - 1);
            return Some(cur + ahead as u64);
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Any keys, interleaved with pops, come out of the four-ary heap in order,
        /// and `peek` names what `pop` returns.
        #[test]
        fn quad_heap_pops_in_order(steps in prop::collection::vec((0u8..3, 0.0f64..100.0), 1..400)) {
            pops_in_order(QuadHeap::default(), &steps, false)?;
        }

        /// Interleaved pushes of keys >= the last popped come out in sorted order.
        #[test]
        fn radix_queue_pops_monotone_keys_in_order(steps in prop::collection::vec((0u8..4, 0.0f64..100.0), 1..400)) {
            pops_in_order(RadixQueue::default(), &steps, true)?;
        }

        /// The same for the bucket ring, with spans from far narrower than the keys'
        /// (most entries overflow) to far wider (a few buckets hold everything).
        #[test]
        fn bucket_queue_pops_monotone_keys_in_order(
            steps in prop::collection::vec((0u8..4, 0.0f64..100.0), 1..400),
            span in prop::sample::select(vec![1e-3, 0.5, 30.0, 1e4]),
        ) {
            pops_in_order(BucketQueue::new(span), &steps, true)?;
        }
    }

    /// Replays `steps` on `q`: op 0 pops (when anything is queued), any other op
    /// pushes `x`, or with `monotone` the last popped key plus `x` (op 3: minus a
    /// hair). Every pop must return the smallest queued key, `peek` must name it,
    /// `peek2` (where it answers) a state with the next smallest key, and the queue
    /// must drain in order.
    fn pops_in_order(
        mut q: impl OpenList,
        steps: &[(u8, f64)],
        monotone: bool,
    ) -> Result<(), TestCaseError> {
        // Each push's key, by the state number it was pushed as.
        let mut keys: Vec<f64> = Vec::new();
        let mut reference: Vec<f64> = Vec::new();
        let mut last = 0.0f64;
        for &(op, x) in steps {
            if op == 0 && !reference.is_empty() {
                reference.sort_by(|a, b| b.total_cmp(a));
                let want = reference.pop().unwrap();
                if let Some(second) = q.peek2() {
                    prop_assert_eq!(Some(&keys[second as usize]), reference.last());
                }
                let peeked = q.peek().unwrap();
                let got = q.pop().unwrap();
                prop_assert_eq!(peeked, got);
                prop_assert_eq!(keys[got as usize], want);
                last = want;
            } else {
                let k = match (monotone, op) {
                    (false, _) => x,
                    // A hair below the last key taken, as rounding in g + h gives.
                    (true, 3) => (last - x * 1e-13).max(0.0),
                    (true, _) => last + x,
                };
                q.push(k, k, keys.len() as u32);
                keys.push(k);
                reference.push(k);
            }
        }
        reference.sort_by(|a, b| a.total_cmp(b));
        for want in reference {
            prop_assert_eq!(keys[q.pop().unwrap() as usize], want);
        }
        prop_assert!(q.pop().is_none());
        Ok(())
    }
}
