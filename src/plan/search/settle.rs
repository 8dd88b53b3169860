//! The open list of a raster-wide Dijkstra whose moves all cost more than a
//! known bound: Dial's buckets, each settled in any order ([`SettleQueue`]).

use super::queue::{LAST_BUCKET, OpenList, next_set_bucket};

/// Buckets in a [`SettleQueue`]'s ring: keys up to this many widths above the
/// current bucket are filed directly (a grid move costs a few widths).
const SETTLE_RING: usize = 1 << 8;

/// Open list for a search without a heuristic whose moves all cost more than
/// twice `width` ([`super::SearchSpace::settle_width`]): keys are cut into
/// buckets of that width (Dial's buckets, as wide as the moves allow), taken in
/// order, and the states of one bucket come off in any order, with no heap at all.
/// That is exact: a state in the current bucket cannot lower another there (the
/// move between them costs more than the bucket is wide), so every state it gives
/// has its final cost, as from an ordered list, and a state expanded from it lands
/// two buckets on at least. Only which of several predecessors of exactly equal cost
/// a state keeps may differ from an ordered list's. Keys must not fall below the
/// current bucket (the engine's never do; the first bucket is 0): one in it (the
/// start's own moves, which may cost less) joins it. Keys past the ring wait in an
/// overflow list. Entries are bare states.
pub struct SettleQueue {
    /// Buckets per unit key.
    scale: f64,
    /// The bucket being settled; every queued key's bucket is at least this.
    cur: u64,
    /// Its states, taken from the end.
    now: Vec<u32>,
    /// Buckets `cur + 1 .. cur + SETTLE_RING`, at their bucket modulo the ring.
    ring: Vec<Vec<u32>>,
    /// Bit set where a ring bucket is non-empty.
    bits: [u64; SETTLE_RING / 64],
    /// (bucket, state) beyond the ring.
    overflow: Vec<(u64, u32)>,
    overflow_min: u64,
    len: usize,
}

impl SettleQueue {
    /// A queue for buckets `width` wide (see the type).
    pub fn new(width: f64) -> Self {
        debug_assert!(width > 0.0 && width.is_finite());
        Self {
            scale: 1.0 / width,
            cur: 0,
            now: Vec::new(),
            ring: (0..SETTLE_RING).map(|_| Vec::new()).collect(),
            bits: [0; SETTLE_RING / 64],
            overflow: Vec::new(),
            overflow_min: u64::MAX,
            len: 0,
        }
    }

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

    /// Files a state under its bucket `b > cur`.
    #[inline(always)]
    fn file(&mut self, b: u64, state: u32) {
        if b - self.cur >= SETTLE_RING as u64 {
            self.overflow.push((b, state));
            self.overflow_min = self.overflow_min.min(b);
            return;
        }
        let slot = (b as usize) & (SETTLE_RING - 1);
        self.ring[slot].push(state);
        self.bits[slot / 64] |= 1 << (slot % 64);
    }

    /// The first non-empty ring bucket after `cur`.
    fn next_in_ring(&self) -> Option<u64> {
        next_set_bucket(&self.bits, self.cur)
    }

    /// Makes the next non-empty bucket current (`now` is empty, the queue not).
    fn advance(&mut self) {
        let ring = self.next_in_ring();
        let from_overflow =
            !self.overflow.is_empty() && ring.is_none_or(|b| b >= self.overflow_min);
        let b = match ring {
            _ if from_overflow => self.overflow_min,
            Some(b) => b,
            None => return,
        };
        self.cur = b;
        if ring == Some(b) {
            let slot = (b as usize) & (SETTLE_RING - 1);
            // Swapped, so each bucket keeps an allocation for its next turn.
            std::mem::swap(&mut self.now, &mut self.ring[slot]);
            self.bits[slot / 64] &= !(1 << (slot % 64));
        }
        if from_overflow {
            // Every ring bucket is at or after `b` and within the ring of it.
            let mut rest = std::mem::take(&mut self.overflow);
            self.overflow_min = u64::MAX;
            for (kb, state) in rest.drain(..) {
                if kb == b {
                    self.now.push(state);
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

impl OpenList for SettleQueue {
    const IN_ORDER: bool = false;

    #[inline]
    fn push(&mut self, f: f64, _g: f64, state: u32) {
        let b = self.bucket(f);
        if b <= self.cur {
            self.now.push(state);
        } else {
            self.file(b, state);
        }
        self.len += 1;
    }

    /// The next bucket is taken only when one is popped from, after the last
    /// expansion's pushes: taken earlier, it could be later than one of those.
    #[inline]
    fn pop(&mut self) -> Option<u32> {
        if self.now.is_empty() {
            if self.len == 0 {
                return None;
            }
            self.advance();
        }
        let state = self.now.pop()?;
        self.len -= 1;
        Some(state)
    }

    #[inline]
    fn peek(&self) -> Option<u32> {
        self.now.last().copied()
    }

    #[inline]
    fn peek2(&self) -> Option<u32> {
        self.now.len().checked_sub(2).map(|i| self.now[i])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// The settle queue takes its buckets in order, any order within one: each
        /// pop is in the lowest non-empty bucket, and `peek` names it.
        #[test]
        fn settle_queue_pops_bucket_by_bucket(
            steps in prop::collection::vec((0u8..4, 0.0f64..100.0), 1..400),
            width in prop::sample::select(vec![1e-3, 0.5, 30.0, 1e4]),
        ) {
            settles_in_bucket_order(width, &steps)?;
        }
    }

    /// Replays `steps` on a [`SettleQueue`] of buckets `width` wide: op 0
    /// pops, other ops push the last popped key plus `x` (op 3: minus a hair).
    /// A state's bucket is its key's, or the current one (the last popped's, 0 at
    /// first) where that is later; every pop must be in the lowest queued bucket,
    /// `peek` (where it answers) must name it, and the queue must drain.
    fn settles_in_bucket_order(width: f64, steps: &[(u8, f64)]) -> Result<(), TestCaseError> {
        let mut q = SettleQueue::new(width);
        // (state, bucket, key) queued; the current bucket; the last popped key.
        let mut queued: Vec<(u32, u64, f64)> = Vec::new();
        let (mut next, mut cur, mut last) = (0u32, 0u64, 0.0f64);
        let pop = |q: &mut SettleQueue, queued: &mut Vec<(u32, u64, f64)>| {
            let lowest = queued.iter().map(|e| e.1).min().unwrap();
            let peeked = q.peek();
            let got = q.pop().unwrap();
            if let Some(p) = peeked {
                prop_assert_eq!(p, got);
            }
            let at = queued.iter().position(|e| e.0 == got).unwrap();
            prop_assert_eq!(queued[at].1, lowest, "state {} popped out of turn", got);
            let e = queued.swap_remove(at);
            Ok((e.1, e.2))
        };
        for &(op, x) in steps {
            if op == 0 && !queued.is_empty() {
                (cur, last) = pop(&mut q, &mut queued)?;
            } else {
                let k: f64 = if op == 3 {
                    (last - x * 1e-13).max(0.0)
                } else {
                    last + x
                };
                q.push(k, k, next);
                queued.push((next, q.bucket(k).max(cur), k));
                next += 1;
            }
        }
        while !queued.is_empty() {
            pop(&mut q, &mut queued)?;
        }
        prop_assert!(q.pop().is_none());
        Ok(())
    }
}
