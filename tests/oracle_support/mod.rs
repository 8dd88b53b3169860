//! Shared by the oracle tests (`oracle.rs`, `cost_models.rs`): random cases, and the
//! spec's normals and moves written from `cost-model.md` alone, independent of the
//! library.
#![allow(dead_code)]

use proptest::prelude::*;

#[derive(Debug)]
pub struct Case {
    pub rows: usize,
    pub cols: usize,
    pub s: f64,
    pub z: Vec<f64>,
    pub max_slope: f64,
    pub max_step: Option<f64>,
    pub k: f64,
    pub conn: u8,
    pub start: (usize, usize),
    pub goal: (usize, usize),
}

/// The oracle's normal of a cell, straight from the spec; `None` = not traversable.
pub fn normal(c: &Case, r: usize, col: usize) -> Option<[f64; 3]> {
    let h = |r: i64, q: i64| -> Option<f64> {
        if r < 0 || q < 0 || r >= c.rows as i64 || q >= c.cols as i64 {
            return None;
        }
        let v = c.z[r as usize * c.cols + q as usize];
        if v.is_nan() { None } else { Some(v) }
    };
    let (r, q) = (r as i64, col as i64);
    let here = h(r, q)?;
    let d = |a: Option<f64>, b: Option<f64>| -> Option<f64> {
        match (a, b) {
            (Some(a), Some(b)) => Some((b - a) / (2.0 * c.s)),
            (None, Some(b)) => Some((b - here) / c.s),
            (Some(a), None) => Some((here - a) / c.s),
            (None, None) => None,
        }
    };
    let dx = d(h(r, q - 1), h(r, q + 1))?;
    let dy = d(h(r - 1, q), h(r + 1, q))?;
    let n = (dx * dx + dy * dy + 1.0).sqrt();
    Some([-dx / n, -dy / n, 1.0 / n])
}

#[derive(PartialEq, Clone, Copy)]
pub struct Ord64(pub f64);
impl Eq for Ord64 {}
impl PartialOrd for Ord64 {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Ord64 {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&o.0)
    }
}
pub fn ordered(x: f64) -> Ord64 {
    Ord64(x)
}

pub fn case() -> impl Strategy<Value = Case> {
    case_in(2..11)
}

/// White-noise cases with `sizes` rows and columns.
pub fn case_in(sizes: std::ops::Range<usize>) -> impl Strategy<Value = Case> {
    cases_with(sizes, white_noise)
}

/// Rolling ground cases, `sizes` cells a side.
pub fn rolling_case_in(sizes: std::ops::Range<usize>) -> impl Strategy<Value = Case> {
    cases_with(sizes, rolling)
}

/// Random cases with `sizes` rows and columns and heights from `heights`; limits,
/// cost weight, connectivity and endpoints drawn the same way for every terrain.
pub fn cases_with(
    sizes: std::ops::Range<usize>,
    heights: fn(usize, usize) -> BoxedStrategy<Vec<f64>>,
) -> impl Strategy<Value = Case> {
    (sizes.clone(), sizes).prop_flat_map(move |(rows, cols)| {
        (
            heights(rows, cols),
            0.3f64..2.0,
            15.0f64..75.0,
            prop_oneof![Just(None), (0.2f64..2.5).prop_map(Some)],
            prop_oneof![Just(0.0), 0.0f64..3.0],
            prop_oneof![Just(4u8), Just(8u8)],
            (0..rows, 0..cols, 0..rows, 0..cols),
        )
            .prop_map(
                move |(z, s, max_slope, max_step, k, conn, (sr, sc, gr, gc))| Case {
                    rows,
                    cols,
                    s,
                    z,
                    max_slope,
                    max_step,
                    k,
                    conn,
                    start: (sr, sc),
                    goal: (gr, gc),
                },
            )
    })
}

/// Independent heights in [-3, 3] m, one in ten missing.
pub fn white_noise(rows: usize, cols: usize) -> BoxedStrategy<Vec<f64>> {
    prop::collection::vec(
        prop_oneof![9 => (-3.0f64..3.0).prop_map(Some), 1 => Just(None)],
        rows * cols,
    )
    .prop_map(|z| z.into_iter().map(|h| h.unwrap_or(f64::NAN)).collect())
    .boxed()
}

