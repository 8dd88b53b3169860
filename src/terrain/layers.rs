//! Per-terrain layers, computed once and shared by every job on that terrain.
//!
//! Normals and slope follow `cost-model.md`: central differences where both
//! neighbours exist, the one-sided difference on the side that exists otherwise, and
//! no normal at all (the cell is not traversable) where neither does (n_z to within
//! rounding, see below).
//!
//! Step height and roughness describe what a wheel meets rather than what the cost
//! model charges: the largest height jump to any 8-neighbour, and the RMS residual
//! of a least-squares plane fitted over a window around the cell (a tilted but even
//! surface has roughness 0, rocks and rubble do not). They are stored as f32: at
//! 4096 x 4096 that saves 128 MiB per terrain, and millimetre-scale values do not
//! need 16 digits.
//!
//! Normals are computed when the terrain is built (every planner reads them); slope
//! is `acos(n.z)` of a normal, on demand; step and roughness come out of one pass
//! over the 3 x 3 neighbourhoods, row-parallel, the first time anything asks for
//! them. A terrain that is only planned on holds 32 B per cell (the grid's heights
//! and the surface records below), not 48.
//!
//! The surface record of a cell is `[n_x, n_y, z]`: what a move's cost reads of
//! each end, in one 24-byte record, so a search loads two cache lines per row of a
//! neighbourhood where separate normals and heights took three (2048^2: ~10 %
//! faster). `n_z` is derived from the other two ([`nz_of`]): within `4.5e-16 / n_z`
//! of `1 / |(-dz/dx, -dz/dy, 1)|` (5.2e-16 up to 30 deg), far inside the cost
//! model's 1e-6 and the planners' 1e-9 against an independent solver. Every reader
//! (slope, passability, costs) uses the derived value, so they all agree with each
//! other exactly.

use super::grid::Grid;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::OnceLock;
use utoipa::ToSchema;

/// The default roughness window: the 3 x 3 neighbourhood the other layers use.
pub const DEFAULT_ROUGHNESS_WINDOW: usize = 3;
/// Largest roughness window: beyond it a "local" plane is no longer local, and the
/// cost (window squared per cell) stops being reasonable for a large terrain.
pub const MAX_ROUGHNESS_WINDOW: usize = 31;

/// Layers derived from a [`Grid`]. A cell without a defined value has NaN entries.
///
/// Only the surface records are computed up front (the planners need them; 24 B per
/// cell). Slope is derived from a normal on demand, and step and roughness (what the
/// terrain statistics and limits ask about, never a plan) are computed on first use,
/// so a terrain held for planning costs heights and surface only: 32 B per cell.
#[derive(Debug, Clone)]
pub struct Layers {
    /// Per cell `[n_x, n_y, z]`: the unit normal `normalize(-dz/dx, -dz/dy, 1)`
    /// without its z (see [`nz_of`]), then the height. NaN normal parts where the
    /// cell has no normal; NaN z where it has no height.
    surface: Vec<[f64; 3]>,
    wheel: OnceLock<Wheel>,
    /// Side of the roughness window in cells (odd).
    pub roughness_window: usize,
}

/// What a wheel meets: step height and roughness, f32 per cell.
#[derive(Debug, Clone)]
struct Wheel {
    step_m: Vec<f32>,
    roughness_m: Vec<f32>,
}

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
fn surface(grid: &Grid) -> Vec<[f64; 3]> {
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

/// How layers are computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LayerConfig {
    /// Side of the roughness window in cells: odd, 3 ..= 31.
    pub roughness_window: usize,
}

impl Default for LayerConfig {
    fn default() -> Self {
        Self {
            roughness_window: DEFAULT_ROUGHNESS_WINDOW,
        }
    }
}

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

