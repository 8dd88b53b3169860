//! The dense layout's cost words: one `u64` per state holding its cost and its
//! closed flag, kept between searches in per-thread spares of which only the
//! written pages are cleared. Shared by the engine's dense store, the two-sided
//! search, which writes the same words from two threads, and the parallel settle.

use std::sync::atomic::{AtomicU8, AtomicU64};

/// A search's cost words, from and back to a per-thread spare. A large search's
/// array is tens of MB: a fresh one is faulted in page by page and unmapped again
/// when it is dropped, which costs more than clearing a reused one. Each planner
/// thread keeps the two largest arrays it has used (a two-sided search takes two),
/// each up to [`SPARE_MAX_BYTES`].
///
/// Only the pages a search writes are ever touched: every write of a word marks
/// its 4 KiB page in `dirty`, and reuse clears just those pages. So a search that
/// stays in a corridor of a large map neither faults in nor clears the rest, and
/// the process keeps only the pages its searches reached (a corner-to-corner A*
/// reaches a band around the diagonal). The array is not advised onto huge pages
/// for the same reason: a 2 MiB page would make 64 rows of a 4096-wide map
/// resident for one cell.
#[derive(Debug)]
pub(super) struct Words {
    /// Zero outside the dirty pages; as long as it was allocated.
    pub(super) buf: Vec<u64>,
    /// The search's states: `buf[..n]`.
    n: usize,
    /// One bit per [`PAGE_WORDS`] words of `buf`.
    dirty: Vec<u64>,
    /// Which array of a search this is (0, or 1 for the goal side of a two-sided
    /// search): a reused array goes back to the same role, so each side rewrites
    /// the pages it wrote last time instead of spreading over the other's.
    role: u8,
}

/// Words per dirty bit: one 4 KiB page.
const PAGE_WORDS: usize = 512;

/// Largest array a thread keeps for reuse: a 4096 x 4096 terrain's (128 MiB).
const SPARE_MAX_BYTES: usize = 128 << 20;

/// A kept array between searches: `Words` without its `Drop` (which refills the
/// spares, and must not run again while the thread's spares are torn down).
#[derive(Debug, Default)]
struct Spare {
    buf: Vec<u64>,
    dirty: Vec<u64>,
    role: u8,
}

const EMPTY_SPARE: Spare = Spare {
    buf: Vec::new(),
    dirty: Vec::new(),
    role: 0,
};

thread_local! {
    static SPARE: std::cell::RefCell<[Spare; 2]> =
        const { std::cell::RefCell::new([EMPTY_SPARE, EMPTY_SPARE]) };
}

/// Marks the page of word `i` as written.
#[inline(always)]
pub(super) fn mark(dirty: &mut [u64], i: usize) {
    let p = i / PAGE_WORDS;
    dirty[p / 64] |= 1 << (p % 64);
}

impl Words {
    /// `n` zero words: the thread's spare of the same `role` if it is large
    /// enough, else its smallest that is (with the written pages cleared), else a
    /// fresh array.
    pub(super) fn zeroed_as(n: usize, role: u8) -> Self {
        let spare = SPARE.with(|s| {
            let mut s = s.borrow_mut();
            let fit = (0..2)
                .filter(|&k| s[k].buf.len() >= n)
                .min_by_key(|&k| (s[k].role != role, s[k].buf.len()));
            fit.map(|k| std::mem::take(&mut s[k]))
        });
        match spare {
            Some(Spare { buf, dirty, .. }) => {
                let mut w = Self {
                    buf,
                    n,
                    dirty,
                    role,
                };
                w.clean();
                w
            }
            None => Self {
                buf: vec![0; n],
                n,
                dirty: vec![0; n.div_ceil(PAGE_WORDS).div_ceil(64)],
                role,
            },
        }
    }

    pub(super) fn zeroed(n: usize) -> Self {
        Self::zeroed_as(n, 0)
    }

    /// Zeroes the written pages.
    fn clean(&mut self) {
        let len = self.buf.len();
        for (k, bits) in self.dirty.iter_mut().enumerate() {
            let mut b = std::mem::take(bits);
            while b != 0 {
                let p = k * 64 + b.trailing_zeros() as usize;
                self.buf[p * PAGE_WORDS..((p + 1) * PAGE_WORDS).min(len)].fill(0);
                b &= b - 1;
            }
        }
    }

    #[inline(always)]
    pub(super) fn set(&mut self, i: usize, w: u64) {
        self.buf[..self.n][i] = w;
        mark(&mut self.dirty, i);
    }

    /// The words and the dirty map, for a writer that marks its own writes.
    pub(super) fn parts(&mut self) -> (&mut [u64], &mut [u64]) {
        (&mut self.buf[..self.n], &mut self.dirty)
    }
}

