//! Visiting order (`plan::tour`) against brute force over every permutation, on
//! random asymmetric matrices with negative and missing entries, for each way a
//! tour may end; beyond the exact range, the heuristic's order is a permutation
//! whose cost is what it says, no worse than nearest neighbour, and above its bound.

use proptest::prelude::*;
use rover_planner::plan::tour::{EXACT_MAX_GOALS, End, order};

fn permutations(items: &mut Vec<usize>, k: usize, out: &mut Vec<Vec<usize>>) {
    if k == items.len() {
        out.push(items.clone());
        return;
    }
    for i in k..items.len() {
        items.swap(k, i);
        permutations(items, k + 1, out);
        items.swap(k, i);
    }
}

fn priced(m: &[Vec<f64>], order: &[usize], end: End) -> f64 {
    let k = order.len();
    let mut at = 0;
    let mut sum = 0.0;
    for &g in order {
        sum += m[at][g];
        at = g;
    }
    sum + match end {
        End::Open => 0.0,
        End::Return => m[at][0],
        End::Fixed => m[at][k + 1],
    }
}

fn matrix(n: usize) -> impl Strategy<Value = Vec<Vec<f64>>> {
    prop::collection::vec(
        prop::collection::vec(prop_oneof![8 => -2.0f64..20.0, 1 => Just(f64::INFINITY)], n),
        n,
    )
}

fn ends() -> impl Strategy<Value = End> {
    prop_oneof![Just(End::Open), Just(End::Return), Just(End::Fixed)]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn exact_orders_equal_brute_force(
        (k, m) in (0usize..=8).prop_flat_map(|k| (Just(k), matrix(k + 2))),
        end in ends(),
    ) {
        let cost = |a: usize, b: usize| m[a][b];
        let mut all = Vec::new();
        permutations(&mut (1..=k).collect(), 0, &mut all);
        let best = all.iter().map(|p| priced(&m, p, end)).fold(f64::INFINITY, f64::min);
        match order(&cost, k, end) {
            None => prop_assert!(best.is_infinite(), "no tour, brute force {best}"),
            Some(t) => {
                prop_assert!(t.exact);
                let mut sorted = t.order.clone();
                sorted.sort();
                prop_assert_eq!(sorted, (1..=k).collect::<Vec<_>>());
                prop_assert!((t.cost - priced(&m, &t.order, end)).abs() < 1e-9);
                prop_assert!((t.cost - best).abs() < 1e-9, "{} vs brute force {best}", t.cost);
            }
        }
    }

    #[test]
    fn the_heuristic_beyond_the_exact_range_is_honest(
        m in matrix(EXACT_MAX_GOALS + 8).prop_map(|mut m| {
            // Every pair reachable, so a nearest-neighbour tour exists.
            for row in &mut m { for v in row.iter_mut() { if v.is_infinite() { *v = 30.0; } } }
            m
        }),
        end in ends(),
    ) {
        let k = EXACT_MAX_GOALS + 6;
        let cost = |a: usize, b: usize| m[a][b];
        let t = order(&cost, k, end).expect("complete graph");
        prop_assert!(!t.exact);
        let mut sorted = t.order.clone();
        sorted.sort();
        prop_assert_eq!(sorted, (1..=k).collect::<Vec<_>>());
        prop_assert!((t.cost - priced(&m, &t.order, end)).abs() < 1e-9);
        prop_assert!(t.lower_bound <= t.cost + 1e-9);
        // Nearest neighbour, priced here: the local search starts from it.
        let (mut at, mut left, mut nn) = (0, (1..=k).collect::<Vec<_>>(), Vec::new());
        while !left.is_empty() {
            let i = (0..left.len()).min_by(|&a, &b| m[at][left[a]].total_cmp(&m[at][left[b]])).unwrap();
            at = left.swap_remove(i);
            nn.push(at);
        }
        prop_assert!(t.cost <= priced(&m, &nn, end) + 1e-9);
    }
}
