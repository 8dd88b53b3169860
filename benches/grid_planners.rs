//! Grid A* against `pathfinding::astar` on the identical problem: same terrain,
//! same `reference-v1` move costs (the closure below recomputes them from the same
//! layers), same heuristic on both sides (Euclidean, our default, and octile, the
//! tightest admissible one on an 8-connected grid), corner to corner.
//!
//! cargo bench --bench grid_planners

use criterion::{Criterion, criterion_group, criterion_main};
use ordered_float::OrderedFloat;
use rover_planner::plan::{self, Budget, PlanRequest};
use rover_planner::terrain::{Terrain, TerrainSpec};
use std::hint::black_box;
use std::time::Duration;

#[path = "../examples/support/diagonal.rs"]
mod diagonal;

fn terrain(spec: serde_json::Value) -> Terrain {
    let spec = TerrainSpec::from_value(spec).expect("a valid terrain description");
    Terrain::new(spec.build(usize::MAX).expect("the terrain builds"))
}

fn fractal(n: usize) -> Terrain {
    terrain(
        serde_json::json!({"generator": "fractal", "rows": n, "cols": n, "cell_size": 0.5, "seed": 7}),
    )
}

/// The traversable cells nearest the two corners along the diagonal.
fn endpoints(t: &Terrain) -> ((i64, i64), (i64, i64)) {
    let (s, g) = diagonal::endpoints(t, 30.0);
    ((s as i64, s as i64), (g as i64, g as i64))
}

#[derive(Clone, Copy, Debug)]
enum H {
    Euclidean,
    Octile,
}

/// Our A*, one-sided (`two_sided` false: one thread) or from both ends on two
/// threads (`planner.bidirectional`; the default on terrains of 2^18 cells and
/// more). Both give the same path on every run.
fn ours(t: &Terrain, h: H, two_sided: bool) -> f64 {
    let (s, g) = endpoints(t);
    let req = PlanRequest {
        start: Some(rover_planner::plan::Location::cell(s.0, s.1)),
        goal: Some(rover_planner::plan::Location::cell(g.0, g.1)),
        planner: rover_planner::plan::PlannerSpec {
            heuristic: match h {
                H::Euclidean => rover_planner::plan::HeuristicKind::Euclidean,
                H::Octile => rover_planner::plan::HeuristicKind::Octile,
            },
            bidirectional: Some(two_sided),
            ..Default::default()
        },
        waypoints: 30,
        ..PlanRequest::default()
    };
    let p = plan::prepare(t, &req).expect("corners are traversable");
    plan::solve(t, &p, 30, &Budget::default())
        .expect("a path exists")
        .path
        .cost
}

/// What the peer reads, worked out once per terrain outside the timing: which cells
/// pass the 30 degree limit (a flat mask, while ours tests the normals) and the
/// unit normals as plain triples (ours derives n_z from the surface records).
struct PeerInput {
    passable: Vec<bool>,
    normals: Vec<[f64; 3]>,
}

fn peer_input(t: &Terrain) -> PeerInput {
    PeerInput {
        passable: (0..t.grid.len())
            .map(|i| t.layers.slope_deg(i) <= 30.0)
            .collect(),
        normals: t.layers.normals().collect(),
    }
}

/// The same problem through `pathfinding`: 8-connected, no corner cutting, 30 deg.
fn peer(t: &Terrain, input: &PeerInput, h: H) -> f64 {
    let (passable, n) = (&input.passable, &input.normals);
    let g = &t.grid;
    let (rows, cols, s) = (g.rows() as i64, g.cols() as i64, g.cell_size());
    let z = g.heights();
    let ok = |r: i64, c: i64| {
        r >= 0 && c >= 0 && r < rows && c < cols && passable[(r * cols + c) as usize]
    };
    let (start, goal) = endpoints(t);
    let diag = s * std::f64::consts::SQRT_2;
    let (_, cost) = pathfinding::directed::astar::astar(
        &start,
        |&(r, c)| {
            let i = (r * cols + c) as usize;
            let mut out = Vec::with_capacity(8);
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
                let d = if dr != 0 && dc != 0 { diag } else { s };
                let dz = z[j] - z[i];
                let dot = n[i][0] * n[j][0] + n[i][1] * n[j][1] + n[i][2] * n[j][2];
                out.push((
                    (nr, nc),
                    OrderedFloat((d * d + dz * dz).sqrt() * (1.0 + (1.0 - dot))),
                ));
            }
            out
        },
        |&(r, c)| {
            let (dr, dc) = ((goal.0 - r).abs() as f64, (goal.1 - c).abs() as f64);
            OrderedFloat(match h {
                H::Euclidean => s * (dr * dr + dc * dc).sqrt(),
                H::Octile => s * (dr.max(dc) + (std::f64::consts::SQRT_2 - 1.0) * dr.min(dc)),
            })
        },
        |&p| p == goal,
    )
    .expect("a path exists");
    cost.0
}

fn bench(c: &mut Criterion) {
    let cases = [
        (
            "thesis_100",
            terrain(serde_json::json!({"generator": "thesis"})),
        ),
        ("fractal_1024", fractal(1024)),
        ("fractal_2048", fractal(2048)),
    ];
    for (name, t) in &cases {
        let mask = peer_input(t);
        // Same problem, same answer: checked here so the comparison is honest.
        for h in [H::Euclidean, H::Octile] {
            let (a, b, two) = (ours(t, h, false), peer(t, &mask, h), ours(t, h, true));
            assert!(
                (a - b).abs() <= 1e-9 * a && (a - two).abs() <= 1e-9 * a,
                "{name} {h:?}: ours {a}, two-sided {two} vs pathfinding {b}"
            );
        }
        let mut g = c.benchmark_group(*name);
        g.sample_size(10)
            .measurement_time(Duration::from_secs(if t.grid.len() > 1 << 21 {
                12
            } else {
                4
            }));
        for (h, label) in [(H::Euclidean, "euclidean"), (H::Octile, "octile")] {
            g.bench_function(format!("rover_planner_astar_{label}"), |bch| {
                bch.iter(|| black_box(ours(t, h, false)))
            });
            g.bench_function(format!("rover_planner_bidirectional_{label}"), |bch| {
                bch.iter(|| black_box(ours(t, h, true)))
            });
            g.bench_function(format!("pathfinding_astar_{label}"), |bch| {
                bch.iter(|| black_box(peer(t, &mask, h)))
            });
        }
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
