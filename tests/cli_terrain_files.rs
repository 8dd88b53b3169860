//! The command line on terrain files of every format: `terrain import` converts and
//! identifies them, `plan --terrain FILE` plans on them exactly as on the same
//! heights given inline, and `--progress always` reports the search.

mod terrain_support;

use rover_planner::terrain::Grid;
use serde_json::{Value, json};
use std::path::Path;
use std::process::{Command, Output};
use terrain_support::*;
use tiff::encoder::Compression;
use tiff::tags::Predictor;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rover-planner"))
}

fn ok(out: Output, what: &str) -> Vec<u8> {
    assert!(
        out.status.success(),
        "{what}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

fn json_of(bytes: &[u8]) -> Value {
    serde_json::from_slice(bytes).expect("JSON on stdout")
}

/// Rolling ground, 30 x 40 cells of 0.5 m, away from the origin.
fn ground() -> Grid {
    let (rows, cols) = (30, 40);
    let heights = (0..rows * cols)
        .map(|i| {
            let (r, c) = ((i / cols) as f64, (i % cols) as f64);
            // f32-exact, as the GeoTIFF stores it, so every format holds the same value.
            f64::from((0.5 * (c / 4.0).sin() * (r / 5.0).cos() + 0.03 * c) as f32)
        })
        .collect();
    Grid::new(rows, cols, 0.5, [100.0, 200.0], heights).unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn terrain_import_converts_between_formats_and_keeps_the_id() {
    let dir = tempfile::tempdir().unwrap();
    let g = ground();
    let tif = dir.path().join("dem.tif");
    std::fs::write(&tif, to_tiff_f32(&g, Compression::Lzw, Predictor::None)).unwrap();
    let asc = dir.path().join("dem.asc");
    let raw = dir.path().join("dem.f32");
    let js = dir.path().join("dem.json");
    let info = json_of(&ok(
        bin()
            .args(["terrain", "import", "--terrain", s(&tif), "--out", s(&asc)])
            .output()
            .unwrap(),
        "import tif",
    ));
    assert_eq!(
        (info["rows"].as_u64(), info["cols"].as_u64()),
        (Some(30), Some(40))
    );
    assert_eq!(info["origin"], json!([100.0, 200.0]));
    let id = info["id"].as_str().unwrap().to_string();
    // asc -> f32 and asc -> json; each reads back to the same terrain id.
    for out in [&raw, &js] {
        let again = json_of(&ok(
            bin()
                .args(["terrain", "import", "--terrain", s(&asc), "--out", s(out)])
                .output()
                .unwrap(),
            "import asc",
        ));
        assert_eq!(again["id"], id.as_str());
    }
    let from_raw = json_of(&ok(
        bin()
            .args([
                "terrain",
                "info",
                "--terrain",
                s(&raw),
                "--rows",
                "30",
                "--cols",
                "40",
            ])
            .args(["--cell-size", "0.5", "--x0", "100", "--y0", "200"])
            .output()
            .unwrap(),
        "info f32",
    ));
    assert_eq!(from_raw["id"], id.as_str());
    let from_json = json_of(&ok(
        bin()
            .args(["terrain", "info", "--terrain", s(&js)])
            .output()
            .unwrap(),
        "info json",
    ));
    assert_eq!(from_json["id"], id.as_str());
    // The same file named without an extension needs --terrain-format.
    let bare = dir.path().join("dem");
    std::fs::copy(&tif, &bare).unwrap();
    let out = bin()
        .args(["terrain", "info", "--terrain", s(&bare)])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--terrain-format"));
    let named = json_of(&ok(
        bin()
            .args([
                "terrain",
                "info",
                "--terrain",
                s(&bare),
                "--terrain-format",
                "geotiff",
            ])
            .output()
            .unwrap(),
        "info --terrain-format",
    ));
    assert_eq!(named["id"], id.as_str());
    // A parameter the format does not take is refused by name.
    let out = bin()
        .args(["terrain", "info", "--terrain", s(&asc), "--z-scale", "2"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("z_scale"));
}

#[test]
fn plan_on_a_terrain_file_equals_plan_on_the_same_heights_inline() {
    let dir = tempfile::tempdir().unwrap();
    let g = ground();
    let tif = dir.path().join("dem.tif");
    std::fs::write(&tif, to_tiff_f32(&g, Compression::Lzw, Predictor::None)).unwrap();
    let ends = json!({"start": {"x": 100.5, "y": 200.5}, "goal": {"x": 119.0, "y": 214.0}});
    let bare = dir.path().join("ends.json");
    std::fs::write(&bare, ends.to_string()).unwrap();
    let mut inline = ends.clone();
    inline["terrain"] = serde_json::from_slice(&to_json(&g)).unwrap();
    let full = dir.path().join("inline.json");
    std::fs::write(&full, inline.to_string()).unwrap();

    let on_file = bin()
        .args([
            "plan",
            "--request",
            s(&bare),
            "--terrain",
            s(&tif),
            "--progress",
            "always",
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&on_file.stderr).to_string();
    let on_file = json_of(&ok(on_file, "plan --terrain"));
    let inline = json_of(&ok(
        bin()
            .args(["plan", "--request", s(&full), "--progress", "never"])
            .output()
            .unwrap(),
        "plan inline",
    ));
    assert_eq!(on_file["path"], inline["path"]);
    assert!(on_file["path"]["cost"].as_f64().unwrap() > 0.0);
    let expanded = on_file["stats"]["expanded"].as_u64().unwrap();
    // The last progress line reports the search's own count.
    assert!(
        stderr.contains(&format!("planning: {expanded} expanded")),
        "{stderr}"
    );
}

#[test]
fn terrain_import_keeps_the_crs_in_json_and_geotiff_and_takes_one_for_asc() {
    let dir = tempfile::tempdir().unwrap();
    let src = real_dir().join("lidar_dem.tif");
    let js = dir.path().join("dem.json");
    let tif = dir.path().join("dem.tif");
    let first = json_of(&ok(
        bin()
            .args(["terrain", "import", "--terrain", s(&src), "--out", s(&js)])
            .output()
            .unwrap(),
        "import to json",
    ));
    assert_eq!(first["crs"]["epsg"], 26915);
    for (from, to) in [(&js, &tif), (&tif, &js)] {
        let info = json_of(&ok(
            bin()
                .args(["terrain", "import", "--terrain", s(from), "--out", s(to)])
                .output()
                .unwrap(),
            "round trip",
        ));
        assert_eq!(info["crs"], first["crs"], "{}", from.display());
        assert_eq!(info["id"], first["id"], "the CRS is part of the content");
    }
    // An ASCII grid has no CRS of its own: --crs gives it one.
    let asc = real_dir().join("lidar1m.asc");
    let info = json_of(&ok(
        bin()
            .args([
                "terrain",
                "info",
                "--terrain",
                s(&asc),
                "--crs",
                "EPSG:26915",
            ])
            .output()
            .unwrap(),
        "asc with --crs",
    ));
    assert_eq!(info["crs"]["name"], "NAD83 / UTM zone 15N");
    let bad = bin()
        .args([
            "terrain",
            "info",
            "--terrain",
            s(&asc),
            "--crs",
            "EPSG:nope",
        ])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("crs"));
}
