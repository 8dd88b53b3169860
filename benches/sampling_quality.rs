//! Path quality under a time budget, the comparison issue 5 asks for: a 1024 x 1024
//! fractal-like terrain (cell 0.5 m, 30 deg, corner to corner), grid A*'s optimum on
//! it, then Informed RRT* (and RRT*) with 1 s and 5 s over 10 seeds: median cost and
//! horizontal length. Run: `cargo bench --bench sampling_quality`.
//!
//! Settings (environment): `SQ_SIZE` (1024), `SQ_SEEDS` (10), `SQ_BUDGETS_MS`
//! ("1000,5000"), `SQ_ALGORITHMS` ("informed-rrt-star,rrt-star"), `SQ_STEP_M` (20),
//! `SQ_ITERATIONS` (e.g. "15000,35000": iteration budgets instead of time budgets,
//! reproducible on any machine), `SQ_EXPORT` (a path: writes the terrain and its cell validity for
//! `benches/ompl_rrtstar.py`, which runs OMPL's RRT* on the same validity map).
//!
//! The thesis's height-step limit is measured over one step, so with a 20 m step it
//! would become a grade limit (1.5 m per 20 m); it is lifted here, as A* has none.

#[path = "../tests/sampling_support/mod.rs"]
mod support;

use rover_planner::plan::Algorithm;
use rover_planner::plan::cost::{CellVerdict, cell_verdict};
use std::io::Write;
use std::time::Instant;

fn env<T: std::str::FromStr>(k: &str, d: T) -> T {
    std::env::var(k)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(d)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn main() {
    // `cargo bench` passes `--bench`; nothing else to parse.
    let n: usize = env("SQ_SIZE", 1024);
    let seeds: u64 = env("SQ_SEEDS", 10);
    let step: f64 = env("SQ_STEP_M", 20.0);
    let by_iterations = std::env::var("SQ_ITERATIONS").is_ok();
    let budgets: Vec<u64> = if by_iterations {
        env("SQ_ITERATIONS", String::new())
    } else {
        env("SQ_BUDGETS_MS", "1000,5000".to_string())
    }
    .split(',')
    .filter_map(|s| s.trim().parse().ok())
    .collect();
    let algs: Vec<Algorithm> = env("SQ_ALGORITHMS", "informed-rrt-star,rrt-star".to_string())
        .split(',')
        .filter_map(|s| serde_json::from_value(serde_json::Value::String(s.trim().into())).ok())
        .collect();
    let t0 = Instant::now();
    // Same relative roughness as the 100-cell test terrain: amplitude scales with size.
    let t = support::rough_terrain(n, 0.5, 2, 2.0 * n as f64 / 100.0);
    let steep = (0..t.grid.len())
        .filter(|&i| cell_verdict(&t, 30.0, i) != CellVerdict::Ok)
        .count();
    println!(
        "terrain: {n} x {n} cells of 0.5 m, {:.1} % not traversable at 30 deg, built in {:.2} s",
        100.0 * steep as f64 / t.grid.len() as f64,
        t0.elapsed().as_secs_f64()
    );
    if let Ok(path) = std::env::var("SQ_EXPORT") {
        let mut f = std::fs::File::create(&path).unwrap();
        writeln!(f, "{n} {n} 0.5").unwrap();
        let ok: String = (0..t.grid.len())
            .map(|i| {
                if cell_verdict(&t, 30.0, i) == CellVerdict::Ok {
                    '1'
                } else {
                    '0'
                }
            })
            .collect();
        for row in ok.as_bytes().chunks(n) {
            writeln!(f, "{}", std::str::from_utf8(row).unwrap()).unwrap();
        }
        println!("validity map written to {path}");
    }
    let goal = ((n - 1) as i64, (n - 1) as i64);
    let t1 = Instant::now();
    let astar = support::plan_req(&t, &support::request(Algorithm::Astar, goal)).unwrap();
    println!(
        "grid A* (8-connected, optimal on reference-v1): cost {:.2}, length {:.2} m, {:.2} s",
        astar.path.cost,
        astar.path.length_m,
        t1.elapsed().as_secs_f64()
    );
    for alg in algs {
        for &ms in &budgets {
            let (mut costs, mut lengths, mut iters, mut fails) = (vec![], vec![], vec![], 0);
            for seed in 0..seeds {
                let mut r = support::request(alg, goal);
                r.planner.seed = Some(seed);
                r.planner.step_size_m = Some(step);
                r.planner.max_height_step_m = Some(1e6);
                let budget = if by_iterations {
                    r.planner.max_iterations = Some(ms);
                    rover_planner::plan::Budget::default()
                } else {
                    r.planner.time_limit_ms = Some(ms);
                    rover_planner::plan::Budget {
                        deadline: Some(Instant::now() + std::time::Duration::from_millis(ms)),
                        ..Default::default()
                    }
                };
                let prepared = rover_planner::plan::prepare(&t, &r).unwrap();
                match rover_planner::plan::solve(&t, &prepared, 30, &budget) {
                    Ok(o) => {
                        costs.push(o.path.cost);
                        lengths.push(o.path.length_m);
                        iters.push(o.sampling.unwrap().iterations as f64);
                    }
                    Err(_) => fails += 1,
                }
            }
            if costs.is_empty() {
                println!("{alg:?} budget {ms}: no path in {seeds} seeds");
                continue;
            }
            let unit = if by_iterations { "iterations" } else { "ms" };
            println!(
                "{:?} {} {unit}, {} seeds: median cost {:.2} ({:+.2} % vs A*), median length {:.2} m ({:+.2} % vs A*), median iterations {:.0}, failures {}",
                alg,
                ms,
                seeds,
                median(costs.clone()),
                100.0 * (median(costs) / astar.path.cost - 1.0),
                median(lengths.clone()),
                100.0 * (median(lengths) / astar.path.length_m - 1.0),
                median(iters),
                fails
            );
        }
    }
}
