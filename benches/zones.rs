//! What a clearance overlay costs on a 2048 x 2048 terrain: the exact distance
//! transform alone, and a whole overlay once its mask is cached (every job after
//! the first on the same terrain and limits). `cargo bench --bench zones`.

use criterion::{Criterion, criterion_group, criterion_main};
use rover_planner::plan::cost::{CellVerdict, cell_verdict};
use rover_planner::plan::zones::{self, UserLayers, raster};
use rover_planner::plan::{Constraints, PlanRequest};
use rover_planner::terrain::{Grid, Terrain};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let n = 2048;
    let grid = Grid::from_fn(n, n, 1.0, [0.0, 0.0], |x, y| {
        30.0 * (x / 37.0).sin() * (y / 23.0).cos()
    })
    .expect("a finite grid");
    let t = Terrain::new(grid);
    let source: Vec<bool> = (0..t.grid.len())
        .map(|i| cell_verdict(&t, 30.0, i) != CellVerdict::Ok)
        .collect();
    let req = PlanRequest {
        constraints: Constraints {
            clearance_m: Some(3.0),
            ..Constraints::default()
        },
        ..PlanRequest::default()
    };
    let mut g = c.benchmark_group("clearance_2048");
    g.sample_size(10);
    g.bench_function("distance_transform", |b| {
        b.iter(|| raster::squared_distance(black_box(&source), n, n))
    });
    g.bench_function("overlay_cached_mask", |b| {
        b.iter(|| zones::build(&t, black_box(&req), UserLayers::none()).expect("valid"))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
