//! Times one corner-to-corner plan on a generated terrain and reports the planner's
//! peak memory per cell (VmHWM growth from after the terrain is built).
//!
//! cargo run --release --example plan_timing -- '{"generator":"fractal","rows":4096,"cols":4096,"cell_size":0.5,"seed":7}' [astar|dijkstra] [euclidean|octile] [bidirectional|one-sided]
//!
//! `RUNS=n` (default 3) repeats the plan and reports the fastest; the process's
//! transparent-huge-page use is printed to stderr.

use rover_planner::plan::{self, Algorithm, Budget, HeuristicKind, PlanRequest, PlannerSpec};
use rover_planner::terrain::{Terrain, TerrainSpec};
use std::time::Instant;

#[path = "support/diagonal.rs"]
mod diagonal;

fn peak_rss_kib() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1).and_then(|v| v.parse().ok()))
        })
        .unwrap_or(0)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let spec = args.get(1).expect("terrain JSON");
    let algorithm = match args.get(2).map(String::as_str) {
        Some("dijkstra") => Algorithm::Dijkstra,
        _ => Algorithm::Astar,
    };
    let heuristic = match args.get(3).map(String::as_str) {
        Some("octile") => HeuristicKind::Octile,
        _ => HeuristicKind::Euclidean,
    };
    // A fourth argument `bidirectional` searches from both ends on two threads,
    // `one-sided` from the start only; without one, as the service would.
    let bidirectional = match args.get(4).map(String::as_str) {
        Some("bidirectional") => Some(true),
        Some("one-sided") => Some(false),
        _ => None,
    };
    let t0 = Instant::now();
    let spec = TerrainSpec::from_value(serde_json::from_str(spec).unwrap()).unwrap();
    let grid = spec.build(usize::MAX).unwrap();
    let terrain = Terrain::new(grid);
    let cells = terrain.grid.len();
    let build_s = t0.elapsed().as_secs_f64();
    let rss_terrain = peak_rss_kib();
    let (s, g) = diagonal::endpoints(&terrain, 30.0);
    let (s, g) = (s as i64, g as i64);
    let req = PlanRequest {
        start: Some(plan::Location::cell(s, s)),
        goal: Some(plan::Location::cell(g, g)),
        planner: PlannerSpec {
            algorithm,
            heuristic,
            bidirectional,
            ..PlannerSpec::default()
        },
        waypoints: 30,
        ..PlanRequest::default()
    };
    let prepared = plan::prepare(&terrain, &req).unwrap();
    let mut plan_s = f64::INFINITY;
    let mut out = None;
    let runs: usize = std::env::var("RUNS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(3);
    for _ in 0..runs {
        let t1 = Instant::now();
        out = Some(plan::solve(&terrain, &prepared, 30, &Budget::default()).unwrap());
        plan_s = plan_s.min(t1.elapsed().as_secs_f64());
        let t2 = Instant::now();
        let g = plan::grid::plan(
            &terrain,
            prepared.as_grid().expect("a grid algorithm"),
            &Budget::default(),
        )
        .unwrap();
        eprintln!(
            "grid search alone {:.4} s ({} cells)",
            t2.elapsed().as_secs_f64(),
            g.cells.len()
        );
    }
    let out = out.unwrap();
    if let Ok(s) = std::fs::read_to_string("/proc/self/smaps_rollup") {
        for l in s.lines().filter(|l| l.starts_with("AnonHugePages")) {
            eprintln!("{l}");
        }
    }
    let rss_peak = peak_rss_kib();
    println!(
        "cells {cells} terrain_build_s {build_s:.3} plan_s {plan_s:.6} expanded {} cost {:.6} planner_peak_bytes_per_cell {:.1} total_peak_bytes_per_cell {:.1}",
        out.stats.expanded,
        out.path.cost,
        (rss_peak.saturating_sub(rss_terrain)) as f64 * 1024.0 / cells as f64,
        rss_peak as f64 * 1024.0 / cells as f64
    );
}
