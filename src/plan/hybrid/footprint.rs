//! The rover's body as a rectangle (`planner.footprint`): a pose is valid only when
//! every cell whose centre lies inside or on the rectangle centred on the pose and
//! turned to its heading may be entered (traversable and not closed by the job's
//! zones). Cells off the grid do not exist, so they block nothing (as the grid's
//! border is no obstacle to `constraints.clearance_m`).
//!
//! The test is exact, and cheap: per heading bin the table holds the cell offsets
//! (from the pose's nearest cell) that *can* lie inside for any pose of that bin,
//! a superset, and each is then tested against the pose's own rectangle (two dot
//! products). The superset: a pose lies within `s / sqrt 2` of its nearest cell's
//! centre, and its heading within half a bin of the bin's; turning a vector of
//! length <= D (the half-diagonal) by <= half a bin moves it by <= D x half a bin,
//! so a rectangle grown by those two margins at the bin's heading contains every
//! covered centre. One flat array, built once per plan; nothing is allocated per
//! pose.

use std::f64::consts::{FRAC_1_SQRT_2, TAU};

/// Most table entries (cell offsets over all heading bins): 4 bytes each.
pub const MAX_ENTRIES: usize = 1 << 22;

/// Per heading bin, the cells a rectangle may cover, and the rectangle.
#[derive(Debug, Clone, PartialEq)]
pub struct FootprintTable {
    /// Half the length (along the heading) and half the width, metres.
    half: [f64; 2],
    s: f64,
    bin: f64,
    bins: u32,
    /// `offsets[start[k]..start[k + 1]]` are bin k's (row, column) offsets.
    start: Vec<u32>,
    offsets: Vec<[i16; 2]>,
    /// Slack of the "on the rectangle" test, against rounding.
    tol: f64,
}

impl FootprintTable {
    /// The table for a `length` x `width` rectangle on cells of size `s` with `bins`
    /// heading bins, or the number of entries it would need when that is above
    /// [`MAX_ENTRIES`].
    pub fn new(length: f64, width: f64, s: f64, bins: u32) -> Result<Self, usize> {
        let half = [length / 2.0, width / 2.0];
        let bin = TAU / bins as f64;
        let tol = 1e-9 * s;
        let d = half[0].hypot(half[1]);
        let margin = s * FRAC_1_SQRT_2 + d * (bin / 2.0) + 2.0 * tol;
        let reach = ((d + margin) / s).ceil() as i64;
        // Offsets beyond what an i16 holds cannot be stored (nor afforded).
        let side = (2 * reach + 1) as usize;
        if reach > i16::MAX as i64 || side.saturating_mul(side) > MAX_ENTRIES {
            return Err(side.saturating_mul(side).saturating_mul(bins as usize));
        }
        let mut start = Vec::with_capacity(bins as usize + 1);
        let mut offsets = Vec::new();
        for k in 0..bins {
            start.push(offsets.len() as u32);
            let (sn, cs) = (k as f64 * bin).sin_cos();
            for dr in -reach..=reach {
                for dc in -reach..=reach {
                    let (qx, qy) = (dc as f64 * s, dr as f64 * s);
                    let u = qx * cs + qy * sn;
                    let v = -qx * sn + qy * cs;
                    if u.abs() <= half[0] + margin && v.abs() <= half[1] + margin {
                        offsets.push([dr as i16, dc as i16]);
                    }
                }
            }
            if offsets.len() > MAX_ENTRIES {
                let per_bin = offsets.len() / (k as usize + 1);
                return Err(per_bin.saturating_mul(bins as usize));
            }
        }
        start.push(offsets.len() as u32);
        Ok(Self {
            half,
            s,
            bin,
            bins,
            start,
            offsets,
            tol,
        })
    }

    /// Length and width, metres.
    pub fn size(&self) -> [f64; 2] {
        [2.0 * self.half[0], 2.0 * self.half[1]]
    }

