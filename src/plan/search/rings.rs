//! The parallel settle's plumbing ([`super::parallel`]): each thread's ring of
//! buckets, and the barrier at which the threads agree between buckets.

use super::queue::next_set_bucket;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Condvar, Mutex};

/// Buckets in a thread's ring: keys up to this many buckets above the current one
/// are filed directly (a grid move costs a few).
pub(super) const RING: usize = 1 << 8;

/// Spins at a barrier before a thread sleeps there: a few times the spread of
/// the threads' ends of a bucket (a chunk or so), far less than a time slice, so
/// where the machine is shared and the thread waited for has lost its core, the
/// waiting one gives up its own instead of spinning the slice away.
const SPINS: u32 = 1 << 11;

/// No bucket: a thread's ring is empty.
pub(super) const NONE: u64 = u64::MAX;

/// A barrier that spins, then sleeps, and that a thread which panics breaks (so
/// the others stop instead of waiting forever).
pub(super) struct Barrier {
    arrived: AtomicUsize,
    round: AtomicUsize,
    /// Threads taking part (less the ones that could not be started).
    pub(super) parties: AtomicUsize,
    broken: AtomicBool,
    /// Threads asleep at the barrier, and where they sleep.
    sleepers: AtomicUsize,
    lock: Mutex<()>,
    wake: Condvar,
}

impl Barrier {
    pub(super) fn new(parties: usize) -> Self {
        Self {
            arrived: AtomicUsize::new(0),
            round: AtomicUsize::new(0),
            parties: AtomicUsize::new(parties),
            broken: AtomicBool::new(false),
            sleepers: AtomicUsize::new(0),
            lock: Mutex::new(()),
            wake: Condvar::new(),
        }
    }

    /// Waits for every party; false where the barrier is broken.
    pub(super) fn wait(&self) -> bool {
        let round = self.round.load(Ordering::Acquire);
        if self.arrived.fetch_add(1, Ordering::AcqRel) + 1 == self.parties.load(Ordering::Acquire) {
            self.arrived.store(0, Ordering::Relaxed);
            self.round.store(round + 1, Ordering::SeqCst);
            // A sleeper counts itself before it last looks at the round (both
            // SeqCst), so either it sees the new round or it is seen here.
            if self.sleepers.load(Ordering::SeqCst) > 0 {
                let _g = self.lock.lock().unwrap_or_else(|e| e.into_inner());
                self.wake.notify_all();
            }
            return !self.broken.load(Ordering::Relaxed);
        }
        for _ in 0..SPINS {
            if self.round.load(Ordering::Acquire) != round {
                return !self.broken.load(Ordering::Relaxed);
            }
            std::hint::spin_loop();
        }
        let mut g = self.lock.lock().unwrap_or_else(|e| e.into_inner());
        self.sleepers.fetch_add(1, Ordering::SeqCst);
        while self.round.load(Ordering::SeqCst) == round && !self.broken.load(Ordering::SeqCst) {
            g = self.wake.wait(g).unwrap_or_else(|e| e.into_inner());
        }
        self.sleepers.fetch_sub(1, Ordering::SeqCst);
        !self.broken.load(Ordering::Relaxed)
    }

    /// Marks the barrier broken and wakes every sleeper.
    fn break_it(&self) {
        self.broken.store(true, Ordering::SeqCst);
        let _g = self.lock.lock().unwrap_or_else(|e| e.into_inner());
        self.wake.notify_all();
    }
}

/// Breaks the barrier if its thread unwinds.
pub(super) struct Breaker<'a>(pub(super) &'a Barrier);

impl Drop for Breaker<'_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.0.break_it();
        }
    }
}

/// One thread's queued states by bucket: buckets `from .. from + RING` at their
/// bucket modulo the ring, later ones in an overflow list.
pub(super) struct Ring {
    slots: Vec<Vec<u32>>,
    bits: [u64; RING / 64],
    overflow: Vec<(u64, u32)>,
    overflow_min: u64,
    /// The current bucket: nothing queued here is below it.
    from: u64,
}

impl Ring {
    pub(super) fn new() -> Self {
        Self {
            slots: (0..RING).map(|_| Vec::new()).collect(),
            bits: [0; RING / 64],
            overflow: Vec::new(),
            overflow_min: NONE,
            from: 0,
        }
    }

    #[inline(always)]
    pub(super) fn file(&mut self, b: u64, state: u32) {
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
    pub(super) fn first(&self) -> u64 {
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
    pub(super) fn take(&mut self, b: u64, into: &mut Vec<u32>) {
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

    /// Empties the ring into `out` as (bucket, state).
    pub(super) fn drain_into(&mut self, out: &mut Vec<(u64, u32)>) {
        let here = (self.from as usize) & (RING - 1);
        for slot in 0..RING {
            if self.bits[slot / 64] >> (slot % 64) & 1 != 0 {
                let b = self.from + ((slot + RING - here) & (RING - 1)) as u64;
                out.extend(self.slots[slot].drain(..).map(|s| (b, s)));
            }
        }
        self.bits = [0; RING / 64];
        out.append(&mut self.overflow);
        self.overflow_min = NONE;
    }
}
