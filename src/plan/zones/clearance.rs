//! Clearance masks, computed once per terrain and limits: the cells nearer than
//! `clearance_m` to an impassable cell, from an exact Euclidean distance transform.
//!
//! A fleet replanning on one map asks for the same clearance over and over, and the
//! transform is the costliest part of an overlay (several passes over every cell),
//! so masks are kept in a small process-wide cache keyed by the terrain's content
//! id, the clearance and the set of impassable cells itself (compared in full, not
//! just by hash, so a hit is always the exact answer). The cache holds at most
//! [`CACHE_BYTES`]; the least recently used masks go first.

use super::raster;
use std::hash::{Hash, Hasher};
use std::sync::{Arc, Mutex};

/// Memory the cache may hold (sources plus masks, one byte per cell each).
pub const CACHE_BYTES: usize = 256 << 20;

struct Entry {
    terrain: String,
    clearance_bits: u64,
    digest: u64,
    source: Arc<[bool]>,
    mask: Arc<[bool]>,
}

static CACHE: Mutex<Vec<Entry>> = Mutex::new(Vec::new());

/// A hash of the source set, 64 cells to a word (hashing cell by cell would cost
/// as much as the transform saves).
fn digest(source: &[bool]) -> u64 {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    source.len().hash(&mut h);
    for chunk in source.chunks(64) {
        let word = chunk
            .iter()
            .enumerate()
            .fold(0u64, |w, (k, &b)| w | (u64::from(b) << k));
        h.write_u64(word);
    }
    h.finish()
}

/// Per cell, whether it is open (`!source`) yet nearer than `clearance_cells`
/// (in cells) to a `source` cell.
pub fn near(
    terrain_id: &str,
    source: Vec<bool>,
    rows: usize,
    cols: usize,
    clearance_cells: f64,
) -> Arc<[bool]> {
    let bits = clearance_cells.to_bits();
    let d = digest(&source);
    {
        let mut cache = CACHE.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(i) = cache.iter().position(|e| {
            e.clearance_bits == bits
                && e.digest == d
                && e.terrain == terrain_id
                && *e.source == source[..]
        }) {
            // Most recently used last.
            let e = cache.remove(i);
            let mask = e.mask.clone();
            cache.push(e);
            return mask;
        }
    }
    let d2 = raster::squared_distance(&source, rows, cols);
    let c2 = clearance_cells * clearance_cells;
    let mask: Arc<[bool]> = (0..source.len())
        .map(|i| !source[i] && d2[i] < c2)
        .collect();
    let bytes = 2 * source.len();
    if bytes <= CACHE_BYTES {
        let mut cache = CACHE.lock().unwrap_or_else(|e| e.into_inner());
        let mut held: usize = cache.iter().map(|e| 2 * e.source.len()).sum();
        while held + bytes > CACHE_BYTES && !cache.is_empty() {
            held -= 2 * cache.remove(0).source.len();
        }
        cache.push(Entry {
            terrain: terrain_id.to_string(),
            clearance_bits: bits,
            digest: d,
            source: source.into(),
            mask: mask.clone(),
        });
    }
    mask
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cached_mask_is_the_computed_one_and_sources_are_told_apart() {
        let (rows, cols) = (20, 30);
        let mut source = vec![false; rows * cols];
        source[5 * cols + 7] = true;
        let id = "test-clearance-cache";
        let a = near(id, source.clone(), rows, cols, 2.5);
        let b = near(id, source.clone(), rows, cols, 2.5);
        assert!(Arc::ptr_eq(&a, &b), "the second ask is a hit");
        // Brute force: open cells within 2.5 cells of (5, 7).
        for i in 0..rows * cols {
            let (r, c) = ((i / cols) as f64, (i % cols) as f64);
            let d = ((r - 5.0).powi(2) + (c - 7.0).powi(2)).sqrt();
            assert_eq!(a[i], !source[i] && d < 2.5, "cell {i}");
        }
        let mut other = source.clone();
        other[0] = true;
        let c = near(id, other, rows, cols, 2.5);
        assert!(!Arc::ptr_eq(&a, &c) && c[1] && !a[1]);
        let e = near(id, source, rows, cols, 1.0);
        assert!(!Arc::ptr_eq(&a, &e) && !e[5 * cols + 9] && a[5 * cols + 9]);
    }
}
