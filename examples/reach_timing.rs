//! Times a full-raster cost-distance search (`plan::grid::reach::cost_to_come`,
//! `reference-v1`, default constraints, no bound, no targets) from the traversable
//! cell nearest the centre of a generated terrain, and optionally writes the same
//! problem for the Python peers (`benches/peers/cost_distance_peers.py`).
//!
//! cargo run --release --example reach_timing -- '{"generator":"fractal","rows":2048,"cols":2048,"cell_size":0.5,"seed":7}' [OUT_DIR]
//!
//! `RUNS=n` (default 5) repeats the search and reports the fastest (wall clock,
//! and apart the least process CPU time, which a loaded machine moves less).
//! `THREADS=n` sets the search's threads (`Until::threads`; default 0, the
//! machine's). With OUT_DIR it
//! writes there, raw little-endian f64, row-major (row 0 = south):
//! - `meta.json`: rows, cols, cell_size, the source cell, the move order;
//! - `cell_costs.f64`: per cell, the cost surface MCP takes, `cell_size * (1 + k (1 -
//!   n_z))` (k = 1, the default normal weight: the normal penalty against level
//!   ground, with the cell's own normal in place of the pair's, as
//!   `examples/peer_weights.rs` writes it), infinite where the cell is not
//!   traversable at 30 degrees;
//! - `edges.f64`: 8 blocks of rows * cols, block m the exact `reference-v1` cost of
//!   move m (`MOVES` below) out of each cell, `sqrt(d^2 + dz^2) (1 + k (1 - n_a .
//!   n_b))`, recomputed here from the layers independently of the planner (as
//!   `benches/grid_planners.rs`'s peer does), infinite where the move is not
//!   allowed (either end too steep, off the map, or a diagonal cutting a blocked
//!   corner);
//! - `ours.f64`: our cost raster (infinite where unreached), for the peers to
//!   compare against.

use rover_planner::plan::grid::reach::{Until, cost_to_come};
use rover_planner::plan::prepare::Prepared;
use rover_planner::plan::{self, Budget, Location, PlanRequest};
use rover_planner::terrain::{Terrain, TerrainSpec};
use std::io::Write;
use std::time::Instant;

#[path = "support/centre.rs"]
mod centre;

/// The eight moves (dr, dc), straight first, in the planner's order.
const MOVES: [(i64, i64); 8] = [
    (0, 1),
    (1, 0),
    (0, -1),
    (-1, 0),
    (1, 1),
    (1, -1),
    (-1, 1),
    (-1, -1),
];

/// CPU time of the whole process, seconds (all threads): on a shared machine it
/// moves less with the load than the wall clock does. NaN off Linux.
#[cfg(target_os = "linux")]
fn cpu_s() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: a valid clock id and a pointer to a live timespec.
    unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

#[cfg(not(target_os = "linux"))]
fn cpu_s() -> f64 {
    f64::NAN
}

fn write_f64(path: &std::path::Path, values: impl Iterator<Item = f64>) {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).expect("create"));
    for v in values {
        f.write_all(&v.to_le_bytes()).expect("write");
    }
    f.flush().expect("flush");
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let spec = args.get(1).expect("terrain JSON");
    let spec = TerrainSpec::from_value(serde_json::from_str(spec).unwrap()).unwrap();
    let terrain = Terrain::new(spec.build(usize::MAX).unwrap());
    let g = &terrain.grid;
    let (rows, cols, s) = (g.rows(), g.cols(), g.cell_size());
    let src = centre::source(&terrain, 30.0);
    let cell = Location::cell(src.0 as i64, src.1 as i64);
    let req = PlanRequest {
        start: Some(cell.clone()),
        goal: Some(cell),
        waypoints: 30,
        ..PlanRequest::default()
    };
    let Prepared::Grid(setup) = plan::prepare(&terrain, &req).unwrap() else {
        panic!("a grid setup")
    };
    let runs: usize = std::env::var("RUNS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(5);
    let threads: usize = std::env::var("THREADS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0);
    let until = Until {
        threads,
        ..Until::default()
    };
    let (mut best, mut best_cpu, mut out) = (f64::INFINITY, f64::INFINITY, None);
    for _ in 0..runs.max(1) {
        let (t0, c0) = (Instant::now(), cpu_s());
        let r = cost_to_come(&terrain, &setup, &[src], &until, &Budget::default())
            .expect("no budget to run out");
        best = best.min(t0.elapsed().as_secs_f64());
        best_cpu = best_cpu.min(cpu_s() - c0);
        out = Some(r);
    }
    let r = out.expect("one run");
    let reached = r.cost.iter().filter(|c| c.is_finite()).count();
    println!(
        "reach_s {best:.6} cpu_s {best_cpu:.6} threads {threads} rows {rows} cols {cols} source {} {} expanded {} reached {reached}",
        src.0, src.1, r.expanded
    );
    let Some(dir) = args.get(2) else { return };
    let dir = std::path::Path::new(dir);
    std::fs::create_dir_all(dir).expect("output directory");
    let n = rows * cols;
    let normals: Vec<[f64; 3]> = terrain.layers.normals().collect();
    let passable: Vec<bool> = (0..n)
        .map(|i| terrain.layers.slope_deg(i) <= 30.0)
        .collect();
    let z = g.heights();
    let k = 1.0;
    write_f64(
        &dir.join("cell_costs.f64"),
        (0..n).map(|i| {
            if passable[i] {
                s * (1.0 + k * (1.0 - normals[i][2]))
            } else {
                f64::INFINITY
            }
        }),
    );
    let ok = |r: i64, c: i64| {
        r >= 0
            && c >= 0
            && r < rows as i64
            && c < cols as i64
            && passable[r as usize * cols + c as usize]
    };
    let diag = s * std::f64::consts::SQRT_2;
    let edge = |m: usize, i: usize| {
        let (r, c) = ((i / cols) as i64, (i % cols) as i64);
        let (dr, dc) = MOVES[m];
        let (nr, nc) = (r + dr, c + dc);
        if !ok(r, c) || !ok(nr, nc) || (m >= 4 && !(ok(r, nc) && ok(nr, c))) {
            return f64::INFINITY;
        }
        let j = nr as usize * cols + nc as usize;
        let d = if m >= 4 { diag } else { s };
        let dz = z[j] - z[i];
        let (a, b) = (normals[i], normals[j]);
        let dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        (d * d + dz * dz).sqrt() * (1.0 + k * (1.0 - dot))
    };
    write_f64(
        &dir.join("edges.f64"),
        (0..8).flat_map(|m| (0..n).map(move |i| edge(m, i))),
    );
    write_f64(&dir.join("ours.f64"), r.cost.iter().copied());
    let meta = serde_json::json!({
        "rows": rows, "cols": cols, "cell_size": s, "source": [src.0, src.1],
        "moves": MOVES, "ours_s": best,
    });
    std::fs::write(dir.join("meta.json"), meta.to_string()).expect("write meta");
}
