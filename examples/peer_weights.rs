//! Writes a generated terrain as the per-cell weights a cell-weight grid planner
//! (pyastar2d, tcod, scikit-image's MCP) takes, so `benches/peers/pyastar2d_peer.py` can
//! time such a peer on the problem `plan_timing` times.
//!
//! cargo run --release --example peer_weights -- '{"generator":"fractal","rows":2048,"cols":2048,"cell_size":0.5,"seed":7}' /tmp/w.f32
//!
//! The weight of entering a cell is `1 + k * (1 - n_z)` (k = 1, the default normal
//! weight: the normal penalty against level ground, with the cell's own normal in
//! place of the pair's), infinite where the cell is not traversable at 30 degrees.
//! That is the approximate model such peers offer: a cost per cell, not per move.
//! Raw little-endian f32, row-major; the first line of standard output gives rows,
//! cols and the start and goal cells (the traversable cells nearest the two
//! corners along the diagonal, as `plan_timing` and `benches/grid_planners.rs` pick).

use rover_planner::terrain::layers::slope_deg_of;
use rover_planner::terrain::{Terrain, TerrainSpec};
use std::io::Write;

#[path = "support/diagonal.rs"]
mod diagonal;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let spec = args.get(1).expect("terrain JSON");
    let out = args.get(2).expect("output file");
    let spec = TerrainSpec::from_value(serde_json::from_str(spec).unwrap()).unwrap();
    let terrain = Terrain::new(spec.build(usize::MAX).unwrap());
    let weights: Vec<u8> = terrain
        .layers
        .normals()
        .flat_map(|n| {
            let w = if slope_deg_of(n[2]) <= 30.0 {
                1.0 + (1.0 - n[2])
            } else {
                f64::INFINITY
            };
            (w as f32).to_le_bytes()
        })
        .collect();
    std::fs::File::create(out)
        .and_then(|mut f| f.write_all(&weights))
        .expect("write weights");
    let g = &terrain.grid;
    let (s, e) = diagonal::endpoints(&terrain, 30.0);
    println!("{} {} {s} {s} {e} {e}", g.rows(), g.cols());
}
