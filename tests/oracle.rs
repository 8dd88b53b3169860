//! Optimality against an independent, obviously-correct Dijkstra written here from
//! `cost-model.md` alone (its own normals, passability and move costs).

use proptest::prelude::*;
use rover_planner::plan::{
    self, Algorithm, Budget, Constraints, CostSpec, HeuristicKind, Location, PlanError,
    PlanRequest, PlannerSpec,
};
use rover_planner::terrain::{Grid, Terrain};

mod oracle_support;

use oracle_support::*;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Some(optimal cost) or None when the goal is unreachable or an endpoint is blocked.
fn oracle(c: &Case) -> Option<f64> {
    oracle_tol(c, 0.0)
}

/// As [`oracle`], ending at any cell whose centre is within `tol` metres of the goal.
fn oracle_tol(c: &Case, tol: f64) -> Option<f64> {
    let n = c.rows * c.cols;
    let ok = |r: usize, q: usize| {
        normal(c, r, q).is_some_and(|v| v[2].acos().to_degrees() <= c.max_slope)
    };
    if !ok(c.start.0, c.start.1) || !ok(c.goal.0, c.goal.1) {
        return None;
    }
    // The spec's moves with their `reference-v1` costs, by origin cell.
    let mut out: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
    for (u, v, horiz, dz, a, b) in moves(c) {
        let dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        out[u].push((
            v,
            (horiz * horiz + dz * dz).sqrt() * (1.0 + c.k * (1.0 - dot)),
        ));
    }
    let (s, g) = (c.start.0 * c.cols + c.start.1, c.goal.0 * c.cols + c.goal.1);
    let mut dist = vec![f64::INFINITY; n];
    let mut heap = BinaryHeap::new();
    dist[s] = 0.0;
    heap.push(Reverse((ordered(0.0), s)));
    while let Some(Reverse((d, u))) = heap.pop() {
        let d = d.0;
        if d > dist[u] {
            continue;
        }
        let (ur, uq) = ((u / c.cols) as f64, (u % c.cols) as f64);
        let dist_goal =
            c.s * ((ur - c.goal.0 as f64).powi(2) + (uq - c.goal.1 as f64).powi(2)).sqrt();
        if u == g || dist_goal <= tol {
            return Some(d);
        }
        for &(v, cost) in &out[u] {
            if d + cost < dist[v] {
                dist[v] = d + cost;
                heap.push(Reverse((ordered(d + cost), v)));
            }
        }
    }
    None
}

/// What the library says: Ok(cost), Err(true) = no path, Err(false) = endpoint refused.
fn library(c: &Case, algorithm: Algorithm) -> Result<f64, bool> {
    library_with(
        c,
        PlannerSpec {
            algorithm,
            ..PlannerSpec::default()
        },
    )
    .map(|o| o.0)
}

/// The library with any planner settings: Ok((cost, optimal flag)).
fn library_with(c: &Case, planner: PlannerSpec) -> Result<(f64, bool), bool> {
    let grid = Grid::new(c.rows, c.cols, c.s, [3.0, -2.0], c.z.clone()).unwrap();
    let t = Terrain::new(grid);
    let req = PlanRequest {
        start: Some(Location::cell(c.start.0 as i64, c.start.1 as i64)),
        goal: Some(Location::cell(c.goal.0 as i64, c.goal.1 as i64)),
        via: Vec::new(),
        planner: PlannerSpec {
            connectivity: c.conn,
            ..planner.clone()
        },
        constraints: Constraints {
            max_slope_deg: c.max_slope,
            max_step_m: c.max_step,
            ..Constraints::default()
        },
        cost: CostSpec {
            normal_weight: c.k,
            ..CostSpec::default()
        },
        waypoints: 30,
        cost_parameters: Default::default(),
    };
    let prepared = match plan::prepare(&t, &req) {
        Ok(p) => p,
        Err(PlanError::Invalid(_)) => return Err(false),
        Err(e) => panic!("unexpected {e:?}"),
    };
    match plan::solve(&t, &prepared, 30, &Budget::default()) {
        Ok(out) => {
            // The reported cost must also be the sum of the path's own moves.
            assert_eq!(out.path.grid_cells().first(), Some(&[c.start.0, c.start.1]));
            let end = out.path.grid_cells().last().unwrap();
            let d = c.s
                * ((end[0] as f64 - c.goal.0 as f64).powi(2)
                    + (end[1] as f64 - c.goal.1 as f64).powi(2))
                .sqrt();
            assert!(
                d <= planner.goal_tolerance_m.unwrap_or(0.0) + 1e-12,
                "ended {d} m from the goal"
            );
            assert_eq!(out.waypoints.len(), 30);
            // Both ends at once exactly where asked for and exact.
            let consistent = match planner.algorithm {
                Algorithm::Dijkstra => true,
                Algorithm::Astar => planner.heuristic != HeuristicKind::Manhattan || c.conn == 4,
                _ => false,
            };
            // Unasked, only terrains of 2^18 cells and more are searched from both
            // ends; these are all smaller.
            let two_sided = planner.bidirectional == Some(true)
                && consistent
                && planner.weight == 1.0
                && planner.goal_tolerance_m.unwrap_or(0.0) == 0.0
                && c.start != c.goal;
            assert_eq!(out.stats.bidirectional, two_sided);
            // The reported cost is the sum of the moves along the reported cells.
            let resum = path_cost(c, out.path.grid_cells());
            assert!(
                (resum - out.path.cost).abs() <= 1e-9 * resum.max(1e-12),
                "{resum} vs {}",
                out.path.cost
            );
            Ok((out.path.cost, out.path.optimal))
        }
        Err(PlanError::NoPath { .. }) => Err(true),
        Err(e) => panic!("unexpected {e:?}"),
    }
}