impl Drop for Words {
    fn drop(&mut self) {
        if self.buf.len() * 8 > SPARE_MAX_BYTES {
            return;
        }
        let w = Spare {
            buf: std::mem::take(&mut self.buf),
            dirty: std::mem::take(&mut self.dirty),
            role: self.role,
        };
        // `try_with`: a thread that is exiting has no spare left to fill.
        let _ = SPARE.try_with(|s| {
            let mut s = s.borrow_mut();
            // Replace the spare of the same role where this one is no smaller,
            // else the smaller spare.
            let len = |k: usize| s[k].buf.len();
            let k = (0..2)
                .find(|&k| s[k].role == w.role && len(k) > 0 && len(k) <= w.buf.len())
                .unwrap_or(usize::from(len(1) < len(0)));
            if len(k) <= w.buf.len() {
                s[k] = w;
            }
        });
    }
}

impl std::ops::Deref for Words {
    type Target = [u64];
    fn deref(&self) -> &[u64] {
        &self.buf[..self.n]
    }
}

/// The dense layout keeps a state's cost and its open/closed flag in one word, so
/// the expansion that reads one gets the other from the same cache line: 0 is
/// unseen (and the open start, whose cost is 0), a set top bit is closed, anything
/// else is an open state's cost as f64 bits. Costs are never negative, so the sign
/// bit is free.
pub(super) const CLOSED_BIT: u64 = 1 << 63;

/// Whether cost `g` would improve a state whose word is `w`, without a branch.
/// Non-negative f64s order as their bits; the start is closed before anything is
/// relaxed, so a 0 here is unseen.
#[inline(always)]
pub(super) fn improves(w: u64, g: f64) -> bool {
    (w & CLOSED_BIT == 0) & ((w == 0) | (g.to_bits() < w))
}

#[inline(always)]
pub(super) fn rec_g(w: u64) -> f64 {
    f64::from_bits(w & !CLOSED_BIT)
}

/// A search's cost words as atomics, for searches whose threads share them (the
/// two sides of `bidir` read each other's; `parallel`'s threads write one array).
/// Same size and bits as `u64` (and here the same alignment); the exclusive borrow
/// keeps out any plain access while the atomic view lives. `AtomicU64::from_mut_slice`
/// would say the same without `unsafe`, but is not stable.
pub(super) fn atomic(words: &mut [u64]) -> &[AtomicU64] {
    const { assert!(std::mem::align_of::<AtomicU64>() == std::mem::align_of::<u64>()) };
    // SAFETY: see above.
    unsafe { &*(words as *mut [u64] as *const [AtomicU64]) }
}

/// Bytes as atomics, as [`atomic`]: `AtomicU8` has the size, alignment and bits of
/// `u8` on every target.
pub(super) fn atomic_bytes(bytes: &mut [u8]) -> &[AtomicU8] {
    // SAFETY: see above.
    unsafe { &*(bytes as *mut [u8] as *const [AtomicU8]) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reused_words_come_back_zero_and_only_written_pages_are_cleared() {
        let n = 10 * PAGE_WORDS + 7;
        let mut w = Words::zeroed(n);
        for i in [0, 5, PAGE_WORDS, 3 * PAGE_WORDS + 1, n - 1] {
            w.set(i, 42);
        }
        // Pages 0, 1, 3 and the last are marked; the others were never written.
        assert_eq!(w.dirty[0], 0b1011 | 1 << 10);
        let ptr = w.buf.as_ptr();
        drop(w);
        // The spare comes back (same allocation), clean, for any size that fits.
        for m in [n, 2 * PAGE_WORDS, 1] {
            let mut w = Words::zeroed(m);
            assert_eq!(w.buf.as_ptr(), ptr);
            assert_eq!(w.len(), m);
            assert!(w.buf.iter().all(|&x| x == 0) && w.dirty.iter().all(|&d| d == 0));
            w.set(m - 1, 7);
        }
        // Larger than the spare: a fresh array.
        assert_ne!(Words::zeroed(n + PAGE_WORDS).buf.as_ptr(), ptr);
        // Two arrays of one size come back each to its own role, in either order.
        let (a, b) = (Words::zeroed_as(n, 0), Words::zeroed_as(n, 1));
        let (pa, pb) = (a.buf.as_ptr(), b.buf.as_ptr());
        drop(b);
        drop(a);
        for _ in 0..3 {
            let (b, a) = (Words::zeroed_as(n, 1), Words::zeroed_as(n, 0));
            assert_eq!((a.buf.as_ptr(), b.buf.as_ptr()), (pa, pb));
        }
    }
}
