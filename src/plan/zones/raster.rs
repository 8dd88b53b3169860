//! Which cell centres lie inside a polygon or on its boundary (even-odd over all of
//! its rings, so holes are outside), by scanlines: each row's crossings with the
//! edges, sorted, bound closed runs of centres. O(rows x edges + cells inside).

use super::geometry::Polygon;

/// Calls `mark(index)` for every cell of a `rows x cols` grid (cell size `s`,
/// centre of cell (0, 0) at `origin`) whose centre is inside `poly` or on it.
pub fn fill(
    poly: &Polygon,
    rows: usize,
    cols: usize,
    s: f64,
    origin: [f64; 2],
    mark: &mut impl FnMut(usize),
) {
    let (mut ymin, mut ymax) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in poly.iter().flatten() {
        ymin = ymin.min(p[1]);
        ymax = ymax.max(p[1]);
    }
    let row_of = |y: f64| (y - origin[1]) / s;
    let r0 = row_of(ymin).ceil().max(0.0) as usize;
    let r1 = (row_of(ymax).floor()).min(rows as f64 - 1.0);
    if r1 < 0.0 {
        return;
    }
    let mut xs: Vec<f64> = Vec::new();
    let col_range = |a: f64, b: f64| {
        let c0 = ((a - origin[0]) / s).ceil().max(0.0);
        let c1 = ((b - origin[0]) / s).floor().min(cols as f64 - 1.0);
        (c0 as usize, c1)
    };
    for r in r0..=r1 as usize {
        let y = origin[1] + r as f64 * s;
        xs.clear();
        for ring in poly {
            for e in ring.windows(2) {
                let (a, b) = (e[0], e[1]);
                if a[1] == y && b[1] == y {
                    // A horizontal edge on the scanline: its centres are on the boundary.
                    let (c0, c1) = col_range(a[0].min(b[0]), a[0].max(b[0]));
                    if c1 >= c0 as f64 {
                        (c0..=c1 as usize).for_each(|c| mark(r * cols + c));
                    }
                    continue;
                }
                // Half-open in y, so a vertex on the scanline counts once.
                if (a[1] <= y && y < b[1]) || (b[1] <= y && y < a[1]) {
                    xs.push(a[0] + (y - a[1]) * (b[0] - a[0]) / (b[1] - a[1]));
                }
                if a[1] == y {
                    // A vertex on the scanline is on the boundary whether or not the
                    // ring crosses there.
                    let (c0, c1) = col_range(a[0], a[0]);
                    if c1 >= c0 as f64 {
                        mark(r * cols + c0);
                    }
                }
            }
        }
        xs.sort_by(f64::total_cmp);
        for pair in xs.chunks_exact(2) {
            let (c0, c1) = col_range(pair[0], pair[1]);
            if c1 >= c0 as f64 {
                (c0..=c1 as usize).for_each(|c| mark(r * cols + c));
            }
        }
    }
}

/// Whether a point is inside a polygon (even-odd over its rings) or on its boundary.
pub fn contains(poly: &Polygon, p: [f64; 2]) -> bool {
    let mut odd = false;
    for ring in poly {
        for e in ring.windows(2) {
            let (a, b) = (e[0], e[1]);
            let cross = (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]);
            let within = p[0] >= a[0].min(b[0])
                && p[0] <= a[0].max(b[0])
                && p[1] >= a[1].min(b[1])
                && p[1] <= a[1].max(b[1]);
            if cross == 0.0 && within {
                return true;
            }
            if (a[1] <= p[1]) != (b[1] <= p[1]) {
                let x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
                if p[0] < x {
                    odd = !odd;
                }
            }
        }
    }
    odd
}

