//! What a wheel meets: the largest step to a neighbour and the roughness (RMS
//! residual of a least-squares plane over a window), f32 per cell, in one pass over
//! the 3 x 3 neighbourhoods (a larger roughness window takes a second).

use crate::terrain::grid::Grid;
use rayon::prelude::*;

/// The default roughness window: the 3 x 3 neighbourhood the other layers use.
pub const DEFAULT_ROUGHNESS_WINDOW: usize = 3;
/// Largest roughness window: beyond it a "local" plane is no longer local, and the
/// cost (window squared per cell) stops being reasonable for a large terrain.
pub const MAX_ROUGHNESS_WINDOW: usize = 31;

/// Checks a roughness window size, saying what is allowed.
pub fn check_window(window: usize) -> Result<usize, String> {
    if window % 2 == 1 && (3..=MAX_ROUGHNESS_WINDOW).contains(&window) {
        Ok(window)
    } else {
        Err(format!(
            "the roughness window must be odd and between 3 and {MAX_ROUGHNESS_WINDOW} cells (got {window})"
        ))
    }
}

/// What a wheel meets: step height and roughness, f32 per cell.
#[derive(Debug, Clone)]
pub(super) struct Wheel {
    pub(super) step_m: Vec<f32>,
    pub(super) roughness_m: Vec<f32>,
}