    /// The radius of [`core`] for this rectangle, in cells (0 or less: none).
    pub fn core_radius(&self) -> f64 {
        (self.half[0].min(self.half[1]) - self.s * FRAC_1_SQRT_2) / self.s
    }

    /// Cell offsets in the table, over all heading bins.
    pub fn entries(&self) -> usize {
        self.offsets.len()
    }

    /// How far, in cells on either axis, a covered cell can lie from the pose's
    /// nearest cell: the half-diagonal plus half a cell (the pose's offset on that
    /// axis), rounded down with slack. The size of [`clear`]'s square.
    pub fn clear_reach(&self) -> usize {
        let d = (self.half[0] + self.tol).hypot(self.half[1] + self.tol);
        ((d + self.s / 2.0) / self.s * (1.0 + 1e-9)).floor() as usize
    }

    /// Whether `open` holds for every cell of a `rows` x `cols` grid (origin
    /// `origin`) whose centre lies inside or on the rectangle of pose (x, y, theta);
    /// the pose must lie on the grid (between its outer cell centres). `open` is
    /// asked in the table's order and not after the first `false`.
    #[inline]
    pub fn all_open(
        &self,
        grid: (usize, usize, [f64; 2]),
        pose: [f64; 3],
        mut open: impl FnMut(usize) -> bool,
    ) -> bool {
        let (rows, cols, [x0, y0]) = grid;
        let [x, y, th] = pose;
        let s = self.s;
        // The nearest cell, halves rounded up (as `Ground::cell_at`).
        let r0 = (((y - y0) / s + 0.5) as usize).min(rows - 1);
        let c0 = (((x - x0) / s + 0.5) as usize).min(cols - 1);
        let (ox, oy) = (x0 + c0 as f64 * s - x, y0 + r0 as f64 * s - y);
        let (sn, cs) = th.sin_cos();
        let (hl, hw) = (self.half[0] + self.tol, self.half[1] + self.tol);
        for &[dr, dc] in self.bin_offsets(th) {
            let (r, c) = (r0 as isize + dr as isize, c0 as isize + dc as isize);
            if r < 0 || c < 0 || r as usize >= rows || c as usize >= cols {
                continue;
            }
            let (qx, qy) = (ox + dc as f64 * s, oy + dr as f64 * s);
            let u = qx * cs + qy * sn;
            let v = -qx * sn + qy * cs;
            if u.abs() <= hl && v.abs() <= hw && !open(r as usize * cols + c as usize) {
                return false;
            }
        }
        true
    }

    /// The offsets of the heading bin nearest to `theta`.
    #[inline]
    fn bin_offsets(&self, theta: f64) -> &[[i16; 2]] {
        // Nearest bin as a floor built from a cast (`round` is a libm call on x86-64).
        let v = theta / self.bin + 0.5;
        let k = v as i64;
        let k = if (k as f64) > v { k - 1 } else { k };
        let k = k.rem_euclid(self.bins as i64) as usize;
        &self.offsets[self.start[k] as usize..self.start[k + 1] as usize]
    }
}

