//! Visiting order: given the cost between every pair of stops (a matrix, not
//! necessarily symmetric, and negative where regeneration pays), the order of the
//! goals that minimises the total from the start, optionally back to it or on to a
//! fixed end. Exact up to [`EXACT_MAX_GOALS`] goals (Held-Karp dynamic programming,
//! `O(2^k k^2)`); beyond, nearest neighbour improved by 2-opt and Or-opt moves to
//! a local optimum, reported with a lower bound so the gap is known.

/// Largest number of goals ordered exactly (4096 subsets x 12 x 12 steps).
pub const EXACT_MAX_GOALS: usize = 12;

/// Where a tour ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum End {
    /// At the last goal visited.
    Open,
    /// Back at the start.
    Return,
    /// At a fixed end stop.
    Fixed,
}

/// The stops are indexed 0 = start, 1..=k the goals, k + 1 the fixed end (with
/// [`End::Fixed`]); `cost(a, b)` is the cost from stop a to stop b, `INFINITY`
/// where b cannot be reached from a.
#[derive(Debug, Clone, PartialEq)]
pub struct Tour {
    /// The goals (1..=k) in visiting order.
    pub order: Vec<usize>,
    pub cost: f64,
    /// Whether `order` is proven optimal.
    pub exact: bool,
    /// A lower bound on the optimal cost (equal to `cost` when exact).
    pub lower_bound: f64,
}

fn total(cost: &dyn Fn(usize, usize) -> f64, order: &[usize], k: usize, end: End) -> f64 {
    let mut at = 0;
    let mut sum = 0.0;
    for &g in order {
        sum += cost(at, g);
        at = g;
    }
    match end {
        End::Open => sum,
        End::Return => sum + cost(at, 0),
        End::Fixed => sum + cost(at, k + 1),
    }
}

/// The best order of `k` goals, or `None` when no order reaches them all.
pub fn order(cost: &dyn Fn(usize, usize) -> f64, k: usize, end: End) -> Option<Tour> {
    let t = if k <= EXACT_MAX_GOALS {
        held_karp(cost, k, end)?
    } else {
        local_search(cost, k, end)?
    };
    t.cost.is_finite().then_some(t)
}

fn held_karp(cost: &dyn Fn(usize, usize) -> f64, k: usize, end: End) -> Option<Tour> {
    if k == 0 {
        let c = total(cost, &[], k, end);
        return Some(Tour {
            order: Vec::new(),
            cost: c,
            exact: true,
            lower_bound: c,
        });
    }
    let full = (1usize << k) - 1;
    // best[set][j]: cheapest from the start through `set` ending at goal j + 1.
    let mut best = vec![f64::INFINITY; (full + 1) * k];
    let mut from = vec![usize::MAX; (full + 1) * k];
    for j in 0..k {
        best[(1 << j) * k + j] = cost(0, j + 1);
    }
    for set in 1..=full {
        for j in 0..k {
            let here = best[set * k + j];
            if set & (1 << j) == 0 || !here.is_finite() {
                continue;
            }
            for n in 0..k {
                if set & (1 << n) != 0 {
                    continue;
                }
                let next = set | (1 << n);
                let c = here + cost(j + 1, n + 1);
                if c < best[next * k + n] {
                    best[next * k + n] = c;
                    from[next * k + n] = j;
                }
            }
        }
    }
    let close = |j: usize| match end {
        End::Open => 0.0,
        End::Return => cost(j + 1, 0),
        End::Fixed => cost(j + 1, k + 1),
    };
    let (mut j, c) = (0..k)
        .map(|j| (j, best[full * k + j] + close(j)))
        .min_by(|a, b| a.1.total_cmp(&b.1))?;
    if !c.is_finite() {
        return None;
    }
    let mut order = Vec::with_capacity(k);
    let mut set = full;
    loop {
        order.push(j + 1);
        let prev = from[set * k + j];
        set &= !(1 << j);
        if prev == usize::MAX {
            break;
        }
        j = prev;
    }
    order.reverse();
    Some(Tour {
        order,
        cost: c,
        exact: true,
        lower_bound: c,
    })
}

/// Every stop that must be entered (each goal, and the end when it is not the last
/// goal) is entered once by some edge: the sum of each one's cheapest way in.
fn lower_bound(cost: &dyn Fn(usize, usize) -> f64, k: usize, end: End) -> f64 {
    let entered: Vec<usize> = match end {
        End::Open => (1..=k).collect(),
        End::Return => (0..=k).collect(),
        End::Fixed => (1..=k + 1).collect(),
    };
    // Edges leave the start or a goal, never the fixed end.
    entered
        .iter()
        .map(|&b| {
            (0..=k)
                .filter(|&a| a != b)
                .map(|a| cost(a, b))
                .fold(f64::INFINITY, f64::min)
        })
        .sum()
}

fn local_search(cost: &dyn Fn(usize, usize) -> f64, k: usize, end: End) -> Option<Tour> {
    // Nearest neighbour from the start.
    let mut order = Vec::with_capacity(k);
    let mut left: Vec<usize> = (1..=k).collect();
    let mut at = 0;
    while !left.is_empty() {
        let (i, _) = left
            .iter()
            .enumerate()
            .map(|(i, &g)| (i, cost(at, g)))
            .min_by(|a, b| a.1.total_cmp(&b.1))?;
        at = left.swap_remove(i);
        order.push(at);
    }
    let mut best = total(cost, &order, k, end);
    // 2-opt (reverse a stretch) and Or-opt (move a stretch of 1 to 3 elsewhere),
    // first improvement, until neither helps. Costs may be asymmetric, so every
    // candidate is priced whole.
    let mut improved = true;
    while improved {
        improved = false;
        for i in 0..k {
            for j in i + 1..k {
                let mut cand = order.clone();
                cand[i..=j].reverse();
                let c = total(cost, &cand, k, end);
                if c < best - 1e-12 * best.abs().max(1.0) {
                    (order, best, improved) = (cand, c, true);
                }
            }
        }
        for len in 1..=3.min(k) {
            for i in 0..=k - len {
                for at in 0..=k - len {
                    if at == i {
                        continue;
                    }
                    let mut cand = order.clone();
                    let seg: Vec<usize> = cand.drain(i..i + len).collect();
                    cand.splice(at..at, seg);
                    let c = total(cost, &cand, k, end);
                    if c < best - 1e-12 * best.abs().max(1.0) {
                        (order, best, improved) = (cand, c, true);
                    }
                }
            }
        }
    }
    Some(Tour {
        order,
        cost: best,
        exact: false,
        lower_bound: lower_bound(cost, k, end).min(best),
    })
}
