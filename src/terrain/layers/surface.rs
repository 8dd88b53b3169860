//! Surface records: each cell's unit normal without its z, and its height, from
//! central or one-sided differences (`cost-model.md`); the slope and the normal's
//! z are derived from a record where they are read.

use crate::terrain::grid::Grid;
use rayon::prelude::*;

/// The slope angle of a unit normal with z component `nz`, in degrees (NaN for a
/// NaN normal): the cost model's `acos(n.z)`, the one definition every slope test
/// and display uses.
#[inline]
pub fn slope_deg_of(nz: f64) -> f64 {
    nz.acos().to_degrees()
}

/// The z component of a unit normal from its x and y: `sqrt(1 - n_x^2 - n_y^2)`,
/// NaN where they are. The absolute value only matters for a near-vertical normal,
/// where rounding may leave the difference a hair below zero.
#[inline(always)]
pub fn nz_of(nx: f64, ny: f64) -> f64 {
    (1.0 - nx * nx - ny * ny).abs().sqrt()
}

/// A surface record's unit normal (z derived, [`nz_of`]) and height.
#[inline(always)]
pub fn normal_and_z(rec: [f64; 3]) -> ([f64; 3], f64) {
    let [nx, ny, z] = rec;
    ([nx, ny, nz_of(nx, ny)], z)
}

/// The surface records `[n_x, n_y, z]` of every cell, row-parallel.
pub(super) fn surface(grid: &Grid) -> Vec<[f64; 3]> {
    let (rows, cols, s) = (grid.rows(), grid.cols(), grid.cell_size());
    let z = grid.heights();
    // Every cell is written below, so the zeroed allocation needs no NaN pre-fill.
    let mut surface = crate::hugepages::zeroed::<[f64; 3]>(rows * cols);
    surface
        .par_chunks_mut(cols)
        .enumerate()
        .for_each(|(r, row)| {
            let at = |rr: isize, c: isize| -> Option<f64> {
                (rr >= 0 && (rr as usize) < rows && c >= 0 && (c as usize) < cols)
                    .then(|| z[rr as usize * cols + c as usize])
                    .and_then(some)
            };
            let ri = r as isize;
            for (c, n) in row.iter_mut().enumerate() {
                let here = z[r * cols + c];
                let ci = c as isize;
                let d = (!here.is_nan()).then(|| {
                    let dx = derivative(at(ri, ci - 1), here, at(ri, ci + 1), s);
                    let dy = derivative(at(ri - 1, ci), here, at(ri + 1, ci), s);
                    dx.zip(dy)
                });
                *n = match d.flatten() {
                    Some((dx, dy)) => {
                        let norm = (dx * dx + dy * dy + 1.0).sqrt();
                        [-dx / norm, -dy / norm, here]
                    }
                    None => [f64::NAN, f64::NAN, here],
                };
            }
        });
    surface
}

/// One axis' derivative at a cell from the heights before and after it.
#[inline]
pub(super) fn derivative(prev: Option<f64>, here: f64, next: Option<f64>, s: f64) -> Option<f64> {
    match (prev, next) {
        (Some(p), Some(n)) => Some((n - p) / (2.0 * s)),
        (None, Some(n)) => Some((n - here) / s),
        (Some(p), None) => Some((here - p) / s),
        (None, None) => None,
    }
}

#[inline]
pub(super) fn some(h: f64) -> Option<f64> {
    (!h.is_nan()).then_some(h)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derived_nz_keeps_nan_and_survives_a_cliff() {
        assert!(nz_of(f64::NAN, f64::NAN).is_nan());
        // A gradient of 1e9: n_x^2 rounds to 1, and n_z is still a tiny non-NaN.
        let norm = (1e18f64 + 1.0).sqrt();
        let nz = nz_of(-1e9 / norm, 0.0);
        assert!((0.0..1e-7).contains(&nz), "{nz}");
        assert_eq!(nz_of(0.0, 0.0), 1.0);
    }
}