#[inline]
fn some(h: f64) -> Option<f64> {
    (!h.is_nan()).then_some(h)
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
    fn compute(grid: &Grid, roughness_window: usize) -> Self {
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

impl Layers {
    /// Computes the layers with the default configuration.
    pub fn compute(grid: &Grid) -> Self {
        Self::compute_with(grid, &LayerConfig::default())
    }

    /// Computes the surface records now; step and roughness wait for their first
    /// reader.
    pub fn compute_with(grid: &Grid, config: &LayerConfig) -> Self {
        Self {
            surface: surface(grid),
            wheel: OnceLock::new(),
            roughness_window: config.roughness_window,
        }
    }

    /// Slope angle `acos(n.z)` of a cell in degrees, NaN where the normal is
    /// undefined. Computed from the normal rather than stored: it is one `acos`,
    /// and 8 B per cell less for every terrain held.
    #[inline]
    pub fn slope_deg(&self, index: usize) -> f64 {
        slope_deg_of(self.normal(index)[2])
    }

    /// The unit surface normal of a cell (NaN where it has none), its z derived
    /// as [`nz_of`] says.
    #[inline(always)]
    pub fn normal(&self, index: usize) -> [f64; 3] {
        normal_and_z(self.surface[index]).0
    }

    /// Every cell's `[n_x, n_y, z]`, for loops that read both ends of many moves:
    /// see the module's comment.
    #[inline]
    pub fn surface(&self) -> &[[f64; 3]] {
        &self.surface
    }

    /// Every cell's unit normal, in cell order.
    pub fn normals(&self) -> impl Iterator<Item = [f64; 3]> + '_ {
        (0..self.surface.len()).map(|i| self.normal(i))
    }

    /// Largest `|dz|` to an 8-neighbour with a height, metres, per cell; NaN where
    /// the cell is missing or has no neighbour with a height. `grid` is the one the
    /// layers were computed from; the first call computes the layer.
    pub fn step_m(&self, grid: &Grid) -> &[f32] {
        &self.wheel(grid).step_m
    }

    /// RMS residual of the least-squares plane through the cells with heights in the
    /// `roughness_window` x `roughness_window` window, metres, per cell; NaN where
    /// missing. As [`Layers::step_m`], computed on first use.
    pub fn roughness_m(&self, grid: &Grid) -> &[f32] {
        &self.wheel(grid).roughness_m
    }

    fn wheel(&self, grid: &Grid) -> &Wheel {
        debug_assert_eq!(grid.len(), self.surface.len(), "the layers' own grid");
        self.wheel
            .get_or_init(|| Wheel::compute(grid, self.roughness_window))
    }

    /// Why a cell is or is not traversable under `limits`: the first reason that
    /// applies, in the order missing, no normal, slope, step, roughness.
    pub fn verdict(&self, grid: &Grid, index: usize, limits: &Limits) -> Verdict {
        if grid.heights()[index].is_nan() {
            return Verdict::Missing;
        }
        let slope = self.slope_deg(index);
        if slope.is_nan() {
            return Verdict::NoNormal;
        }
        if slope > limits.max_slope_deg {
            return Verdict::TooSteep;
        }
        if let Some(max) = limits.max_step_m
            && let step = self.step_m(grid)[index]
            && (step.is_nan() || f64::from(step) > max)
        {
            return Verdict::StepTooHigh;
        }
        if let Some(max) = limits.max_roughness_m
            && let rough = self.roughness_m(grid)[index]
            && (rough.is_nan() || f64::from(rough) > max)
        {
            return Verdict::TooRough;
        }
        Verdict::Ok
    }

    /// Counts the cells a rover may enter under `limits`.
    pub fn traversability(&self, grid: &Grid, limits: &Limits) -> Traversability {
        let counts = (0..grid.len())
            .into_par_iter()
            .fold(
                || [0usize; 6],
                |mut acc, i| {
                    acc[self.verdict(grid, i, limits) as usize] += 1;
                    acc
                },
            )
            .reduce(
                || [0usize; 6],
                |mut a, b| {
                    for (x, y) in a.iter_mut().zip(b) {
                        *x += y;
                    }
                    a
                },
            );
        let cells = grid.len();
        Traversability {
            limits: *limits,
            cells,
            traversable: counts[Verdict::Ok as usize],
            share: counts[Verdict::Ok as usize] as f64 / cells as f64,
            missing: counts[Verdict::Missing as usize],
            no_normal: counts[Verdict::NoNormal as usize],
            too_steep: counts[Verdict::TooSteep as usize],
            step_too_high: counts[Verdict::StepTooHigh as usize],
            too_rough: counts[Verdict::TooRough as usize],
        }
    }

    /// Heap bytes held by the layers, for the registry's memory budget.
    /// Step and roughness count whether or not they have been computed yet: a
    /// terrain's budget must cover what a reader can make it hold.
    pub fn heap_bytes(&self) -> usize {
        self.surface.len() * (std::mem::size_of::<[f64; 3]>() + 2 * 4)
    }
}

/// Limits a cell is judged by. The slope limit is the cost model's; a step or
/// roughness limit here is per cell (the largest step to any neighbour), so a cell
/// refused for its step may still be entered by a planner from its lower side; the
/// summary is deliberately conservative.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Limits {
    /// Largest slope, degrees (default 30, as `cost-model.md`).
    pub max_slope_deg: f64,
    /// Largest step to a neighbour, metres (default: no limit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_step_m: Option<f64>,
    /// Largest roughness, metres (default: no limit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_roughness_m: Option<f64>,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_slope_deg: 30.0,
            max_step_m: None,
            max_roughness_m: None,
        }
    }
}

