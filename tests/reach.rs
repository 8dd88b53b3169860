//! Cost-distance (`plan::grid::reach`) against the tests' own Bellman-Ford over the
//! spec's moves, at every cell: one source or several, `reference-v1`, `time-v1`
//! and `energy-v1` with and without regeneration (whose negative moves need no
//! potential in Bellman-Ford), random grids with holes and limits, and a cost bound
//! (no path may exceed it part of the way).

mod oracle_support;

use oracle_support::*;
use proptest::prelude::*;
use rover_planner::plan::grid::GridSpace;
use rover_planner::plan::grid::reach::{
    CostRaster, SOURCE, UNREACHED, Until, cost_to_come, from_offset, path_to,
};
use rover_planner::plan::grid::setup::GridSetup;
use rover_planner::plan::objective::CostParameters;
use rover_planner::plan::prepare::Prepared;
use rover_planner::plan::search::SearchSpace;
use rover_planner::plan::{
    self, Budget, Constraints, CostModel, CostSpec, Location, PlanRequest, PlannerSpec,
};
use rover_planner::terrain::{Grid, Terrain};

/// The spec's move cost of each model, from the oracle's moves.
fn base(model: CostModel, c: &Case, p: &CostParameters) -> impl Fn(&Move) -> f64 + use<> {
    let (e, t, k, lim) = (p.energy, p.time, c.k, c.max_slope);
    move |&(_, _, d, dz, a, b): &Move| match model {
        CostModel::ReferenceV1 => {
            let dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
            (d * d + dz * dz).sqrt() * (1.0 + k * (1.0 - dot))
        }
        CostModel::EnergyV1 => {
            let w = e.mass_kg * e.gravity_m_s2 * (e.rolling_resistance * d + dz);
            (if w >= 0.0 {
                w / e.drive_efficiency
            } else {
                e.regen_efficiency * w
            }) / 3600.0
        }
        CostModel::TimeV1 => {
            let theta = (dz.abs() / d).atan().to_degrees();
            let v = t.max_speed_m_s * (1.0 - theta / lim).max(t.min_speed_fraction);
            (d * d + dz * dz).sqrt() / v
        }
    }
}

fn passable(c: &Case, (r, q): (usize, usize)) -> bool {
    normal(c, r, q).is_some_and(|n| n[2].acos().to_degrees() <= c.max_slope)
}

/// A grid request from cell `a` to cell `b` with the case's limits and the model.
fn request(
    c: &Case,
    model: CostModel,
    params: &CostParameters,
    a: (usize, usize),
    b: (usize, usize),
) -> PlanRequest {
    PlanRequest {
        start: Some(Location::cell(a.0 as i64, a.1 as i64)),
        goal: Some(Location::cell(b.0 as i64, b.1 as i64)),
        planner: PlannerSpec {
            connectivity: c.conn,
            ..PlannerSpec::default()
        },
        constraints: Constraints {
            max_slope_deg: c.max_slope,
            max_step_m: c.max_step,
            ..Constraints::default()
        },
        cost: CostSpec {
            model,
            normal_weight: c.k,
            ..CostSpec::default()
        },
        cost_parameters: params.clone(),
        waypoints: 30,
        ..PlanRequest::default()
    }
}

