//! Runs the curl scripts in `examples/` against a spawned server so they stay true.

mod common;

use common::spawn_app;
use std::path::Path;
use std::process::Command;

/// Runs a script with `BASE` (and `OUT_DIR`) set off the async runtime; returns stdout.
async fn script(base: &str, out_dir: &Path, name: &str, args: &[&str]) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples")
        .join(name);
    let mut cmd = Command::new("bash");
    cmd.arg(path)
        .args(args)
        .env("BASE", base)
        .env("OUT_DIR", out_dir);
    let out = tokio::task::spawn_blocking(move || cmd.output().expect("bash runs"))
        .await
        .unwrap();
    assert!(
        out.status.success(),
        "{name} failed: {}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_example_scripts_run_against_a_real_server() {
    let app = spawn_app().await;
    let dir = tempfile::tempdir().unwrap();
    let base = app.base.as_str();

    let location = script(base, dir.path(), "plan.sh", &[]).await;
    let location = location.trim();
    assert!(location.starts_with("/v1/jobs/"), "{location:?}");

    let polled = script(base, dir.path(), "poll.sh", &[location]).await;
    assert_eq!(polled.trim(), "status: succeeded");

    let fetched = script(base, dir.path(), "geojson_png.sh", &[location]).await;
    assert_eq!(fetched.lines().count(), 3, "{fetched}");
    let gj = std::fs::read_to_string(dir.path().join("result.geojson")).unwrap();
    assert!(matches!(
        gj.parse::<geojson::GeoJson>().unwrap(),
        geojson::GeoJson::FeatureCollection(_)
    ));
    let png = std::fs::read(dir.path().join("result.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let csv = std::fs::read_to_string(dir.path().join("result.csv")).unwrap();
    assert!(csv.starts_with("index,x_m,y_m,z_m"));

    let cancelled = script(base, dir.path(), "cancel.sh", &[]).await;
    assert!(
        ["\"status\":\"cancelled\"", "\"status\":\"running\""].contains(&cancelled.trim()),
        "{cancelled}"
    );

    let uploaded = script(base, dir.path(), "upload_terrain.sh", &[]).await;
    assert!(uploaded.contains("\"rows\":4"), "{uploaded}");
    let png = std::fs::read(dir.path().join("terrain.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
}
