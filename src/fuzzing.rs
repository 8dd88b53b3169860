//! Every fuzz target's entry point, for `fuzz/` (cargo-fuzz, nightly) and for the
//! stable smoke test (`tests/terrain_fuzz_smoke.rs`), so both drive the code the
//! same way: the terrain parsers and the CRS parser (`terrain::fuzzing`) and the job request
//! decoder. Each takes arbitrary bytes, may fail, and must never panic or hang.
#![doc(hidden)]

use crate::jobs::{JobRequest, ServiceConfig, run_once_with};
use crate::plan::search::Budget;
pub use crate::terrain::fuzzing::{MAX_CELLS, Target, asc, crs, f32, geotiff, json, png16};
use std::time::Duration;

/// The request decoder, and whatever it accepts run end to end (terrain built under
/// the fuzz cell cap, problem prepared, planned and simulated) under a budget small
/// enough that every input finishes in milliseconds.
pub fn request(data: &[u8]) {
    let Ok(req) = JobRequest::from_json(data) else {
        return;
    };
    let config = ServiceConfig {
        workers: 1,
        max_cells: MAX_CELLS,
        max_plan_time: Duration::from_millis(20),
        max_job_memory: 64 << 20,
        // A benchmark runs each of its runs under these limits, one after another.
        max_benchmark_runs: 4,
        ..ServiceConfig::default()
    };
    let budget = Budget {
        max_expansions: Some(4096),
        ..Budget::default()
    };
    let _ = run_once_with(&req, &config, &budget);
}

/// Every target, by the name of its corpus directory.
pub const TARGETS: [(&str, Target); 7] = [
    ("asc", asc),
    ("crs", crs),
    ("geotiff", geotiff),
    ("png16", png16),
    ("f32", f32),
    ("json", json),
    ("request", request),
];