/// Bellman-Ford that never takes a label over `bound`: the cheapest cost over the
/// paths whose every prefix is within it (a rover cannot pass a point it lacks
/// the budget to reach, whatever regeneration gives back later).
fn within(n: usize, edges: &[(usize, usize, f64)], start: usize, bound: Option<f64>) -> Vec<f64> {
    let Some(b) = bound else {
        return bellman_ford(n, edges, start);
    };
    let mut dist = vec![f64::INFINITY; n];
    dist[start] = 0.0;
    for _ in 0..n {
        let mut changed = false;
        for &(u, v, w) in edges {
            let d = dist[u] + w;
            if d <= b && d < dist[v] {
                dist[v] = d;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    dist
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn cost_to_come_matches_bellman_ford_at_every_cell(
        c in prop_oneof![case_in(2..10), rolling_case_in(3..12)],
        model in prop_oneof![
            Just(CostModel::ReferenceV1), Just(CostModel::EnergyV1), Just(CostModel::TimeV1)
        ],
        rho in prop_oneof![Just(0.0), 0.0f64..1.0],
        extra in prop::collection::vec((0usize..100, 0usize..100), 0..3),
        bound in prop::option::of(0.5f64..20.0),
    ) {
        let mut params = CostParameters::default();
        params.energy.regen_efficiency = rho;
        let n = c.rows * c.cols;
        // The start, or the first passable cell, and the passable extra sources.
        let cell = |i: usize| (i / c.cols, i % c.cols);
        let first = std::iter::once(c.start).chain((0..n).map(cell)).find(|&s| passable(&c, s));
        let Some(first) = first else { return Ok(()) };
        let mut sources = vec![first];
        sources.extend(
            extra.iter().map(|&(r, q)| (r % c.rows, q % c.cols)).filter(|&s| passable(&c, s)),
        );
        let cost = base(model, &c, &params);
        let edges: Vec<(usize, usize, f64)> =
            moves(&c).iter().map(|m| (m.0, m.1, cost(m))).collect();
        let mut want = vec![f64::INFINITY; n];
        for &(r, q) in &sources {
            for (w, d) in want.iter_mut().zip(within(n, &edges, r * c.cols + q, bound)) {
                *w = w.min(d);
            }
        }
        let grid = Grid::new(c.rows, c.cols, c.s, [1.0, 2.0], c.z.clone()).unwrap();
        let t = Terrain::new(grid);
        let req = request(&c, model, &params, first, first);
        let Prepared::Grid(setup) = plan::prepare(&t, &req).unwrap() else {
            panic!("a grid setup")
        };
        let until = Until { max_cost: bound, ..Until::default() };
        let got = cost_to_come(&t, &setup, &sources, &until, &Budget::default()).unwrap();
        // The path to the farthest reached cell, walked back with no new search:
        // legal moves only (the oracle's list), from a source, summing to its cost.
        let far = (0..n).filter(|&v| got.cost[v].is_finite()).max_by(|&a, &b| {
            got.cost[a].total_cmp(&got.cost[b])
        });
        if let Some(v) = far {
            let cells = path_to(&got, (v / c.cols, v % c.cols)).expect("a path");
            prop_assert!(sources.contains(&cells[0]), "starts at {:?}", cells[0]);
            prop_assert_eq!(*cells.last().unwrap(), (v / c.cols, v % c.cols));
            let all = moves(&c);
            let mut sum = 0.0;
            for w in cells.windows(2) {
                let (a, b) = (w[0].0 * c.cols + w[0].1, w[1].0 * c.cols + w[1].1);
                let m = all.iter().find(|m| m.0 == a && m.1 == b);
                prop_assert!(m.is_some(), "illegal move {:?} -> {:?}", w[0], w[1]);
                sum += cost(m.unwrap());
            }
            let first = cells[0].0 * c.cols + cells[0].1;
            let want_v = got.cost[v] - got.cost[first];
            prop_assert!((sum - want_v).abs() <= 1e-9 * want_v.abs().max(1.0),
                "path sums to {sum}, raster says {want_v}");
        }
        for (v, (&w, &g)) in want.iter().zip(&got.cost).enumerate() {
            let w = if bound.is_some_and(|b| w > b) { f64::INFINITY } else { w };
            prop_assert!(
                (w.is_infinite() && g.is_infinite())
                    || (g - w).abs() <= 1e-9 * w.abs().max(1.0),
                "{model:?} cell {v}: {g} vs oracle {w} (sources {sources:?})"
            );
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 120, ..ProptestConfig::default() })]

    /// Each matrix entry is what a single `astar` job between the pair finds.
    #[test]
    fn matrix_entries_equal_single_astar_jobs(
        c in prop_oneof![case_in(3..9), rolling_case_in(3..10)],
        model in prop_oneof![
            Just(CostModel::ReferenceV1), Just(CostModel::EnergyV1), Just(CostModel::TimeV1)
        ],
        rho in 0.0f64..1.0,
        picks in prop::collection::vec((0usize..100, 0usize..100), 2..5),
    ) {
        let mut params = CostParameters::default();
        params.energy.regen_efficiency = rho;
        let cells: Vec<(usize, usize)> = picks
            .iter()
            .map(|&(r, q)| (r % c.rows, q % c.cols))
            .filter(|&s| passable(&c, s))
            .collect();
        if cells.len() < 2 {
            return Ok(());
        }
        let (sources, targets) = (&cells[..1], &cells[1..]);
        let t = Terrain::new(Grid::new(c.rows, c.cols, c.s, [1.0, 2.0], c.z.clone()).unwrap());
        let req = |a, b| request(&c, model, &params, a, b);
        let Prepared::Grid(setup) = plan::prepare(&t, &req(sources[0], sources[0])).unwrap() else {
            panic!("a grid setup")
        };
        let m = rover_planner::plan::grid::matrix::matrix(&t, &setup, sources, targets, &Budget::default())
            .unwrap();
        for (j, &goal) in targets.iter().enumerate() {
            let single = plan::prepare(&t, &req(sources[0], goal))
                .ok()
                .and_then(|p| plan::solve(&t, &p, 30, &Budget::default()).ok());
            match (&m.entries[0][j], single) {
                (Some(e), Some(out)) => {
                    prop_assert!((e.cost - out.path.cost).abs() <= 1e-9 * out.path.cost.abs().max(1.0),
                        "{model:?} to {goal:?}: matrix {} vs astar {}", e.cost, out.path.cost);
                    prop_assert_eq!(e.cells.first(), Some(&sources[0]));
                    prop_assert_eq!(e.cells.last(), Some(&goal));
                }
                (None, None) => {}
                (e, s) => prop_assert!(false, "matrix {e:?} vs astar {:?}", s.map(|o| o.path.cost)),
            }
        }
    }
}

/// The case's first passable cell (its start where that is) and the passable ones
/// of `extra` (taken modulo the size): `None` where no cell is passable.
fn sources_of(c: &Case, extra: &[(usize, usize)]) -> Option<Vec<(usize, usize)>> {
    let cell = |i: usize| (i / c.cols, i % c.cols);
    let mut all = std::iter::once(c.start).chain((0..c.rows * c.cols).map(cell));
    let mut sources = vec![all.find(|&s| passable(c, s))?];
    sources.extend(
        extra
            .iter()
            .map(|&(r, q)| (r % c.rows, q % c.cols))
            .filter(|&s| passable(c, s)),
    );
    Some(sources)
}

/// Bit for bit the same rasters.
fn same(a: &CostRaster, b: &CostRaster) -> bool {
    a.cost
        .iter()
        .map(|x| x.to_bits())
        .eq(b.cost.iter().map(|x| x.to_bits()))
        && a.from == b.from
        && a.expanded == b.expanded
}

/// Under `reference-v1` (no zones, so the search's costs are the raster's, but
/// for a source's 0 where the search had the least positive f64, which adding a
/// move absorbs), each reached cell's code names the first move, in the planner's
/// order, from a reached neighbour whose cost plus the move's exact cost is the
/// cell's, bit for bit; a source says SOURCE, an unreached cell UNREACHED.
fn codes_follow_the_rule(
    t: &Terrain,
    setup: &GridSetup,
    got: &CostRaster,
    sources: &[(usize, usize)],
) -> Result<(), TestCaseError> {
    let space = GridSpace::new(t, setup);
    let cols = got.cols;
    for v in 0..got.cost.len() {
        let (code, g) = (got.from[v], got.cost[v]);
        if !g.is_finite() {
            prop_assert_eq!(code, UNREACHED);
            continue;
        }
        if code == SOURCE {
            prop_assert!(
                sources.contains(&(v / cols, v % cols)),
                "cell {} says SOURCE",
                v
            );
            continue;
        }
        let (dr, dc) = from_offset(code).expect("a move's code");
        let u = ((v / cols) as isize + dr) as usize * cols + ((v % cols) as isize + dc) as usize;
        let mut first = None;
        space.expand(v as u32, &(), &mut |j, step, ()| {
            if first.is_none() && got.cost[j as usize] + step == g {
                first = Some(j as usize);
            }
        });
        prop_assert_eq!(first, Some(u), "cell {} cost {} code {}", v, g, code);
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 150, ..ProptestConfig::default() })]

    /// The parallel settle gives the same raster on 1, 2, 3 and 4 threads, bit for
    /// bit (costs, predecessor codes, expansions), the oracle's costs, and codes by
    /// its rule (checked exactly under `reference-v1`). `energy-v1` runs on one
    /// thread whatever is asked, and must be unaffected by the setting.
    #[test]
    fn cost_to_come_is_the_same_on_any_number_of_threads(
        c in prop_oneof![case_in(2..12), rolling_case_in(3..40)],
        model in prop_oneof![
            2 => Just(CostModel::ReferenceV1), 2 => Just(CostModel::TimeV1), 1 => Just(CostModel::EnergyV1)
        ],
        extra in prop::collection::vec((0usize..100, 0usize..100), 0..3),
        bound in prop::option::of(0.5f64..30.0),
    ) {
        let params = CostParameters::default();
        let Some(sources) = sources_of(&c, &extra) else { return Ok(()) };
        let n = c.rows * c.cols;
        let cost = base(model, &c, &params);
        let edges: Vec<(usize, usize, f64)> =
            moves(&c).iter().map(|m| (m.0, m.1, cost(m))).collect();
        let mut want = vec![f64::INFINITY; n];
        for &(r, q) in &sources {
            for (w, d) in want.iter_mut().zip(within(n, &edges, r * c.cols + q, bound)) {
                *w = w.min(d);
            }
        }
        let t = Terrain::new(Grid::new(c.rows, c.cols, c.s, [1.0, 2.0], c.z.clone()).unwrap());
        let req = request(&c, model, &params, sources[0], sources[0]);
        let Prepared::Grid(setup) = plan::prepare(&t, &req).unwrap() else {
            panic!("a grid setup")
        };
        let run = |threads| {
            let until = Until { max_cost: bound, threads, ..Until::default() };
            cost_to_come(&t, &setup, &sources, &until, &Budget::default()).unwrap()
        };
        let one = run(1);
        for threads in 2..=4 {
            prop_assert!(same(&one, &run(threads)), "{model:?}: {threads} threads differ from one");
        }
        for (v, (&w, &g)) in want.iter().zip(&one.cost).enumerate() {
            let w = if bound.is_some_and(|b| w > b) { f64::INFINITY } else { w };
            prop_assert!(
                (w.is_infinite() && g.is_infinite())
                    || (g - w).abs() <= 1e-9 * w.abs().max(1.0),
                "{model:?} cell {v}: {g} vs oracle {w} (sources {sources:?})"
            );
        }
        if model == CostModel::ReferenceV1 {
            codes_follow_the_rule(&t, &setup, &one, &sources)?;
        }
    }
}

