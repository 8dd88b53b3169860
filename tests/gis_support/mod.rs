//! Shared by the `maps_*` tests: the GDAL-written fixtures in `tests/data/gis/`
//! (see its README), and the Python cross-checks in `tests/gis/` (rasterio/GDAL and
//! pyproj, the field's own tools). `.ci/run` installs those and sets
//! `ROVER_PLANNER_GIS_TESTS=1`, which makes a missing tool a failure; elsewhere a
//! plain `cargo test` skips only the Python step and says so.
#![allow(dead_code)]

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

pub fn gis_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/gis")
}

pub fn fixture(name: &str) -> Vec<u8> {
    let p = gis_dir().join(name);
    std::fs::read(&p).unwrap_or_else(|e| panic!("cannot read {}: {e}", p.display()))
}

pub fn fixture_json(name: &str) -> Value {
    serde_json::from_slice(&fixture(name)).expect("fixture JSON parses")
}

/// Whether the Python GIS tools can run here; panics when CI requires them.
pub fn python_gis() -> bool {
    let required = std::env::var("ROVER_PLANNER_GIS_TESTS").as_deref() == Ok("1");
    let ok = Command::new("python3")
        .args(["-c", "import rasterio, pyproj"])
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    if !ok {
        assert!(
            !required,
            "ROVER_PLANNER_GIS_TESTS=1 but python3 cannot import rasterio and pyproj: \
             python3 -m pip install -r tests/gis/requirements.txt"
        );
        eprintln!(
            "skipping the rasterio/pyproj cross-check: not installed \
             (pip install -r tests/gis/requirements.txt; ROVER_PLANNER_GIS_TESTS=1 requires it)"
        );
    }
    ok
}

/// Runs `tests/gis/<script>` and fails the test with its output unless it exits 0.
pub fn run_py(script: &str, args: &[&Path]) -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/gis")
        .join(script);
    let out = Command::new("python3")
        .arg(&path)
        .args(args)
        .output()
        .expect("python3 runs");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "{script} failed:\n{text}");
    text
}
