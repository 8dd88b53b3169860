//! Sweeps RRT*'s step, rewiring and extension at a fixed time budget, the height
//! window held at the default 1 m (as with a derived step): how the default step
//! rule of `plan::sampling::derived_step` was chosen.
//!
//! cargo run --release --example sampling_step -- TERRAIN_JSON START_ROW,COL GOAL_ROW,COL BUDGET_MS SEEDS STEP[,STEP...] [radius] [whole]
//!
//! Prints one line per step: median, min and max 2-D length over seeds 1..SEEDS and
//! the median iteration count.

use rover_planner::plan::{self, Algorithm, Budget, Extension, PlanRequest, PlannerSpec, Rewiring};
use rover_planner::terrain::{Terrain, TerrainSpec};
use std::time::{Duration, Instant};

fn cell(s: &str) -> plan::Location {
    let v: Vec<i64> = s.split(',').map(|x| x.parse().unwrap()).collect();
    plan::Location::cell(v[0], v[1])
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let spec = TerrainSpec::from_value(serde_json::from_str(&a[1]).unwrap()).unwrap();
    let terrain = Terrain::new(spec.build(usize::MAX).unwrap());
    let budget_ms: u64 = a[4].parse().unwrap();
    let seeds: u64 = a[5].parse().unwrap();
    let rest: Vec<&str> = a[7..].iter().map(String::as_str).collect();
    let g = &terrain.grid;
    println!(
        "derived step here: {:.3} m",
        plan::sampling::derived_step(g.rows(), g.cols(), g.cell_size())
    );
    for step in a[6].split(',') {
        let step: f64 = step.parse().unwrap();
        let (mut lens, mut its, mut failed) = (Vec::new(), Vec::new(), 0);
        for seed in 1..=seeds {
            let req = PlanRequest {
                start: Some(cell(&a[2])),
                goal: Some(cell(&a[3])),
                planner: PlannerSpec {
                    algorithm: Algorithm::RrtStar,
                    seed: Some(seed),
                    time_limit_ms: Some(budget_ms),
                    ..PlannerSpec::default()
                },
                constraints: Default::default(),
                cost: Default::default(),
                waypoints: 30,
                via: Vec::new(),
                cost_parameters: Default::default(),
            };
            let mut prepared = plan::prepare(&terrain, &req).unwrap();
            if let plan::Prepared::Sampling(s) = &mut prepared {
                s.params.step = step;
                s.params.goal_tolerance = step;
                if rest.contains(&"radius") {
                    s.params.rewiring = Rewiring::Radius;
                }
                if rest.contains(&"whole") {
                    s.params.extension = Extension::Whole;
                }
            }
            let budget = Budget {
                deadline: Some(Instant::now() + Duration::from_millis(budget_ms)),
                ..Budget::default()
            };
            match plan::solve(&terrain, &prepared, 30, &budget) {
                Ok(out) => {
                    lens.push(out.path.length_m);
                    its.push(out.sampling.as_ref().unwrap().iterations as f64);
                }
                Err(_) => failed += 1,
            }
        }
        let (lo, hi) = lens
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(l, h), &x| (l.min(x), h.max(x)));
        println!(
            "step {step:>6.2} m {rest:?}: median {:.2} m, min {lo:.2}, max {hi:.2}, failed {failed}, median iterations {:.0}",
            median(lens),
            median(its)
        );
    }
}
