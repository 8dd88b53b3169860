//! Open lists for the engine.
//!
//! With a consistent heuristic and weight 1, the keys A* takes off its open list
//! never decrease (Dijkstra's property), so a radix heap applies: O(1) push and
//! amortised O(log C) pop, several times faster than a binary heap on grids. Float
//! keys map to u64 by their bit pattern (order-preserving for non-negative values).
//! Rounding can make a key a hair below the last one taken; such keys are clamped up
//! to it, which only reorders near-exact ties. Weighted or inconsistent heuristics
//! break monotonicity, so those searches use the binary heap.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// What the engine needs of an open list.
pub trait OpenList {
    fn push(&mut self, f: f64, g: f64, state: u32);
    /// Smallest-f entry as (g at push time, state); `None` when empty.
    fn pop(&mut self) -> Option<(f64, u32)>;
}

/// Monotone priority queue (radix heap) over non-negative f64 keys.
pub struct RadixQueue {
    last: u64,
    buckets: Vec<Vec<(u64, f64, u32)>>,
    len: usize,
}

impl Default for RadixQueue {
    fn default() -> Self {
        Self {
            last: 0,
            buckets: (0..65).map(|_| Vec::new()).collect(),
            len: 0,
        }
    }
}

#[inline]
fn bucket(key: u64, last: u64) -> usize {
    (64 - (key ^ last).leading_zeros()) as usize
}

impl OpenList for RadixQueue {
    #[inline]
    fn push(&mut self, f: f64, g: f64, state: u32) {
        debug_assert!(f >= 0.0 || f.is_nan());
        let key = f.to_bits().max(self.last);
        self.buckets[bucket(key, self.last)].push((key, g, state));
        self.len += 1;
    }

    #[inline]
    fn pop(&mut self) -> Option<(f64, u32)> {
        if self.len == 0 {
            return None;
        }
        if self.buckets[0].is_empty() {
            let i = (1..65).find(|&i| !self.buckets[i].is_empty())?;
            let moved = std::mem::take(&mut self.buckets[i]);
            self.last = moved.iter().map(|e| e.0).min().expect("non-empty bucket");
            for e in &moved {
                self.buckets[bucket(e.0, self.last)].push(*e);
            }
            // Hand the allocation back so the bucket does not grow again from zero.
            let mut moved = moved;
            moved.clear();
            if self.buckets[i].is_empty() {
                self.buckets[i] = moved;
            }
        }
        self.len -= 1;
        self.buckets[0].pop().map(|(_, g, s)| (g, s))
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
    fn pop(&mut self) -> Option<(f64, u32)> {
        self.0.pop().map(|e| (e.g, e.state))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Interleaved pushes of keys >= the last popped come out in sorted order.
        #[test]
        fn radix_queue_pops_monotone_keys_in_order(steps in prop::collection::vec((0u8..4, 0.0f64..100.0), 1..400)) {
            let mut q = RadixQueue::default();
            let mut reference: Vec<f64> = Vec::new();
            let mut last = 0.0f64;
            for (op, x) in steps {
                if op == 0 && !reference.is_empty() {
                    reference.sort_by(|a, b| b.total_cmp(a));
                    let want = reference.pop().unwrap();
                    let (g, _) = q.pop().unwrap();
                    prop_assert_eq!(g, want);
                    last = want;
                } else {
                    let k = last + x;
                    q.push(k, k, 0);
                    reference.push(k);
                }
            }
            reference.sort_by(|a, b| a.total_cmp(b));
            for want in reference {
                prop_assert_eq!(q.pop().unwrap().0, want);
            }
            prop_assert!(q.pop().is_none());
        }
    }
}
