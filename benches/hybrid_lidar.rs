//! Hybrid-A* against grid A* on the real 1 m LiDAR DEM (`../shared/data/real/
//! lidar_dem.tif`, 400 x 400), cell (10, 20) to (390, 370), all defaults, at
//! `max_slope_deg` 30 and 25. At 25 this was the cliff of issue 26 (1.18 M SE(2)
//! expansions, ~10 s, where grid A* took 4-7 ms); the goal is at most 20x grid A*'s
//! time on the same problem. Hybrid plans are cold (the 2-D heuristic cache emptied
//! first). `cargo bench --bench hybrid_lidar`; it prints the expansions and the
//! ratio of the medians of one timed pass.

use criterion::{Criterion, criterion_group, criterion_main};
use rover_planner::plan::hybrid::clear_heuristic_cache;
use rover_planner::plan::{
    Algorithm, Budget, Constraints, Location, PlanRequest, PlannerSpec, prepare, solve,
};
use rover_planner::terrain::Terrain;
use rover_planner::terrain::io::{ImportOptions, geotiff};
use std::hint::black_box;
use std::time::{Duration, Instant};

fn request(algorithm: Algorithm, max_slope_deg: f64) -> PlanRequest {
    PlanRequest {
        start: Some(Location::cell(10, 20)),
        goal: Some(Location::cell(390, 370)),
        planner: PlannerSpec {
            algorithm,
            ..PlannerSpec::default()
        },
        constraints: Constraints {
            max_slope_deg,
            ..Constraints::default()
        },
        waypoints: 30,
        ..PlanRequest::default()
    }
}

/// One whole plan (prepare + solve); its expansions.
fn run(t: &Terrain, req: &PlanRequest) -> u64 {
    if req.planner.algorithm == Algorithm::HybridAstar {
        clear_heuristic_cache();
    }
    let p = prepare(t, req).expect("valid request");
    let out = solve(t, &p, req.waypoints, &Budget::default()).expect("a path");
    out.stats.expanded
}

fn median(t: &Terrain, req: &PlanRequest, n: usize) -> Duration {
    let mut v: Vec<Duration> = (0..n)
        .map(|_| {
            let w = Instant::now();
            black_box(run(t, req));
            w.elapsed()
        })
        .collect();
    v.sort();
    v[n / 2]
}

fn bench(c: &mut Criterion) {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/data/real/lidar_dem.tif"
    );
    let bytes = std::fs::read(path).expect("the LiDAR DEM beside the repository");
    let grid = geotiff::read(&bytes, &ImportOptions::default(), 1 << 20).expect("imports");
    let t = Terrain::new(grid);
    let mut g = c.benchmark_group("lidar_400x400");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    for slope in [30.0, 25.0] {
        for (name, alg) in [
            ("hybrid_astar", Algorithm::HybridAstar),
            ("grid_astar", Algorithm::Astar),
        ] {
            let req = request(alg, slope);
            g.bench_function(format!("{name}/{slope}deg"), |b| b.iter(|| run(&t, &req)));
        }
    }
    g.finish();
    for slope in [30.0, 25.0] {
        let (h, a) = (
            request(Algorithm::HybridAstar, slope),
            request(Algorithm::Astar, slope),
        );
        let (th, ta) = (median(&t, &h, 7), median(&t, &a, 7));
        eprintln!(
            "{slope} deg: hybrid {} expansions {:.1} ms, grid {} expansions {:.2} ms: {:.1}x",
            run(&t, &h),
            th.as_secs_f64() * 1e3,
            run(&t, &a),
            ta.as_secs_f64() * 1e3,
            th.as_secs_f64() / ta.as_secs_f64()
        );
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
