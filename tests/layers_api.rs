//! Uploaded hazard and cost layers through the API: a layer on the terrain's grid
//! steers a job around what it blocks, belongs to its uploader, is listed on the
//! terrain and goes with it; a GeoTIFF of another resolution (and, with GDAL at
//! hand, of another CRS) is resampled onto the terrain, checked against values
//! computed here (and against GDAL's own `reproject`).

mod common;
mod gis_support;

use common::{TestApp, spawn_app, spawn_app_with};
use rover_planner::api::auth::ApiKeys;
use rover_planner::config::Settings;
use rover_planner::terrain::io::geotiff_write;
use serde_json::{Value, json};

fn flat(rows: usize, cols: usize, origin: [f64; 2]) -> Value {
    json!({"rows": rows, "cols": cols, "cell_size": 1.0, "origin": origin,
           "heights": vec![10.0; rows * cols]})
}

async fn store(app: &TestApp, key: Option<&str>, terrain: &Value) -> String {
    let mut rb = app.client.post(app.url("/v1/terrains")).json(terrain);
    if let Some(k) = key {
        rb = rb.bearer_auth(k);
    }
    let res = rb.send().await.unwrap();
    assert!(res.status().is_success(), "{}", res.text().await.unwrap());
    res.json::<Value>().await.unwrap()["id"]
        .as_str()
        .unwrap()
        .to_string()
}

async fn put(
    app: &TestApp,
    key: Option<&str>,
    path: &str,
    content_type: &str,
    body: Vec<u8>,
) -> (u16, Value) {
    let mut rb = app
        .client
        .put(app.url(path))
        .header("content-type", content_type)
        .body(body);
    if let Some(k) = key {
        rb = rb.bearer_auth(k);
    }
    let res = rb.send().await.unwrap();
    let status = res.status().as_u16();
    (status, res.json().await.unwrap_or(Value::Null))
}