/// The cells the nearest cell of a valid pose can be, for the 2-D heuristic: open
/// ones whose centre is at least `radius` cells from every closed cell's centre. A
/// rectangle holds its inscribed circle (radius min(length, width) / 2) and a pose
/// lies within `s / sqrt 2` of its nearest cell's centre, so with `radius` = that
/// circle's radius less `s / sqrt 2` (in cells) a closed cell nearer to a pose's
/// nearest cell lies under the rover. Leaving these cells out of the heuristic's
/// grid only removes cells no path can use: the heuristic stays a relaxation, and a
/// gap narrower than the rover is found closed at once instead of by exhausting
/// SE(2). Cells off the grid are no obstacle. Two bytes a cell of scratch (each
/// cell's distance along its row to the nearest closed cell), then
/// `2 * radius + 1` reads a cell.
pub fn core(open: &[bool], rows: usize, cols: usize, radius: f64) -> Vec<bool> {
    let mut run = vec![u16::MAX; open.len()];
    for r in 0..rows {
        let (row, out) = (
            &open[r * cols..(r + 1) * cols],
            &mut run[r * cols..(r + 1) * cols],
        );
        let mut last = None;
        for c in 0..cols {
            if !row[c] {
                last = Some(c);
            }
            if let Some(l) = last {
                out[c] = (c - l).min(u16::MAX as usize) as u16;
            }
        }
        last = None;
        for c in (0..cols).rev() {
            if !row[c] {
                last = Some(c);
            }
            if let Some(l) = last {
                out[c] = out[c].min((l - c).min(u16::MAX as usize) as u16);
            }
        }
    }
    // Closed when strictly nearer than the radius, less a hair against rounding.
    let r2 = radius * radius * (1.0 - 1e-12);
    let reach = radius.ceil() as isize;
    let mut core = vec![false; open.len()];
    for r in 0..rows as isize {
        for c in 0..cols {
            let i = r as usize * cols + c;
            core[i] = open[i]
                && (-reach..=reach).all(|dr| {
                    let rr = r + dr;
                    if rr < 0 || rr >= rows as isize {
                        return true;
                    }
                    let h = f64::from(run[rr as usize * cols + c]);
                    h * h + (dr * dr) as f64 >= r2
                });
        }
    }
    core
}