/// Least-squares plane `z = a + b x + c y` through points given relative to the
/// window centre; returns the RMS residual. Falls back to a line, then to the mean,
/// where the points do not span a plane (a one-row grid, holes), because fewer
/// unknowns still give the honest residual of the best such surface.
fn plane_residual(pts: &[(f64, f64, f64)]) -> f64 {
    let n = pts.len() as f64;
    if pts.len() <= 1 {
        return 0.0;
    }
    let (mut sx, mut sy, mut sz, mut sxx, mut sxy, mut syy, mut sxz, mut syz) =
        (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for &(x, y, z) in pts {
        sx += x;
        sy += y;
        sz += z;
        sxx += x * x;
        sxy += x * y;
        syy += y * y;
        sxz += x * z;
        syz += y * z;
    }
    // Centre the sums: the system decouples into the mean and a 2 x 2 for (b, c).
    let (mx, my, mz) = (sx / n, sy / n, sz / n);
    let cxx = sxx - n * mx * mx;
    let cyy = syy - n * my * my;
    let cxy = sxy - n * mx * my;
    let cxz = sxz - n * mx * mz;
    let cyz = syz - n * my * mz;
    let scale = cxx.max(cyy).max(f64::MIN_POSITIVE);
    let det = cxx * cyy - cxy * cxy;
    let (b, c) = if det > 1e-9 * scale * scale {
        ((cxz * cyy - cyz * cxy) / det, (cyz * cxx - cxz * cxy) / det)
    } else if cxx > 1e-9 * scale {
        (cxz / cxx, 0.0)
    } else if cyy > 1e-9 * scale {
        (0.0, cyz / cyy)
    } else {
        (0.0, 0.0)
    };
    let ss: f64 = pts
        .iter()
        .map(|&(x, y, z)| {
            let e = z - (mz + b * (x - mx) + c * (y - my));
            e * e
        })
        .sum();
    (ss / n).sqrt()
}

/// Roughness of every cell over a `window` x `window` neighbourhood (odd, checked by
/// the caller with [`check_window`]).
pub fn roughness(grid: &Grid, window: usize) -> Vec<f32> {
    let (rows, cols, s) = (grid.rows(), grid.cols(), grid.cell_size());
    let z = grid.heights();
    let k = (window / 2) as isize;
    let mut out = vec![f32::NAN; rows * cols];
    out.par_chunks_mut(cols).enumerate().for_each_init(
        || Vec::with_capacity(window * window),
        |pts, (r, row)| {
            for (c, o) in row.iter_mut().enumerate() {
                let here = z[r * cols + c];
                if here.is_nan() {
                    continue;
                }
                pts.clear();
                for dr in -k..=k {
                    let rr = r as isize + dr;
                    if rr < 0 || rr as usize >= rows {
                        continue;
                    }
                    for dc in -k..=k {
                        let cc = c as isize + dc;
                        if cc < 0 || cc as usize >= cols {
                            continue;
                        }
                        let h = z[rr as usize * cols + cc as usize];
                        if !h.is_nan() {
                            pts.push((dc as f64 * s, dr as f64 * s, h - here));
                        }
                    }
                }
                *o = plane_residual(pts) as f32;
            }
        },
    );
    out
}

/// RMS residual of the plane fit over a full 3 x 3 window. The symmetric window
/// decouples the fit, with sum x^2 = sum y^2 = 6 in cell units, and heights taken
/// relative to the centre keep the subtraction free of cancellation:
/// residual sum of squares = szz - sz^2 / 9 - (sxz^2 + syz^2) / 6.
#[inline]
fn full_window_roughness(w: &[[f64; 3]; 3], here: f64) -> f32 {
    let (mut sz, mut szz, mut sxz, mut syz) = (0.0, 0.0, 0.0, 0.0);
    for (dr, wr) in w.iter().enumerate() {
        for (dc, &h) in wr.iter().enumerate() {
            let d = h - here;
            sz += d;
            szz += d * d;
            sxz += (dc as f64 - 1.0) * d;
            syz += (dr as f64 - 1.0) * d;
        }
    }
    let ss = szz - sz * sz * (1.0 / 9.0) - (sxz * sxz + syz * syz) * (1.0 / 6.0);
    (ss.max(0.0) * (1.0 / 9.0)).sqrt() as f32
}

impl Wheel {
    /// Step and roughness in one pass over the 3 x 3 neighbourhoods, row-parallel; a
    /// roughness window other than 3 x 3 takes a second pass.
    pub(super) fn compute(grid: &Grid, roughness_window: usize) -> Self {
        let (rows, cols, s) = (grid.rows(), grid.cols(), grid.cell_size());
        let z = grid.heights();
        let n = rows * cols;
        // Zeroed allocations come straight from the allocator's zero pages; every
        // cell is written below, so no NaN pre-fill pass is needed.
        let mut step_m = crate::hugepages::zeroed::<f32>(n);
        let mut roughness_m = crate::hugepages::zeroed::<f32>(n);
        let fused_roughness = roughness_window == 3;
        step_m
            .par_chunks_mut(cols)
            .zip(roughness_m.par_chunks_mut(cols))
            .enumerate()
            .for_each(|(r, (st_row, ro_row))| {
                // The three rows around r, NaN beyond the edges.
                let row_at = |rr: isize| -> Option<&[f64]> {
                    (rr >= 0 && (rr as usize) < rows)
                        .then(|| &z[rr as usize * cols..(rr as usize + 1) * cols])
                };
                let (below, here_row, above) = (
                    row_at(r as isize - 1),
                    row_at(r as isize).unwrap(),
                    row_at(r as isize + 1),
                );
                let get = |row: Option<&[f64]>, c: isize| -> f64 {
                    match row {
                        Some(row) if c >= 0 && (c as usize) < cols => row[c as usize],
                        _ => f64::NAN,
                    }
                };
                let mut pts = Vec::with_capacity(9);
                for c in 0..cols {
                    let here = here_row[c];
                    if here.is_nan() {
                        st_row[c] = f32::NAN;
                        ro_row[c] = f32::NAN;
                        continue;
                    }
                    // Interior cell with all eight neighbours: the common case, with
                    // no edge or hole logic. The arithmetic is the general path's
                    // (same operations in the same order), so results are identical.
                    if let (Some(b), Some(a)) = (below, above)
                        && c > 0
                        && c + 1 < cols
                    {
                        let (b, m, a) =
                            (&b[c - 1..c + 2], &here_row[c - 1..c + 2], &a[c - 1..c + 2]);
                        let any = b[0] + b[1] + b[2] + m[0] + m[2] + a[0] + a[1] + a[2];
                        // A sum of finite values is NaN only if one of them is.
                        if !any.is_nan() {
                            let w = [[b[0], b[1], b[2]], [m[0], here, m[2]], [a[0], a[1], a[2]]];
                            let mut step = 0.0f64;
                            for (dr, wr) in w.iter().enumerate() {
                                for (dc, &h) in wr.iter().enumerate() {
                                    if dr != 1 || dc != 1 {
                                        step = step.max((h - here).abs());
                                    }
                                }
                            }
                            st_row[c] = step as f32;
                            ro_row[c] = if fused_roughness {
                                full_window_roughness(&w, here)
                            } else {
                                0.0
                            };
                            continue;
                        }
                    }
                    let ci = c as isize;
                    // w[dr + 1][dc + 1] = height at (r + dr, c + dc), NaN if none.
                    let w = [
                        [get(below, ci - 1), get(below, ci), get(below, ci + 1)],
                        [
                            get(Some(here_row), ci - 1),
                            here,
                            get(Some(here_row), ci + 1),
                        ],
                        [get(above, ci - 1), get(above, ci), get(above, ci + 1)],
                    ];
                    let mut step = f64::NAN;
                    let mut full = true;
                    for (dr, wr) in w.iter().enumerate() {
                        for (dc, &h) in wr.iter().enumerate() {
                            if dr == 1 && dc == 1 {
                                continue;
                            }
                            if h.is_nan() {
                                full = false;
                            } else {
                                // `max` skips the NaN that `step` starts as.
                                step = step.max((h - here).abs());
                            }
                        }
                    }
                    st_row[c] = step as f32;
                    ro_row[c] = if !fused_roughness {
                        0.0
                    } else if full {
                        full_window_roughness(&w, here)
                    } else {
                        pts.clear();
                        for (dr, wr) in w.iter().enumerate() {
                            for (dc, &h) in wr.iter().enumerate() {
                                if !h.is_nan() {
                                    pts.push((
                                        (dc as f64 - 1.0) * s,
                                        (dr as f64 - 1.0) * s,
                                        h - here,
                                    ));
                                }
                            }
                        }
                        plane_residual(&pts) as f32
                    };
                }
            });
        if !fused_roughness {
            roughness_m = roughness(grid, roughness_window);
        }
        Self {
            step_m,
            roughness_m,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn window_sizes_are_checked() {
        assert!(check_window(3).is_ok() && check_window(31).is_ok());
        assert!(check_window(4).is_err() && check_window(1).is_err() && check_window(33).is_err());
    }
}
