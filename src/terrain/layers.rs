//! Per-terrain layers, computed once and shared by every job on that terrain.
//!
//! Normals and slope follow `cost-model.md` exactly: central differences where both
//! neighbours exist, the one-sided difference on the side that exists otherwise, and
//! no normal at all (the cell is not traversable) where neither does.

use super::Grid;
use rayon::prelude::*;

/// Layers derived from a [`Grid`]. A cell without a defined normal has NaN entries.
#[derive(Debug, Clone)]
pub struct Layers {
    /// Unit surface normals `normalize(-dz/dx, -dz/dy, 1)`, one per cell.
    pub normals: Vec<[f64; 3]>,
    /// Slope angle `acos(n.z)` in degrees, NaN where the normal is undefined.
    pub slope_deg: Vec<f64>,
}

/// One axis' derivative at a cell from the heights before and after it.
#[inline]
fn derivative(prev: Option<f64>, here: f64, next: Option<f64>, s: f64) -> Option<f64> {
    match (prev, next) {
        (Some(p), Some(n)) => Some((n - p) / (2.0 * s)),
        (None, Some(n)) => Some((n - here) / s),
        (Some(p), None) => Some((here - p) / s),
        (None, None) => None,
    }
}

impl Layers {
    pub fn compute(grid: &Grid) -> Self {
        let (rows, cols, s) = (grid.rows(), grid.cols(), grid.cell_size());
        let z = grid.heights();
        let at = |r: isize, c: isize| -> Option<f64> {
            if r < 0 || c < 0 || r as usize >= rows || c as usize >= cols {
                return None;
            }
            let h = z[r as usize * cols + c as usize];
            (!h.is_nan()).then_some(h)
        };
        let mut normals = vec![[f64::NAN; 3]; rows * cols];
        normals
            .par_chunks_mut(cols)
            .enumerate()
            .for_each(|(r, row_out)| {
                let r = r as isize;
                for (c, out) in row_out.iter_mut().enumerate() {
                    let c = c as isize;
                    let Some(here) = at(r, c) else { continue };
                    let dx = derivative(at(r, c - 1), here, at(r, c + 1), s);
                    let dy = derivative(at(r - 1, c), here, at(r + 1, c), s);
                    if let (Some(dx), Some(dy)) = (dx, dy) {
                        let norm = (dx * dx + dy * dy + 1.0).sqrt();
                        *out = [-dx / norm, -dy / norm, 1.0 / norm];
                    }
                }
            });
        let slope_deg = normals
            .par_iter()
            .map(|n| n[2].acos().to_degrees())
            .collect();
        Self { normals, slope_deg }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plane_of_known_tilt_has_that_slope_everywhere() {
        // z = 0.5 x: slope atan(0.5) = 26.565 deg, normal (-0.5, 0, 1)/|.|.
        let g = Grid::from_fn(5, 6, 0.7, [0.0, 0.0], |x, _| 0.5 * x).unwrap();
        let l = Layers::compute(&g);
        let expected = 0.5f64.atan().to_degrees();
        for (i, s) in l.slope_deg.iter().enumerate() {
            assert!((s - expected).abs() < 1e-9, "cell {i}: {s}");
            let n = l.normals[i];
            assert!((n[0] + 0.5 / 1.25f64.sqrt()).abs() < 1e-12);
            assert!(n[1].abs() < 1e-12);
        }
    }

    #[test]
    fn missing_neighbours_fall_back_to_one_side_or_none() {
        let nan = f64::NAN;
        // Row 0: 0 1 NaN ; cell (0,1) has left neighbour only in x.
        // Row 1: 0 NaN 5 ; cell (1,2) has neither x neighbour -> no normal.
        let g = Grid::new(2, 3, 1.0, [0.0; 2], vec![0.0, 1.0, nan, 0.0, nan, 5.0]).unwrap();
        let l = Layers::compute(&g);
        // (0,1): dx = (1 - 0)/1, dy: down missing, up (1,1) missing -> none -> NaN.
        assert!(l.slope_deg[1].is_nan());
        assert!(l.slope_deg[5].is_nan());
        // (0,0): dx = (1-0)/1 = 1, dy = (0-0)/1 = 0 -> 45 deg.
        assert!((l.slope_deg[0] - 45.0).abs() < 1e-9);
        assert!(l.slope_deg[2].is_nan());
    }
}
