//! Full-raster cost-distance (`plan::grid::reach::cost_to_come`): `reference-v1`,
//! default constraints (30 deg), no bound, no targets, from the traversable cell
//! nearest the centre (`examples/support/centre.rs`) of the `fractal` terrains
//! `benches/grid_planners.rs` times, at 1024^2 and 2048^2. The Python peers
//! (scikit-image's MCP, scipy's Dijkstra) run on the same problem in
//! `benches/peers/reach_compare.sh`; figures in `benches/reach-results.md`.
//!
//! cargo bench --bench reach
//!
//! `rover_planner_cost_to_come` runs on the default threads (the machine's, at
//! most 4), `_1_thread` on one.
//!
//! Exactness is checked before anything is timed: at 256^2 every cell against an
//! independent Dijkstra below (a binary heap over the move costs recomputed from
//! the layers, as `benches/grid_planners.rs`'s peer does), and at each timed size a
//! few far cells against a one-pair A* job (`plan::solve`) to 1e-9.

use criterion::{Criterion, criterion_group, criterion_main};
use ordered_float::OrderedFloat;
use rover_planner::plan::grid::GridSetup;
use rover_planner::plan::grid::reach::{Until, cost_to_come};
use rover_planner::plan::prepare::Prepared;
use rover_planner::plan::{self, Budget, Location, PlanRequest};
use rover_planner::terrain::{Terrain, TerrainSpec};
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::hint::black_box;
use std::time::Duration;

#[path = "../examples/support/centre.rs"]
mod centre;

fn fractal(n: usize) -> Terrain {
    let spec = serde_json::json!({"generator": "fractal", "rows": n, "cols": n, "cell_size": 0.5, "seed": 7});
    let spec = TerrainSpec::from_value(spec).expect("a valid terrain description");
    Terrain::new(spec.build(usize::MAX).expect("the terrain builds"))
}

fn request(a: (usize, usize), b: (usize, usize)) -> PlanRequest {
    PlanRequest {
        start: Some(Location::cell(a.0 as i64, a.1 as i64)),
        goal: Some(Location::cell(b.0 as i64, b.1 as i64)),
        waypoints: 30,
        ..PlanRequest::default()
    }
}

/// The source and the setup the raster is computed under.
fn setup(t: &Terrain) -> ((usize, usize), GridSetup) {
    let s = centre::source(t, 30.0);
    match plan::prepare(t, &request(s, s)).expect("the source is traversable") {
        Prepared::Grid(p) => (s, p),
        _ => panic!("a grid setup"),
    }
}

/// The raster on `threads` threads (0: the default, the machine's).
fn raster_on(t: &Terrain, p: &GridSetup, s: (usize, usize), threads: usize) -> Vec<f64> {
    let until = Until {
        threads,
        ..Until::default()
    };
    cost_to_come(t, p, &[s], &until, &Budget::default())
        .expect("no budget to run out")
        .cost
}

fn raster(t: &Terrain, p: &GridSetup, s: (usize, usize)) -> Vec<f64> {
    raster_on(t, p, s, 0)
}

/// Plain Dijkstra over `reference-v1`'s moves: 8-connected, 30 deg, no corner
/// cutting, `sqrt(d^2 + dz^2) (1 + (1 - n_a . n_b))`.
fn independent(t: &Terrain, s: (usize, usize)) -> Vec<f64> {
    let g = &t.grid;
    let (rows, cols, h) = (g.rows() as i64, g.cols() as i64, g.cell_size());
    let z = g.heights();
    let n: Vec<[f64; 3]> = t.layers.normals().collect();
    let pass: Vec<bool> = (0..g.len())
        .map(|i| t.layers.slope_deg(i) <= 30.0)
        .collect();
    let ok =
        |r: i64, c: i64| r >= 0 && c >= 0 && r < rows && c < cols && pass[(r * cols + c) as usize];
    let mut dist = vec![f64::INFINITY; g.len()];
    let mut heap = BinaryHeap::new();
    let s = s.0 * g.cols() + s.1;
    dist[s] = 0.0;
    heap.push(Reverse((OrderedFloat(0.0), s)));
    while let Some(Reverse((OrderedFloat(d), i))) = heap.pop() {
        if d > dist[i] {
            continue;
        }
        let (r, c) = (i as i64 / cols, i as i64 % cols);
        for (dr, dc) in [
            (0, 1),
            (1, 0),
            (0, -1),
            (-1, 0),
            (1, 1),
            (1, -1),
            (-1, 1),
            (-1, -1),
        ] {
            let (nr, nc) = (r + dr, c + dc);
            if !ok(nr, nc) || (dr != 0 && dc != 0 && !(ok(r, nc) && ok(nr, c))) {
                continue;
            }
            let j = (nr * cols + nc) as usize;
            let step = if dr != 0 && dc != 0 {
                h * std::f64::consts::SQRT_2
            } else {
                h
            };
            let dz = z[j] - z[i];
            let dot = n[i][0] * n[j][0] + n[i][1] * n[j][1] + n[i][2] * n[j][2];
            let nd = d + (step * step + dz * dz).sqrt() * (1.0 + (1.0 - dot));
            if nd < dist[j] {
                dist[j] = nd;
                heap.push(Reverse((OrderedFloat(nd), j)));
            }
        }
    }
    dist
}

fn close(a: f64, b: f64) -> bool {
    (a.is_infinite() && b.is_infinite()) || (a - b).abs() <= 1e-9 * a.abs().max(1.0)
}

/// Every cell at 256^2 against the independent Dijkstra.
fn check_every_cell() {
    let t = fractal(256);
    let (s, p) = setup(&t);
    let (ours, want) = (raster(&t, &p, s), independent(&t, s));
    for (v, (&a, &b)) in ours.iter().zip(&want).enumerate() {
        assert!(
            close(a, b),
            "256^2 cell {v}: ours {a}, independent Dijkstra {b}"
        );
    }
}

/// The farthest reached cell of each quadrant against a one-pair A* job.
fn check_against_astar(t: &Terrain, s: (usize, usize), cost: &[f64]) {
    let cols = t.grid.cols();
    let quadrant = |v: usize| (usize::from(v / cols >= s.0), usize::from(v % cols >= s.1));
    for q in [(0, 0), (0, 1), (1, 0), (1, 1)] {
        let far = (0..cost.len())
            .filter(|&v| cost[v].is_finite() && quadrant(v) == q)
            .max_by(|&a, &b| cost[a].total_cmp(&cost[b]));
        let Some(v) = far else { continue };
        let goal = (v / cols, v % cols);
        let p = plan::prepare(t, &request(s, goal)).expect("both ends traversable");
        let one = plan::solve(t, &p, 30, &Budget::default()).expect("a path exists");
        assert!(
            close(cost[v], one.path.cost),
            "{goal:?}: raster {} vs A* job {}",
            cost[v],
            one.path.cost
        );
    }
}

fn bench(c: &mut Criterion) {
    check_every_cell();
    for n in [1024, 2048] {
        let t = fractal(n);
        let (s, p) = setup(&t);
        check_against_astar(&t, s, &raster(&t, &p, s));
        let mut g = c.benchmark_group(format!("fractal_{n}"));
        g.sample_size(10)
            .measurement_time(Duration::from_secs(if n > 1024 { 15 } else { 5 }));
        g.bench_function("rover_planner_cost_to_come", |b| {
            b.iter(|| black_box(raster(&t, &p, s)))
        });
        g.bench_function("rover_planner_cost_to_come_1_thread", |b| {
            b.iter(|| black_box(raster_on(&t, &p, s, 1)))
        });
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
