//! Transparent huge pages for the big per-cell arrays.
//!
//! A search over a 2048 x 2048 terrain reads and writes ~200 MB of per-cell arrays
//! in the order of its frontier, which with 4 KiB pages misses the TLB on nearly
//! every access (and in a VM each miss is a two-level page walk), and faults in a
//! fresh zero page every 4 KiB of its own arrays. Asking the kernel for 2 MiB pages
//! (`madvise(MADV_HUGEPAGE)`, which Linux honours in its default `madvise` THP mode)
//! before the memory is first touched cuts both costs (a 2048 x 2048 search went from
//! ~0.36 to ~0.30 s here). It is only a hint: where the kernel says no, nothing
//! changes but speed.

/// Smallest allocation worth advising: below a few huge pages there is no gain.
const MIN_BYTES: usize = 8 << 20;
const HUGE: usize = 2 << 20;

/// Advises huge pages for the whole 2 MiB-aligned part of `v`'s allocation. Call it
/// right after allocating (`vec![0; n]` maps untouched zero pages), before writing.
pub fn advise<T>(v: &mut Vec<T>) {
    let bytes = v.capacity() * std::mem::size_of::<T>();
    if bytes < MIN_BYTES {
        return;
    }
    let start = v.as_mut_ptr() as usize;
    let lo = start.next_multiple_of(HUGE);
    let hi = (start + bytes) / HUGE * HUGE;
    if hi > lo {
        advise_range(lo, hi - lo);
    }
}

#[cfg(target_os = "linux")]
fn advise_range(addr: usize, len: usize) {
    // SAFETY: the range lies inside one live allocation owned by the caller's Vec;
    // MADV_HUGEPAGE changes only how its pages are backed, never their contents.
    unsafe {
        libc::madvise(addr as *mut libc::c_void, len, libc::MADV_HUGEPAGE);
    }
}

#[cfg(not(target_os = "linux"))]
fn advise_range(_addr: usize, _len: usize) {}

/// A zero-filled vector of `n` elements, advised for huge pages.
pub fn zeroed<T: Clone + Default>(n: usize) -> Vec<T> {
    let mut v = vec![T::default(); n];
    advise(&mut v);
    v
}
