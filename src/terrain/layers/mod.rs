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
//!
//! The surface records are computed in `surface.rs`, step and roughness in
//! `wheel.rs`; the limits a cell is judged by and the counts are in
//! `traversability.rs`.

mod surface;
mod traversability;
mod wheel;

pub use surface::{normal_and_z, nz_of, slope_deg_of};
pub use traversability::{Limits, Traversability, Verdict};
pub use wheel::{DEFAULT_ROUGHNESS_WINDOW, MAX_ROUGHNESS_WINDOW, check_window, roughness};

use super::grid::Grid;
use rayon::prelude::*;
use std::sync::OnceLock;
use wheel::Wheel;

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

impl Layers {
    /// Computes the layers with the default configuration.
    pub fn compute(grid: &Grid) -> Self {
        Self::compute_with(grid, &LayerConfig::default())
    }

    /// Computes the surface records now; step and roughness wait for their first
    /// reader.
    pub fn compute_with(grid: &Grid, config: &LayerConfig) -> Self {
        Self {
            surface: surface::surface(grid),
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
#[cfg(test)]
mod tests {
    use super::surface::{derivative, some};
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
}