/// Rolling ground (two waves plus noise) with 6 % holes: unlike [`white_noise`],
/// wide enough open ground that long paths exist.
pub fn rolling(rows: usize, cols: usize) -> BoxedStrategy<Vec<f64>> {
    (
        (
            0.0f64..3.0,
            0.05f64..0.5,
            0.0f64..3.0,
            0.05f64..0.5,
            0.0f64..0.3,
        ),
        prop::collection::vec((0.0f64..1.0, 0.0f64..1.0), rows * cols),
    )
        .prop_map(move |((a, fa, b, fb, noise), cells)| {
            cells
                .iter()
                .enumerate()
                .map(|(i, &(u, hole))| {
                    let (r, q) = ((i / cols) as f64, (i % cols) as f64);
                    if hole < 0.06 {
                        f64::NAN
                    } else {
                        a * (fa * r).sin() + b * (fb * q + 1.0).cos() + noise * (u - 0.5)
                    }
                })
                .collect()
        })
        .boxed()
}

/// Every move the spec allows: `(from, to, horizontal length, dz, n_from, n_to)`,
/// with passability (height, normal, slope), no corner cutting and the step limit.
/// One move: from, to, horizontal length, dz, and the two cells' normals.
pub type Move = (usize, usize, f64, f64, [f64; 3], [f64; 3]);

pub fn moves(c: &Case) -> Vec<Move> {
    moves_with(c, &[])
}

/// As [`moves`], with the cells where `closed` is true impassable too (an empty
/// slice closes none).
pub fn moves_with(c: &Case, closed: &[bool]) -> Vec<Move> {
    let n = c.rows * c.cols;
    let normals: Vec<Option<[f64; 3]>> =
        (0..n).map(|i| normal(c, i / c.cols, i % c.cols)).collect();
    let ok: Vec<bool> = normals
        .iter()
        .enumerate()
        .map(|(i, nm)| {
            nm.is_some_and(|v| v[2].acos().to_degrees() <= c.max_slope)
                && !closed.get(i).copied().unwrap_or(false)
        })
        .collect();
    let idx = |r: i64, q: i64| r as usize * c.cols + q as usize;
    let mut out = Vec::new();
    for u in 0..n {
        if !ok[u] {
            continue;
        }
        let (r, q) = ((u / c.cols) as i64, (u % c.cols) as i64);
        for dr in -1i64..=1 {
            for dq in -1i64..=1 {
                if (dr == 0 && dq == 0) || (c.conn == 4 && dr != 0 && dq != 0) {
                    continue;
                }
                let (nr, nq) = (r + dr, q + dq);
                if nr < 0 || nq < 0 || nr >= c.rows as i64 || nq >= c.cols as i64 {
                    continue;
                }
                let v = idx(nr, nq);
                if !ok[v] || (dr != 0 && dq != 0 && !(ok[idx(r, nq)] && ok[idx(nr, q)])) {
                    continue;
                }
                let dz = c.z[v] - c.z[u];
                if c.max_step.is_some_and(|m| dz.abs() > m) {
                    continue;
                }
                let horiz = if dr != 0 && dq != 0 {
                    c.s * 2f64.sqrt()
                } else {
                    c.s
                };
                out.push((u, v, horiz, dz, normals[u].unwrap(), normals[v].unwrap()));
            }
        }
    }
    out
}

/// Cheapest costs from `start` over directed `edges` (negative weights allowed, no
/// negative cycles): Bellman-Ford, which needs no potential for regeneration.
pub fn bellman_ford(n: usize, edges: &[(usize, usize, f64)], start: usize) -> Vec<f64> {
    let mut dist = vec![f64::INFINITY; n];
    dist[start] = 0.0;
    for _ in 0..n {
        let mut changed = false;
        for &(u, v, w) in edges {
            if dist[u] + w < dist[v] {
                dist[v] = dist[u] + w;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    dist
}
