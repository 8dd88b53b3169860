//! Rover simulation cost: the thesis scenario's A* path driven end to end, and the
//! per-wheel kinematics alone. `cargo bench --bench rover`.

use criterion::{Criterion, criterion_group, criterion_main};
use rover_planner::plan::{self, Budget, PlanRequest};
use rover_planner::rover::{RoverPreset, SimulationSettings, kinematics, simulate};
use rover_planner::terrain::generate::{Shape, ThesisParams};
use rover_planner::terrain::{GeneratorSpec, Terrain};
use std::hint::black_box;

fn thesis() -> (Terrain, Vec<[f64; 3]>) {
    let grid = GeneratorSpec::of(Shape::Thesis(ThesisParams::default()))
        .generate(1 << 20)
        .expect("the thesis preset generates");
    let terrain = Terrain::new(grid);
    let req = PlanRequest {
        waypoints: 30,
        ..PlanRequest::default()
    };
    let prepared = plan::prepare(&terrain, &req).expect("the thesis prepared is valid");
    let out = plan::solve(&terrain, &prepared, 30, &Budget::default()).expect("a path exists");
    (terrain, out.path.points)
}

fn bench(c: &mut Criterion) {
    let (terrain, path) = thesis();
    let mut g = c.benchmark_group("simulate_thesis_path");
    g.sample_size(20);
    for preset in ["thesis-six-wheel", "perseverance"] {
        for algorithm in ["pure-pursuit", "stanley"] {
            let s = SimulationSettings::from_value(serde_json::json!({
                "rover": {"preset": preset},
                "controller": {"algorithm": algorithm}
            }))
            .expect("valid settings");
            g.bench_function(format!("{preset}/{algorithm}"), |b| {
                b.iter(|| simulate(&terrain, black_box(&path), &s).expect("runs"))
            });
        }
    }
    g.finish();
    let p = RoverPreset::OpenSourceRover.params();
    c.bench_function("kinematics_drive", |b| {
        b.iter(|| kinematics::drive(&p, black_box(0.2), black_box(0.7)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