/// Cells with no closed cell within `reach` cells on both axes (a square around
/// them): a pose whose nearest cell is one of these covers only open cells with any
/// rectangle of that [`FootprintTable::clear_reach`], so the exact test is skipped
/// there, i.e. almost everywhere on open ground. Two passes of nearest-closed
/// distances, row by row, O(cells) whatever `reach`.
pub fn clear(open: &[bool], rows: usize, cols: usize, reach: usize) -> Vec<bool> {
    // Per cell: a closed cell within `reach` along its row.
    let mut near = vec![false; open.len()];
    for r in 0..rows {
        let (row, out) = (
            &open[r * cols..(r + 1) * cols],
            &mut near[r * cols..(r + 1) * cols],
        );
        let mut last = None;
        for c in 0..cols {
            if !row[c] {
                last = Some(c);
            }
            out[c] = last.is_some_and(|l| c - l <= reach);
        }
        last = None;
        for c in (0..cols).rev() {
            if !row[c] {
                last = Some(c);
            }
            out[c] |= last.is_some_and(|l| l - c <= reach);
        }
    }
    // Then within `reach` rows of such a cell, in its column (all columns at once,
    // row by row, for the cache's sake).
    let mut clear = vec![true; open.len()];
    let mut last = vec![usize::MAX; cols];
    for r in 0..rows {
        for c in 0..cols {
            if near[r * cols + c] {
                last[c] = r;
            }
            if last[c] != usize::MAX && r - last[c] <= reach {
                clear[r * cols + c] = false;
            }
        }
    }
    last.fill(usize::MAX);
    for r in (0..rows).rev() {
        for c in 0..cols {
            if near[r * cols + c] {
                last[c] = r;
            }
            if last[c] != usize::MAX && last[c] - r <= reach {
                clear[r * cols + c] = false;
            }
        }
    }
    clear
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute force: every cell of the grid, its centre tested against the rectangle.
    fn covered(
        grid: (usize, usize, [f64; 2]),
        s: f64,
        half: [f64; 2],
        pose: [f64; 3],
    ) -> Vec<usize> {
        let (rows, cols, [x0, y0]) = grid;
        let (sn, cs) = pose[2].sin_cos();
        let mut out = Vec::new();
        for r in 0..rows {
            for c in 0..cols {
                let (dx, dy) = (x0 + c as f64 * s - pose[0], y0 + r as f64 * s - pose[1]);
                let (u, v) = (dx * cs + dy * sn, -dx * sn + dy * cs);
                if u.abs() <= half[0] + 1e-9 * s && v.abs() <= half[1] + 1e-9 * s {
                    out.push(r * cols + c);
                }
            }
        }
        out
    }

    #[test]
    fn the_table_finds_exactly_the_covered_cells() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for (len, wid, s, bins) in [
            (3.0, 2.7, 0.5, 72),
            (2.43, 1.76, 0.2, 16),
            (1.0, 0.3, 0.25, 4),
        ] {
            let fp = FootprintTable::new(len, wid, s, bins).unwrap();
            let grid = (40, 50, [-3.0, 2.0]);
            for _ in 0..400 {
                let pose = [
                    -3.0 + rng.gen_range(0.0..49.0 * s),
                    2.0 + rng.gen_range(0.0..39.0 * s),
                    rng.gen_range(-10.0..10.0),
                ];
                let want = covered(grid, s, [len / 2.0, wid / 2.0], pose);
                let mut got = Vec::new();
                assert!(fp.all_open(grid, pose, |i| {
                    got.push(i);
                    true
                }));
                // `all_open` asks only about covered cells, and about each of them.
                got.sort_unstable();
                assert_eq!(got, want, "{len} x {wid} on {s} m, pose {pose:?}");
                if let Some(&blocked) = want.first() {
                    assert!(!fp.all_open(grid, pose, |i| i != blocked));
                }
            }
        }
    }

    #[test]
    fn the_core_leaves_out_exactly_the_cells_near_a_closed_one() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let (rows, cols) = (23, 31);
        for radius in [0.0, 0.7, 1.0, 1.5, 2.9] {
            let open: Vec<bool> = (0..rows * cols).map(|_| rng.gen_bool(0.93)).collect();
            let got = core(&open, rows, cols, radius);
            for i in 0..rows * cols {
                let (r, c) = ((i / cols) as f64, (i % cols) as f64);
                let near = (0..rows * cols).any(|j| {
                    let (rj, cj) = ((j / cols) as f64, (j % cols) as f64);
                    !open[j] && (r - rj).hypot(c - cj) < radius
                });
                assert_eq!(got[i], open[i] && !near, "cell {i}, radius {radius}");
            }
        }
    }

    #[test]
    fn clear_cells_have_no_closed_cell_in_their_square_and_poses_there_are_free() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let (rows, cols, s) = (30, 37, 0.25);
        let fp = FootprintTable::new(1.3, 0.7, s, 24).unwrap();
        let open: Vec<bool> = (0..rows * cols).map(|_| rng.gen_bool(0.985)).collect();
        for reach in [0, 1, 3, fp.clear_reach()] {
            let got = clear(&open, rows, cols, reach);
            for (i, &is_clear) in got.iter().enumerate() {
                let (r, c) = ((i / cols) as isize, (i % cols) as isize);
                let any = (0..rows * cols).any(|j| {
                    let (rj, cj) = ((j / cols) as isize, (j % cols) as isize);
                    !open[j] && (r - rj).unsigned_abs() <= reach && (c - cj).unsigned_abs() <= reach
                });
                assert_eq!(is_clear, !any, "cell {i}, reach {reach}");
            }
        }
        // Every pose whose nearest cell is clear passes the exact test.
        let ok = clear(&open, rows, cols, fp.clear_reach());
        let grid = (rows, cols, [0.0, 0.0]);
        let mut checked = 0;
        for _ in 0..3000 {
            let pose = [
                rng.gen_range(0.0..(cols - 1) as f64 * s),
                rng.gen_range(0.0..(rows - 1) as f64 * s),
                rng.gen_range(0.0..TAU),
            ];
            let r = ((pose[1] / s + 0.5) as usize).min(rows - 1);
            let c = ((pose[0] / s + 0.5) as usize).min(cols - 1);
            if ok[r * cols + c] {
                assert!(fp.all_open(grid, pose, |i| open[i]), "{pose:?}");
                checked += 1;
            }
        }
        assert!(checked > 100, "{checked}");
    }

    #[test]
    fn an_unaffordable_table_is_refused() {
        assert!(FootprintTable::new(3.0, 2.7, 0.5, 72).is_ok());
        assert!(FootprintTable::new(100.0, 100.0, 0.01, 360).is_err());
    }
}