/// The first reason a cell fails, or `Ok`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    Ok = 0,
    Missing = 1,
    NoNormal = 2,
    TooSteep = 3,
    StepTooHigh = 4,
    TooRough = 5,
}

/// How much of a terrain a rover may enter under some limits; every cell is counted
/// once, under the first reason it fails.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Traversability {
    /// The limits the cells were judged by.
    pub limits: Limits,
    /// Cells in the grid (rows x cols).
    pub cells: usize,
    /// Cells that pass every limit.
    pub traversable: usize,
    /// `traversable / cells`.
    pub share: f64,
    /// Cells without a height (nodata or obstacles).
    pub missing: usize,
    /// Cells with a height but no neighbour along x or y, so no slope.
    pub no_normal: usize,
    /// Cells steeper than `limits.max_slope_deg`.
    pub too_steep: usize,
    /// Cells whose largest step to a neighbour exceeds `limits.max_step_m`.
    pub step_too_high: usize,
    /// Cells rougher than `limits.max_roughness_m`.
    pub too_rough: usize,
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
        for (i, s) in (0..g.len()).map(|i| (i, l.slope_deg(i))) {
            assert!((s - expected).abs() < 1e-9, "cell {i}: {s}");
            let n = l.normal(i);
            assert!((n[0] + 0.5 / 1.25f64.sqrt()).abs() < 1e-12);
            assert!(n[1].abs() < 1e-12);
        }
    }

    #[test]
    fn tilted_in_both_axes_plane_has_exact_slope_step_and_zero_roughness() {
        // z = 0.3 x - 0.4 y on 0.5 m cells: gradient magnitude 0.5, slope atan(0.5);
        // the largest neighbour step is the diagonal against both: 0.5 (0.3 + 0.4).
        let g = Grid::from_fn(7, 9, 0.5, [2.0, -1.0], |x, y| 0.3 * x - 0.4 * y).unwrap();
        for window in [3, 5] {
            let l = Layers::compute_with(
                &g,
                &LayerConfig {
                    roughness_window: window,
                },
            );
            for i in 0..g.len() {
                let (r, c) = g.cell_of(i);
                assert!((l.slope_deg(i) - 0.5f64.atan().to_degrees()).abs() < 1e-9);
                assert!(
                    l.roughness_m(&g)[i].abs() < 1e-6,
                    "window {window}: {}",
                    l.roughness_m(&g)[i]
                );
                // Interior cells have the (+x, -y) diagonal; the south-west corner
                // only has (0, +y) at 0.5 * 0.4 = 0.2 m.
                if r > 0 && r < 6 && c > 0 && c < 8 {
                    assert!(
                        (f64::from(l.step_m(&g)[i]) - 0.35).abs() < 1e-6,
                        "{}",
                        l.step_m(&g)[i]
                    );
                }
            }
            assert!((f64::from(l.step_m(&g)[0]) - 0.2).abs() < 1e-6);
        }
    }

    #[test]
    fn a_step_has_its_exact_height_on_both_sides_only() {
        // Columns 0..3 at 0 m, columns 3..6 at 0.25 m.
        let g = Grid::from_fn(
            4,
            6,
            1.0,
            [0.0, 0.0],
            |x, _| if x >= 3.0 { 0.25 } else { 0.0 },
        )
        .unwrap();
        let l = Layers::compute(&g);
        for r in 0..4 {
            for c in 0..6 {
                let expected = if c == 2 || c == 3 { 0.25 } else { 0.0 };
                assert_eq!(l.step_m(&g)[g.index(r, c)], expected, "({r}, {c})");
            }
        }
    }

    #[test]
    fn a_spike_has_the_hand_computed_roughness() {
        // A 3 x 3 grid, centre raised by h: the best plane is z = h/9 (symmetry), so
        // the residuals are 8h/9 once and -h/9 eight times: RMS = h sqrt(8) / 9.
        let h = 0.9;
        let mut z = vec![0.0; 9];
        z[4] = h;
        let g = Grid::new(3, 3, 0.5, [0.0, 0.0], z).unwrap();
        let l = Layers::compute(&g);
        let expected = h * 8f64.sqrt() / 9.0;
        assert!(
            (f64::from(l.roughness_m(&g)[4]) - expected).abs() < 1e-6,
            "{}",
            l.roughness_m(&g)[4]
        );
        // The generic window code agrees with the fused 3 x 3 pass everywhere,
        // including the corners where the window is clipped.
        let generic = roughness(&g, 3);
        for (i, (a, b)) in generic.iter().zip(l.roughness_m(&g)).enumerate() {
            assert!((a - b).abs() < 1e-6, "cell {i}");
        }
        // Corner (0,0): points (0,0,0) (1,0,0) (0,1,0) (1,1,h) relative; the best
        // plane through a 2 x 2 square leaves residuals +-h/4: RMS h/4.
        assert!((f64::from(l.roughness_m(&g)[0]) - h / 4.0).abs() < 1e-6);
    }

    #[test]
    fn missing_neighbours_fall_back_to_one_side_or_none() {
        let nan = f64::NAN;
        // Row 0: 0 1 NaN ; cell (0,1) has left neighbour only in x.
        // Row 1: 0 NaN 5 ; cell (1,2) has neither x neighbour -> no normal.
        let g = Grid::new(2, 3, 1.0, [0.0; 2], vec![0.0, 1.0, nan, 0.0, nan, 5.0]).unwrap();
        let l = Layers::compute(&g);
        // (0,1): dx = (1 - 0)/1, dy: down missing, up (1,1) missing -> none -> NaN.
        assert!(l.slope_deg(1).is_nan());
        assert!(l.slope_deg(5).is_nan());
        // (0,0): dx = (1-0)/1 = 1, dy = (0-0)/1 = 0 -> 45 deg.
        assert!((l.slope_deg(0) - 45.0).abs() < 1e-9);
        assert!(l.slope_deg(2).is_nan());
        assert!(l.step_m(&g)[2].is_nan() && l.roughness_m(&g)[2].is_nan());
        // (1,2) = 5 has one neighbour with a height, (0,1) = 1: step 4.
        assert_eq!(l.step_m(&g)[5], 4.0);
    }

    #[test]
    fn traversability_counts_each_cell_under_its_first_reason() {
        // A ramp: columns 0-1 flat, then 45 degrees; one hole.
        let mut g = Grid::from_fn(3, 6, 1.0, [0.0, 0.0], |x, _| (x - 1.0).max(0.0)).unwrap();
        g.set_missing(0);
        let l = Layers::compute(&g);
        let t = l.traversability(&g, &Limits::default());
        assert_eq!(t.cells, 18);
        assert_eq!(t.missing, 1);
        // Column 1 has dz/dx = (1 - 0)/2 = 0.5 (26.6 deg): passes; columns 2-5 are 45.
        // Cell (0, 1) lost its west neighbour to the hole, so its one-sided
        // difference eastwards is 1: 45 degrees too.
        assert_eq!(t.too_steep, 13);
        assert_eq!(t.traversable, 4);
        let strict = Limits {
            max_step_m: Some(0.5),
            ..Limits::default()
        };
        let t = l.traversability(&g, &strict);
        // Column 1 steps 1 m up to column 2.
        assert_eq!((t.traversable, t.step_too_high), (2, 2));
        assert!((t.share - 2.0 / 18.0).abs() < 1e-15);
    }

    /// The cost model's normals and slope computed the plain way (one cell at a
    /// time, neighbours looked up with bounds and hole checks, n_z as `1 / norm`), as
    /// the layers were computed before the fused pass and the derived n_z.
    fn reference(grid: &Grid) -> (Vec<[f64; 3]>, Vec<f64>) {
        let (rows, cols, s) = (grid.rows(), grid.cols(), grid.cell_size());
        let z = grid.heights();
        let at = |r: isize, c: isize| -> Option<f64> {
            if r < 0 || c < 0 || r as usize >= rows || c as usize >= cols {
                return None;
            }
            some(z[r as usize * cols + c as usize])
        };
        let mut normals = vec![[f64::NAN; 3]; rows * cols];
        for r in 0..rows as isize {
            for c in 0..cols as isize {
                let Some(here) = at(r, c) else { continue };
                let dx = derivative(at(r, c - 1), here, at(r, c + 1), s);
                let dy = derivative(at(r - 1, c), here, at(r + 1, c), s);
                if let (Some(dx), Some(dy)) = (dx, dy) {
                    let norm = (dx * dx + dy * dy + 1.0).sqrt();
                    normals[r as usize * cols + c as usize] = [-dx / norm, -dy / norm, 1.0 / norm];
                }
            }
        }
        let slope = normals.iter().map(|n| n[2].acos().to_degrees()).collect();
        (normals, slope)
    }

    /// n_x, n_y and the heights are the plain computation's bit for bit. n_z is
    /// within `4.5e-16 / n_z` of `1 / norm` (the rounding of `1 - n_x^2 - n_y^2`,
    /// a few 1e-16, halved and divided by n_z by the square root: two ulps on level
    /// ground, 3e-15 at 80 deg), and so the slope within what that moves `acos`
    /// (most near flat ground: sqrt(2 * 4.4e-16) rad = 1.7e-6 deg).
    #[test]
    fn surface_records_match_the_plain_computation() {
        use rand_chacha::ChaCha8Rng;
        use rand_chacha::rand_core::{RngCore, SeedableRng};
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
        for (rows, cols, scale) in [
            (1, 1, 0.013),
            (1, 7, 0.013),
            (7, 1, 0.013),
            (2, 2, 0.013),
            (23, 31, 0.013),
            (23, 31, 1e-5),
            (23, 31, 3.0),
        ] {
            let z = (0..rows * cols)
                .map(|_| {
                    let u = rng.next_u32();
                    if u % 9 == 0 {
                        f64::NAN
                    } else {
                        f64::from(u % 1000) * scale
                    }
                })
                .collect();
            let g = Grid::new(rows, cols, 0.7, [0.0, 0.0], z).unwrap();
            let l = Layers::compute(&g);
            let (normals, slope) = reference(&g);
            for i in 0..g.len() {
                let (n, m) = (l.normal(i), normals[i]);
                assert!(
                    same(n[0], m[0]) && same(n[1], m[1]),
                    "{rows}x{cols} cell {i}"
                );
                assert!(same(l.surface()[i][2], g.heights()[i]));
                assert!(
                    (n[2] - m[2]).abs() * m[2] <= 4.5e-16 || (n[2].is_nan() && m[2].is_nan()),
                    "{rows}x{cols} cell {i}: {} against {}",
                    n[2],
                    m[2]
                );
                let (a, b) = (l.slope_deg(i), slope[i]);
                assert!(
                    (a - b).abs() <= 1.7e-6 || (a.is_nan() && b.is_nan()),
                    "{a} {b}"
                );
                // Roughness is defined exactly where the height is.
                assert_eq!(l.roughness_m(&g)[i].is_nan(), g.heights()[i].is_nan());
            }
        }
    }

    #[test]
    fn derived_nz_keeps_nan_and_survives_a_cliff() {
        assert!(nz_of(f64::NAN, f64::NAN).is_nan());
        // A gradient of 1e9: n_x^2 rounds to 1, and n_z is still a tiny non-NaN.
        let norm = (1e18f64 + 1.0).sqrt();
        let nz = nz_of(-1e9 / norm, 0.0);
        assert!((0.0..1e-7).contains(&nz), "{nz}");
        assert_eq!(nz_of(0.0, 0.0), 1.0);
    }

    #[test]
    fn step_and_roughness_wait_for_their_first_reader() {
        let g = Grid::from_fn(6, 5, 0.5, [0.0, 0.0], |x, y| 0.2 * x * y).unwrap();
        let l = Layers::compute(&g);
        assert!(l.wheel.get().is_none(), "a plan never needs them");
        // The budget counts them from the start: 24 B of surface + 8 B of wheel layers.
        assert_eq!(l.heap_bytes(), g.len() * 32);
        let step = l.step_m(&g).to_vec();
        assert!(l.wheel.get().is_some());
        assert_eq!(l.roughness_m(&g).len(), g.len());
        // Computed once: the second read is the same allocation.
        assert_eq!(
            l.step_m(&g).as_ptr(),
            l.wheel.get().unwrap().step_m.as_ptr()
        );
        assert_eq!(l.step_m(&g), &step[..]);
    }

    #[test]
    fn window_sizes_are_checked() {
        assert!(check_window(3).is_ok() && check_window(31).is_ok());
        assert!(check_window(4).is_err() && check_window(1).is_err() && check_window(33).is_err());
    }
}