/// On a raster large enough that the threads share most buckets, with holes, a
/// bound and several sources: the same raster on 1 to 4 threads, codes by the rule.
#[test]
fn a_larger_raster_is_the_same_on_any_number_of_threads() {
    let (rows, cols) = (301, 257);
    let z: Vec<f64> = (0..rows * cols)
        .map(|i| {
            let (x, y) = ((i % cols) as f64, (i / cols) as f64);
            // Holes where a hash of the cell falls low: about 3 %.
            if (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 58 == 0 {
                return f64::NAN;
            }
            1.5 * (x * 0.07).sin() * (y * 0.05).cos() + 0.04 * (x * 0.9 + y * 1.3).sin()
        })
        .collect();
    let t = Terrain::new(Grid::new(rows, cols, 0.5, [0.0, 0.0], z).unwrap());
    let sources = [(150, 128), (10, 10), (290, 250)];
    let sources: Vec<_> = sources
        .into_iter()
        .filter(|&(r, c)| {
            t.layers.slope_deg(r * cols + c) <= 30.0 && !t.grid.heights()[r * cols + c].is_nan()
        })
        .collect();
    assert!(!sources.is_empty());
    for model in [CostModel::ReferenceV1, CostModel::TimeV1] {
        for bound in [None, Some(40.0)] {
            let req = PlanRequest {
                start: Some(Location::cell(sources[0].0 as i64, sources[0].1 as i64)),
                goal: Some(Location::cell(sources[0].0 as i64, sources[0].1 as i64)),
                cost: CostSpec {
                    model,
                    ..CostSpec::default()
                },
                waypoints: 30,
                ..PlanRequest::default()
            };
            let Prepared::Grid(setup) = plan::prepare(&t, &req).unwrap() else {
                panic!("a grid setup")
            };
            let run = |threads| {
                let until = Until {
                    max_cost: bound,
                    threads,
                    ..Until::default()
                };
                cost_to_come(&t, &setup, &sources, &until, &Budget::default()).unwrap()
            };
            let one = run(1);
            assert!(one.cost.iter().filter(|c| c.is_finite()).count() > 1000);
            for threads in 2..=4 {
                assert!(
                    same(&one, &run(threads)),
                    "{model:?} {bound:?}: {threads} threads differ"
                );
            }
            if model == CostModel::ReferenceV1 {
                codes_follow_the_rule(&t, &setup, &one, &sources).unwrap();
            }
        }
    }
}

/// A cost-distance search under way stops within 100 ms of a cancel, saying so,
/// on the default threads, one, and more than the machine may have.
#[test]
fn a_running_cost_distance_search_stops_soon_after_cancel() {
    use rover_planner::plan::StopReason;
    use std::time::{Duration, Instant};
    let grid = Grid::from_fn(1500, 1500, 0.5, [0.0, 0.0], |x, y| {
        0.3 * (x * 0.05).sin() * (y * 0.04).cos()
    })
    .unwrap();
    let t = Terrain::new(grid);
    let req = PlanRequest {
        start: Some(Location::cell(0, 0)),
        goal: Some(Location::cell(0, 0)),
        waypoints: 30,
        ..PlanRequest::default()
    };
    let Prepared::Grid(setup) = plan::prepare(&t, &req).unwrap() else {
        panic!("a grid setup")
    };
    for threads in [0, 1, 3] {
        let budget = Budget::default();
        let (cancel, progress) = (budget.cancel.clone(), budget.progress.clone());
        let canceller = std::thread::spawn(move || {
            while progress.get() == 0 {
                std::thread::sleep(Duration::from_millis(1));
            }
            let at = Instant::now();
            cancel.cancel();
            at
        });
        let until = Until {
            threads,
            ..Until::default()
        };
        let res = cost_to_come(&t, &setup, &[(0, 0)], &until, &budget);
        let stopped_at = Instant::now();
        let cancelled_at = canceller.join().unwrap();
        assert_eq!(res.err(), Some(StopReason::Cancelled), "{threads} threads");
        let took = stopped_at.duration_since(cancelled_at);
        assert!(
            took < Duration::from_millis(100),
            "{threads} threads: {took:?}"
        );
    }
}