/// Re-adds a path's move costs with the oracle's own normals, checking every move is legal.
fn path_cost(c: &Case, cells: &[[usize; 2]]) -> f64 {
    let mut total = 0.0;
    for w in cells.windows(2) {
        let (a, b) = (w[0], w[1]);
        let (dr, dq) = (b[0] as i64 - a[0] as i64, b[1] as i64 - a[1] as i64);
        assert!(
            dr.abs() <= 1 && dq.abs() <= 1 && (dr, dq) != (0, 0),
            "not a move: {a:?} -> {b:?}"
        );
        assert!(
            c.conn == 8 || dr == 0 || dq == 0,
            "diagonal in 4-connectivity"
        );
        let na = normal(c, a[0], a[1]).expect("path cell has a normal");
        let nb = normal(c, b[0], b[1]).expect("path cell has a normal");
        for n in [na, nb] {
            assert!(
                n[2].acos().to_degrees() <= c.max_slope,
                "path enters a steep cell"
            );
        }
        if dr != 0 && dq != 0 {
            for (r, q) in [(a[0], b[1]), (b[0], a[1])] {
                let n = normal(c, r, q).expect("corner cell has a normal");
                assert!(n[2].acos().to_degrees() <= c.max_slope, "corner cut");
            }
        }
        let dz = c.z[b[0] * c.cols + b[1]] - c.z[a[0] * c.cols + a[1]];
        assert!(c.max_step.is_none_or(|m| dz.abs() <= m), "step too high");
        let horiz = if dr != 0 && dq != 0 {
            c.s * 2f64.sqrt()
        } else {
            c.s
        };
        let dot = na[0] * nb[0] + na[1] * nb[1] + na[2] * nb[2];
        total += (horiz * horiz + dz * dz).sqrt() * (1.0 + c.k * (1.0 - dot));
    }
    total
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 600, ..ProptestConfig::default() })]

    #[test]
    fn astar_and_dijkstra_match_the_oracle(c in case()) {
        let want = oracle(&c);
        for alg in [Algorithm::Astar, Algorithm::Dijkstra] {
            let got = library(&c, alg);
            match (want, got) {
                (Some(w), Ok(g)) => prop_assert!(
                    (w - g).abs() <= 1e-9 * w.abs().max(1e-12),
                    "{alg:?}: oracle {w} vs library {g}"
                ),
                (None, Err(_)) => {}
                (w, g) => prop_assert!(false, "{alg:?}: oracle {w:?} vs library {g:?}"),
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    /// Every admissible heuristic gives the optimum and says so; the others stay
    /// within their bound and do not claim optimality.
    #[test]
    fn heuristics_and_weights_keep_their_promises(c in case(), w in 1.0f64..3.0) {
        use rover_planner::plan::HeuristicKind::*;
        let Some(opt) = oracle(&c) else { return Ok(()) };
        let close = |x: f64| (x - opt).abs() <= 1e-9 * opt.max(1e-12);
        for h in [Euclidean, Octile, Chebyshev, Manhattan] {
            let (cost, optimal) = library_with(&c, PlannerSpec { heuristic: h, ..PlannerSpec::default() }).unwrap();
            let admissible = h != Manhattan || c.conn == 4;
            if admissible {
                prop_assert!(close(cost) && optimal, "{h:?}: {cost} vs {opt}");
            } else {
                prop_assert!(cost >= opt - 1e-9 && !optimal);
            }
        }
        let (cost, optimal) = library_with(&c, PlannerSpec { weight: w, ..PlannerSpec::default() }).unwrap();
        prop_assert!(cost <= w * opt * (1.0 + 1e-9) && cost >= opt * (1.0 - 1e-9), "weighted {w}: {cost} vs {opt}");
        prop_assert_eq!(optimal, w == 1.0);
        // The thesis heuristic with only its distance term is A*; with the others it is not claimed optimal.
        let (cost, optimal) = library_with(&c, PlannerSpec { algorithm: Algorithm::ThesisAstar, alpha: 1.0, beta: 0.0, gamma: 0.0, ..PlannerSpec::default() }).unwrap();
        prop_assert!(close(cost) && optimal);
        let (cost, optimal) = library_with(&c, PlannerSpec { algorithm: Algorithm::ThesisAstar, ..PlannerSpec::default() }).unwrap();
        prop_assert!(cost >= opt * (1.0 - 1e-9) && !optimal);
    }

    /// Goal tolerance: the cheapest path to any cell within r metres of the goal.
    #[test]
    fn goal_tolerance_matches_a_multi_goal_oracle(c in case(), tol_cells in 0.0f64..3.0) {
        let tol = tol_cells * c.s;
        let want = oracle_tol(&c, tol);
        let got = library_with(&c, PlannerSpec { goal_tolerance_m: Some(tol), ..PlannerSpec::default() });
        match (want, got) {
            (Some(w), Ok((g, optimal))) => prop_assert!((w - g).abs() <= 1e-9 * w.max(1e-12) && optimal, "{w} vs {g}"),
            (None, Err(_)) => {}
            (w, g) => prop_assert!(false, "oracle {w:?} vs library {g:?}"),
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    /// The two-sided search (two threads, pruning against each other) finds the
    /// oracle's optimum with Dijkstra and every consistent heuristic, on grids large
    /// enough that the sides run at the same time.
    #[test]
    fn bidirectional_search_matches_the_oracle(c in prop_oneof![case_in(2..11), rolling_case_in(2..64)]) {
        use rover_planner::plan::HeuristicKind::*;
        let want = oracle(&c);
        for (algorithm, heuristic) in [
            (Algorithm::Dijkstra, Euclidean),
            (Algorithm::Astar, Euclidean),
            (Algorithm::Astar, Octile),
            (Algorithm::Astar, Chebyshev),
            (Algorithm::Astar, Manhattan),
        ] {
            if heuristic == Manhattan && c.conn == 8 {
                continue;
            }
            let planner = PlannerSpec { algorithm, heuristic, bidirectional: Some(true), ..PlannerSpec::default() };
            match (want, library_with(&c, planner)) {
                (Some(w), Ok((g, optimal))) => prop_assert!(
                    (w - g).abs() <= 1e-9 * w.abs().max(1e-12) && optimal,
                    "{algorithm:?} {heuristic:?}: oracle {w} vs library {g}"
                ),
                (None, Err(_)) => {}
                (w, g) => prop_assert!(false, "{algorithm:?} {heuristic:?}: oracle {w:?} vs library {g:?}"),
            }
        }
    }
}

#[test]
fn unreachable_goal_is_no_path_on_both_sides() {
    // A wall of missing cells splits the grid.
    let (rows, cols) = (5, 5);
    let mut z = vec![0.0; rows * cols];
    for r in 0..rows {
        z[r * cols + 2] = f64::NAN;
    }
    let c = Case {
        rows,
        cols,
        s: 1.0,
        z,
        max_slope: 30.0,
        max_step: None,
        k: 1.0,
        conn: 8,
        start: (0, 0),
        goal: (4, 4),
    };
    assert_eq!(oracle(&c), None);
    assert_eq!(library(&c, Algorithm::Astar), Err(true));
}
