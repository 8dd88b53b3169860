//! The grid bench's problems with what a refactor must not change: expansions, cost
//! (to the last bit) and a digest of the path, for each heuristic, one- and
//! two-sided. Run it on two builds and diff the outputs.
//!
//! cargo run --release --example grid_counts

use rover_planner::plan::{self, Budget, HeuristicKind, Location, PlanRequest, PlannerSpec};
use rover_planner::terrain::{Terrain, TerrainSpec};
use std::hash::{Hash, Hasher};

#[path = "support/diagonal.rs"]
mod diagonal;

fn terrain(spec: serde_json::Value) -> Terrain {
    let spec = TerrainSpec::from_value(spec).expect("a valid terrain description");
    Terrain::new(spec.build(usize::MAX).expect("the terrain builds"))
}

fn main() {
    let fractal = |n: usize| serde_json::json!({"generator": "fractal", "rows": n, "cols": n, "cell_size": 0.5, "seed": 7});
    let cases = [
        ("thesis_100", serde_json::json!({"generator": "thesis"})),
        ("fractal_1024", fractal(1024)),
        ("fractal_2048", fractal(2048)),
    ];
    for (name, spec) in cases {
        let t = terrain(spec);
        let (s, g) = diagonal::endpoints(&t, 30.0);
        for (hname, h) in [
            ("euclidean", HeuristicKind::Euclidean),
            ("octile", HeuristicKind::Octile),
        ] {
            for two_sided in [false, true] {
                let req = PlanRequest {
                    start: Some(Location::cell(s as i64, s as i64)),
                    goal: Some(Location::cell(g as i64, g as i64)),
                    planner: PlannerSpec {
                        heuristic: h,
                        bidirectional: Some(two_sided),
                        ..Default::default()
                    },
                    waypoints: 30,
                    ..PlanRequest::default()
                };
                let p = plan::prepare(&t, &req).expect("corners are traversable");
                let out = plan::solve(&t, &p, 30, &Budget::default()).expect("a path");
                let mut d = std::collections::hash_map::DefaultHasher::new();
                out.path.grid_cells().hash(&mut d);
                println!(
                    "{name} {hname} two_sided={two_sided} expanded {} cost {:?} cells {} path_digest {:016x}",
                    out.stats.expanded,
                    out.path.cost,
                    out.path.grid_cells().len(),
                    d.finish()
                );
            }
        }
    }
}
