//! Times the load test's thesis scenario mix inside one process: per scenario, the
//! plan (search and path products) and its result's JSON, with no HTTP or store.
//!
//! cargo run --release --example mix_timing [runs]   (VERBOSE=1: one line per job)

#[path = "../loadtest/scenario.rs"]
mod scenario;

use rover_planner::jobs::JobRequest;
use rover_planner::plan::{self, Budget};
use rover_planner::terrain::Terrain;
use scenario::{MIX_LEN, scenario};
use std::time::Instant;

fn main() {
    let runs: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(200);
    let mut total = (0.0, 0.0, 0usize, 0u64);
    let mut terrain: Option<Terrain> = None;
    for i in 0..MIX_LEN {
        let body = scenario(i);
        let req = JobRequest::from_json(&serde_json::to_vec(&body).unwrap())
            .ok()
            .unwrap();
        let t = terrain.get_or_insert_with(|| Terrain::new(req.terrain.build(usize::MAX).unwrap()));
        let preq = req.plan_request();
        let prepared = plan::prepare(t, &preq).unwrap();
        let (mut best_plan, mut best_json, mut bytes, mut exp) =
            (f64::INFINITY, f64::INFINITY, 0, 0);
        for _ in 0..runs {
            let t0 = Instant::now();
            let out = plan::solve(t, &prepared, req.waypoints, &Budget::default()).unwrap();
            let t1 = Instant::now();
            let json = serde_json::to_string(&out).unwrap();
            let t2 = Instant::now();
            best_plan = best_plan.min((t1 - t0).as_secs_f64());
            best_json = best_json.min((t2 - t1).as_secs_f64());
            bytes = json.len();
            exp = out.stats.expanded;
        }
        total.0 += best_plan;
        total.1 += best_json;
        total.2 += bytes;
        total.3 += exp;
        if std::env::var_os("VERBOSE").is_some() {
            println!(
                "{i:2} plan {:.1} us json {:.1} us {bytes} B expanded {exp}",
                best_plan * 1e6,
                best_json * 1e6
            );
        }
    }
    println!(
        "mean over the {MIX_LEN} jobs of the mix: plan {:.1} us, json {:.1} us, {} B, {} expanded",
        total.0 / MIX_LEN as f64 * 1e6,
        total.1 / MIX_LEN as f64 * 1e6,
        total.2 / MIX_LEN as usize,
        total.3 / MIX_LEN
    );
}