/// Exact squared Euclidean distance transform (Felzenszwalb and Huttenlocher 2012),
/// in cells^2: for every cell, the squared distance to the nearest `source` cell
/// (`f64::INFINITY` when there is none). Separable: columns, then rows, each a lower
/// envelope of parabolas, O(cells).
pub fn squared_distance(source: &[bool], rows: usize, cols: usize) -> Vec<f64> {
    let mut d: Vec<f64> = source
        .iter()
        .map(|&b| if b { 0.0 } else { f64::INFINITY })
        .collect();
    let mut f = vec![0.0; rows.max(cols)];
    let mut out = vec![0.0; rows.max(cols)];
    let (mut v, mut z) = (vec![0usize; rows.max(cols)], vec![0.0; rows.max(cols) + 1]);
    for c in 0..cols {
        for r in 0..rows {
            f[r] = d[r * cols + c];
        }
        line(&f[..rows], &mut out[..rows], &mut v, &mut z);
        for r in 0..rows {
            d[r * cols + c] = out[r];
        }
    }
    for r in 0..rows {
        f[..cols].copy_from_slice(&d[r * cols..(r + 1) * cols]);
        line(&f[..cols], &mut out[..cols], &mut v, &mut z);
        d[r * cols..(r + 1) * cols].copy_from_slice(&out[..cols]);
    }
    d
}

/// One line of the transform: `out[q] = min_p (q - p)^2 + f[p]`.
fn line(f: &[f64], out: &mut [f64], v: &mut [usize], z: &mut [f64]) {
    let n = f.len();
    let Some(first) = (0..n).find(|&q| f[q].is_finite()) else {
        out.fill(f64::INFINITY);
        return;
    };
    let mut k = 0;
    v[0] = first;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    for q in first + 1..n {
        if !f[q].is_finite() {
            continue;
        }
        let cut = |p: usize| {
            ((f[q] + (q * q) as f64) - (f[p] + (p * p) as f64)) / (2.0 * (q as f64 - p as f64))
        };
        // z[0] is -inf and every cut is finite, so k never goes below 0.
        let mut s = cut(v[k]);
        while s <= z[k] {
            k -= 1;
            s = cut(v[k]);
        }
        k += 1;
        v[k] = q;
        z[k] = s;
        z[k + 1] = f64::INFINITY;
    }
    let mut k = 0;
    for (q, o) in out.iter_mut().enumerate() {
        while z[k + 1] < q as f64 {
            k += 1;
        }
        let p = v[k];
        let dq = q as f64 - p as f64;
        *o = dq * dq + f[p];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_transform_is_the_brute_force_minimum() {
        let (rows, cols) = (13, 17);
        let mut seed = 7u64;
        for _ in 0..50 {
            let src: Vec<bool> = (0..rows * cols)
                .map(|_| {
                    seed = seed
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    (seed >> 33).is_multiple_of(17)
                })
                .collect();
            let d = squared_distance(&src, rows, cols);
            for (i, &got) in d.iter().enumerate() {
                let (r, c) = ((i / cols) as f64, (i % cols) as f64);
                let want = (0..rows * cols)
                    .filter(|&j| src[j])
                    .map(|j| ((j / cols) as f64 - r).powi(2) + ((j % cols) as f64 - c).powi(2))
                    .fold(f64::INFINITY, f64::min);
                assert_eq!(got, want, "cell {i}");
            }
        }
    }

    #[test]
    fn a_square_with_a_hole_fills_its_ring_only() {
        let outer = vec![
            [-0.5, -0.5],
            [6.5, -0.5],
            [6.5, 6.5],
            [-0.5, 6.5],
            [-0.5, -0.5],
        ];
        let hole = vec![[1.5, 1.5], [4.5, 1.5], [4.5, 4.5], [1.5, 4.5], [1.5, 1.5]];
        let mut n = 0;
        let mut inside = [false; 100];
        fill(&vec![outer, hole], 10, 10, 1.0, [0.0, 0.0], &mut |i| {
            inside[i] = true;
            n += 1;
        });
        // 7 x 7 centres minus the 3 x 3 of the hole.
        assert_eq!(inside.iter().filter(|&&b| b).count(), 49 - 9);
        assert!(inside[0] && !inside[3 * 10 + 3] && inside[6 * 10 + 6] && !inside[7 * 10 + 7]);
        // A centre exactly on an edge is inside.
        let tri = vec![[0.0, 0.0], [4.0, 0.0], [0.0, 4.0], [0.0, 0.0]];
        let mut on = [false; 100];
        fill(&vec![tri], 10, 10, 1.0, [0.0, 0.0], &mut |i| on[i] = true);
        assert!(on[0] && on[4] && on[4 * 10] && on[2 * 10 + 2] && !on[3 * 10 + 2]);
    }
}