fn f32_bytes(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

async fn layer_values(app: &TestApp, key: Option<&str>, id: &str, name: &str) -> Vec<f32> {
    let mut rb = app
        .client
        .get(app.url(&format!("/v1/terrains/{id}/layers/{name}")));
    if let Some(k) = key {
        rb = rb.bearer_auth(k);
    }
    let res = rb.send().await.unwrap();
    assert_eq!(res.status().as_u16(), 200);
    res.bytes()
        .await
        .unwrap()
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
        .collect()
}

/// A wall of rocks (value 9) across column 15, rows 0..25, on a 30 x 30 grid; 0
/// elsewhere.
fn wall(r: usize, c: usize) -> f32 {
    if c == 15 && r < 25 { 9.0 } else { 0.0 }
}

async fn plan(app: &TestApp, key: Option<&str>, job: &Value) -> (u16, Value) {
    let mut rb = app.client.post(app.url("/v1/plan")).json(job);
    if let Some(k) = key {
        rb = rb.bearer_auth(k);
    }
    let res = rb.send().await.unwrap();
    (res.status().as_u16(), res.json().await.unwrap())
}

fn job(terrain: Value, layers: Value) -> Value {
    json!({"terrain": terrain, "start": {"row": 5, "col": 5}, "goal": {"row": 5, "col": 25},
           "planner": {"algorithm": "astar"}, "cost": {"layers": layers}})
}

#[tokio::test]
async fn a_layer_on_the_grid_steers_jobs_belongs_to_its_uploader_and_goes_with_the_terrain() {
    let settings = Settings {
        api_keys: ApiKeys::parse("alice:ka,bob:kb"),
        ..Settings::for_tests()
    };
    let app = spawn_app_with(settings).await;
    let (a, b) = (Some("ka"), Some("kb"));
    let terrain = flat(30, 30, [0.0, 0.0]);
    let id = store(&app, a, &terrain).await;
    let values: Vec<f32> = (0..900).map(|i| wall(i / 30, i % 30)).collect();
    let path = format!("/v1/terrains/{id}/layers/rocks");
    // Raw f32 takes the terrain's shape when none is given.
    let (status, info) = put(
        &app,
        a,
        &path,
        "application/octet-stream",
        f32_bytes(&values),
    )
    .await;
    assert_eq!(status, 201, "{info}");
    assert_eq!(
        (info["max"].as_f64(), info["coverage"].as_f64()),
        (Some(9.0), Some(1.0))
    );
    assert_eq!(info["source"]["resampling"], "none");
    let (status, _) = put(
        &app,
        a,
        &path,
        "application/octet-stream",
        f32_bytes(&values),
    )
    .await;
    assert_eq!(status, 200, "a second PUT replaces");
    assert_eq!(layer_values(&app, a, &id, "rocks").await, values);

    // Listed on the terrain for its uploader, after the built-in layers.
    let t: Value = app
        .client
        .get(app.url(&format!("/v1/terrains/{id}")))
        .bearer_auth("ka")
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let names: Vec<&str> = t["layers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["slope", "step", "roughness", "rocks"]);

    // Blocking above 5, the path goes round the wall through the gap (rows >= 25).
    let stored = json!({"id": id});
    let blocked = json!([{"name": "rocks", "weight": 0.0, "impassable_above": 5.0}]);
    let (status, out) = plan(&app, a, &job(stored.clone(), blocked.clone())).await;
    assert_eq!(status, 200, "{out}");
    let pts = out["result"]["path"]["points"].as_array().unwrap();
    for p in pts {
        let (x, y) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
        assert!(
            wall(y.round() as usize, x.round() as usize) == 0.0,
            "path point ({x}, {y}) is on the wall"
        );
    }
    assert!(pts.iter().any(|p| p[1].as_f64().unwrap() >= 24.5));
    assert!(out["result"]["path"]["length_m"].as_f64().unwrap() > 20.0 + 1.0);
    // Weighted instead of blocked, crossing costs 9 per metre: still cheaper than
    // the 40 m detour, so the path crosses; its cost is the straight 20 m plus one
    // cell's worth of rocks (the move onto the wall, 1 m long).
    let weighted = json!([{"name": "rocks", "weight": 1.0}]);
    let (status, out) = plan(&app, a, &job(stored.clone(), weighted)).await;
    assert_eq!(status, 200, "{out}");
    let cost = out["result"]["path"]["cost"].as_f64().unwrap();
    assert!((cost - 29.0).abs() < 1e-9, "cost {cost}");

    // Bob holds the same heights but not Alice's layer.
    let id_b = store(&app, b, &terrain).await;
    assert_eq!(id_b, id);
    let (status, out) = plan(&app, b, &job(stored.clone(), blocked.clone())).await;
    assert_eq!(status, 422, "{out}");
    assert_eq!(out["errors"][0]["field"], "cost.layers[0].name");
    let res = app
        .client
        .get(app.url(&format!("/v1/terrains/{id}/layers/rocks")))
        .bearer_auth("kb")
        .send()
        .await
        .unwrap();
    assert_eq!(res.status().as_u16(), 404);

    // /v1/validate reports the straight line's crossing of the blocking layer.
    let res = app
        .client
        .post(app.url("/v1/validate"))
        .bearer_auth("ka")
        .json(
            &json!({"terrain": stored, "path": [[5.0, 5.0], [25.0, 5.0]],
                      "cost": {"layers": blocked}}),
        )
        .send()
        .await
        .unwrap();
    let report: Value = res.json().await.unwrap();
    assert_eq!(report["valid"], false, "{report}");
    let v = &report["violations"][0];
    assert_eq!(v["code"], "layer");
    assert_eq!(
        (v["value"].as_f64(), v["limit"].as_f64()),
        (Some(9.0), Some(5.0))
    );
    // The wall's cells span x in [14.5, 15.5): the first sample nearest to it.
    let s = v["s_m"].as_f64().unwrap();
    assert!((9.5..=10.0).contains(&s), "entered at {s}");

    // Bad uploads name what is wrong.
    let bad = |name: &str| format!("/v1/terrains/{id}/layers/{name}");
    let (status, out) = put(
        &app,
        a,
        &bad("slope"),
        "application/octet-stream",
        f32_bytes(&values),
    )
    .await;
    assert_eq!(
        (status, out["errors"][0]["field"].as_str()),
        (422, Some("name"))
    );
    let (status, _) = put(
        &app,
        a,
        &bad("Rocks!"),
        "application/octet-stream",
        f32_bytes(&values),
    )
    .await;
    assert_eq!(status, 422);
    let mut negative = values.clone();
    negative[31] = -1.0;
    let (status, out) = put(
        &app,
        a,
        &path,
        "application/octet-stream",
        f32_bytes(&negative),
    )
    .await;
    assert_eq!(status, 422);
    assert!(
        out["errors"][0]["message"]
            .as_str()
            .unwrap()
            .contains("row 1"),
        "{out}"
    );
    let (status, _) = put(&app, a, &path, "application/octet-stream", vec![0; 12]).await;
    assert_eq!(status, 400);
    let (status, _) = put(&app, a, &path, "application/json", b"{}".to_vec()).await;
    assert_eq!(status, 415);
    let (status, out) = put(
        &app,
        a,
        &format!("{path}?x0=1000"),
        "application/octet-stream",
        f32_bytes(&values),
    )
    .await;
    assert_eq!(status, 422, "a layer that misses the terrain: {out}");
    assert!(
        out["errors"][0]["message"]
            .as_str()
            .unwrap()
            .contains("overlap")
    );

    // Deleting the terrain takes Alice's layers; storing it again starts bare.
    let res = app
        .client
        .delete(app.url(&format!("/v1/terrains/{id}")))
        .bearer_auth("ka")
        .send()
        .await
        .unwrap();
    assert_eq!(res.status().as_u16(), 204);
    store(&app, a, &terrain).await;
    let (status, out) = plan(&app, a, &job(stored, blocked)).await;
    assert_eq!(status, 422, "{out}");
    let res = app
        .client
        .delete(app.url(&format!("/v1/terrains/{id}/layers/rocks")))
        .bearer_auth("ka")
        .send()
        .await
        .unwrap();
    assert_eq!(res.status().as_u16(), 404);
}

/// The value the test's hazard raster holds at (x, y): linear, so bilinear
/// resampling reproduces it exactly between pixel centres.
fn hazard(x: f64, y: f64) -> f64 {
    0.2 * (x - 90.0) + 0.1 * (y - 190.0)
}

#[tokio::test]
async fn a_coarser_offset_geotiff_is_resampled_onto_the_terrain() {
    let app = spawn_app().await;
    let origin = [100.0, 200.0];
    let id = store(&app, None, &flat(40, 40, origin)).await;
    // 2.5 m pixels, offset from the terrain's cells, covering only part of it.
    let (rows, cols, s, o) = (9usize, 11usize, 2.5, [101.3, 203.7]);
    let values: Vec<f64> = (0..rows * cols)
        .map(|i| hazard(o[0] + (i % cols) as f64 * s, o[1] + (i / cols) as f64 * s))
        .collect();
    let tif = geotiff_write::write(rows, cols, s, o, &values, None).unwrap();
    let path = format!("/v1/terrains/{id}/layers/dust");
    let (status, info) = put(&app, None, &path, "image/tiff", tif.clone()).await;
    assert_eq!(status, 201, "{info}");
    assert_eq!(info["source"]["resampling"], "bilinear");
    let got = layer_values(&app, None, &id, "dust").await;
    let (lo, hi) = (
        [o[0] - s / 2.0, o[1] - s / 2.0],
        [
            o[0] + (cols as f64 - 0.5) * s,
            o[1] + (rows as f64 - 0.5) * s,
        ],
    );
    let last = [o[0] + (cols - 1) as f64 * s, o[1] + (rows - 1) as f64 * s];
    let mut covered = 0;
    for (i, g) in got.iter().enumerate() {
        let (x, y) = (origin[0] + (i % 40) as f64, origin[1] + (i / 40) as f64);
        if x >= lo[0] && x <= hi[0] && y >= lo[1] && y <= hi[1] {
            covered += 1;
            // Within half a pixel of the edge, bilinear holds the edge's value.
            let want = hazard(x.clamp(o[0], last[0]), y.clamp(o[1], last[1]));
            assert!(
                (f64::from(*g) - want).abs() < 1e-4,
                "cell {i}: {g} vs {want}"
            );
        } else {
            assert!(g.is_nan(), "cell {i} at ({x}, {y}) is off the layer: {g}");
        }
    }
    let coverage = info["coverage"].as_f64().unwrap();
    assert!((coverage - covered as f64 / 1600.0).abs() < 1e-12);
    assert!(covered > 300 && covered < 1600);

    // Nearest takes pixel values only; `outside` fills what the file lacks.
    let (status, _) = put(
        &app,
        None,
        &format!("{path}?resample=nearest&outside=0"),
        "image/tiff",
        tif,
    )
    .await;
    assert_eq!(status, 200);
    let got = layer_values(&app, None, &id, "dust").await;
    for (i, g) in got.iter().enumerate() {
        let (x, y) = (origin[0] + (i % 40) as f64, origin[1] + (i / 40) as f64);
        if x >= lo[0] && x <= hi[0] && y >= lo[1] && y <= hi[1] {
            let c = ((x - o[0]) / s).round().clamp(0.0, (cols - 1) as f64);
            let r = ((y - o[1]) / s).round().clamp(0.0, (rows - 1) as f64);
            let want = hazard(o[0] + c * s, o[1] + r * s);
            assert!(
                (f64::from(*g) - want).abs() < 1e-4,
                "cell {i}: {g} vs {want}"
            );
        } else {
            assert_eq!(*g, 0.0);
        }
    }
    // A job weights it; cells where it is 0 cost nothing extra.
    let (status, out) = plan(
        &app,
        None,
        &json!({"terrain": {"id": id}, "start": {"row": 0, "col": 0}, "goal": {"row": 0, "col": 39},
                "cost": {"layers": [{"name": "dust", "weight": 1.0}]}}),
    )
    .await;
    assert_eq!(status, 200, "{out}");
}

#[tokio::test]
async fn a_lon_lat_hazard_geotiff_matches_gdal_reproject_on_a_utm_terrain() {
    if !gis_support::python_gis() {
        return;
    }
    let dir = std::env::temp_dir().join(format!("rover-planner-hazard-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let terrain_path = gis_support::gis_dir().join("v_deflate_pred3_tiled.tif");
    let (hazard_path, expected_path) = (dir.join("hazard.tif"), dir.join("expected.f32"));
    gis_support::run_py(
        "hazard_layer.py",
        &[&terrain_path, &hazard_path, &expected_path],
    );
    let app = spawn_app().await;
    let res = app
        .client
        .post(app.url("/v1/terrains"))
        .header("content-type", "image/tiff")
        .body(std::fs::read(&terrain_path).unwrap())
        .send()
        .await
        .unwrap();
    let id = res.json::<Value>().await.unwrap()["id"]
        .as_str()
        .unwrap()
        .to_string();
    let (status, info) = put(
        &app,
        None,
        &format!("/v1/terrains/{id}/layers/hazard"),
        "image/tiff",
        std::fs::read(&hazard_path).unwrap(),
    )
    .await;
    assert_eq!(status, 201, "{info}");
    assert!(
        info["source"]["crs"].as_str().unwrap().contains("WGS 84"),
        "{info}"
    );
    let ours = layer_values(&app, None, &id, "hazard").await;
    let gdal: Vec<f32> = std::fs::read(&expected_path)
        .unwrap()
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
        .collect();
    assert_eq!(ours.len(), gdal.len());
    let (mut both, mut differ, mut ours_only, mut worst) = (0, 0, 0, 0.0f32);
    for (a, b) in ours.iter().zip(&gdal) {
        match (a.is_nan(), b.is_nan()) {
            (false, false) => {
                both += 1;
                worst = worst.max((a - b).abs());
            }
            (true, true) => {}
            (false, true) => {
                differ += 1;
                ours_only += 1;
            }
            _ => differ += 1,
        }
    }
    eprintln!(
        "hazard vs GDAL: {both} cells both valued, {differ} valued by one only ({ours_only} by us), worst difference {worst}"
    );
    assert!(both > ours.len() / 2);
    // GDAL's approximate transformer places points within 1/8 pixel, which could
    // move a value by 0.1 (the field changes by at most 0.8 per hazard pixel); it
    // does far better here, and so must we.
    assert!(worst < 1e-3, "worst difference {worst}");
    assert!(
        differ * 50 < ours.len(),
        "{differ} cells valued by one only"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
