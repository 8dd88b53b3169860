//! Criterion timings of the sampling planners on the thesis preset (100 x 100 cells,
//! start (0,0), goal (99,99), 30 deg), with grid A* on the same problem as the
//! reference. Run: `cargo bench --bench sampling`. Path quality against a time budget
//! (the OMPL comparison of issue 5) is `benches/sampling_quality.rs`.

#[path = "../tests/sampling_support/mod.rs"]
mod support;

use criterion::{Criterion, criterion_group, criterion_main};
use rover_planner::plan::Algorithm;
use rover_planner::plan::sampling::validity::{Field, Limits};
use std::hint::black_box;
use support::{plan_req, request, thesis_terrain};

fn planners(c: &mut Criterion) {
    let t = thesis_terrain();
    let mut g = c.benchmark_group("thesis-preset");
    g.sample_size(10);
    for (name, alg, iterations) in [
        ("astar", Algorithm::Astar, None),
        ("rrt (thesis defaults)", Algorithm::Rrt, None),
        ("theta-rrt", Algorithm::ThetaRrt, None),
        ("rrt-star 10k", Algorithm::RrtStar, Some(10_000)),
        (
            "informed-rrt-star 10k",
            Algorithm::InformedRrtStar,
            Some(10_000),
        ),
        ("rrt-star 50k", Algorithm::RrtStar, Some(50_000)),
    ] {
        let mut r = request(alg, (99, 99));
        r.planner.max_iterations = iterations;
        let out = plan_req(&t, &r).unwrap();
        eprintln!(
            "{name}: cost {:.3} length {:.3} m{}",
            out.path.cost,
            out.path.length_m,
            out.sampling
                .as_ref()
                .map(|s| format!(
                    ", raw {:.3}, {} iterations, tree {}",
                    s.raw_cost, s.iterations, s.tree_size
                ))
                .unwrap_or_default()
        );
        g.bench_function(name, |b| b.iter(|| black_box(plan_req(&t, &r).unwrap())));
    }
    g.finish();
}

fn edges(c: &mut Criterion) {
    let t = thesis_terrain();
    let f = Field::new(
        &t,
        Limits {
            max_slope_deg: 30.0,
            normal_weight: 1.0,
            height_step: Some((1.0, 1.5)),
            max_step_m: None,
        },
    );
    // A valid 1 m edge (the thesis's step) near the start.
    let (a, b) = ([0.3, 0.2], [1.1, 0.8]);
    assert!(f.segment(a, b).is_ok());
    c.bench_function("edge trace 1 m", |bn| {
        bn.iter(|| black_box(f.segment(black_box(a), black_box(b))))
    });
}

criterion_group!(benches, planners, edges);
criterion_main!(benches);
