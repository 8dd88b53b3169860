//! `/v1/terrains` over HTTP: every content type, stats, layer downloads, delete,
//! persistence across a restart, the memory-bounded cache and the 4xx answers.

mod common;
mod terrain_support;

use common::{TestApp, spawn_app, spawn_app_with};
use rover_planner::config::Settings;
use rover_planner::terrain::io;
use serde_json::{Value, json};
use terrain_support::*;
use tiff::encoder::{Compression, TiffEncoder, colortype};
use tiff::tags::{Predictor, Tag};

async fn post(app: &TestApp, path: &str, content_type: &str, body: Vec<u8>) -> reqwest::Response {
    app.client
        .post(app.url(path))
        .header("content-type", content_type)
        .body(body)
        .send()
        .await
        .expect("request sent")
}

/// Asserts a problem+json answer and returns it.
async fn problem(res: reqwest::Response, status: u16) -> Value {
    assert_eq!(res.status().as_u16(), status, "status");
    assert_eq!(
        res.headers()["content-type"].to_str().unwrap(),
        "application/problem+json"
    );
    let p: Value = res.json().await.unwrap();
    assert_eq!(p["status"], status);
    p
}

const SHORT_ROW_ASC: &[u8] =
    b"ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n4 5\n";

/// A terrain file inline in JSON: `{"format", "data_base64", ...params}`.
fn inline(format: &str, file: &[u8], params: Value) -> Vec<u8> {
    use base64::Engine;
    let mut v = params;
    v["format"] = json!(format);
    v["data_base64"] = json!(base64::engine::general_purpose::STANDARD.encode(file));
    serde_json::to_vec(&v).unwrap()
}

fn f32_values(bytes: &[u8]) -> Vec<f32> {
    bytes
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect()
}

#[tokio::test]
async fn every_content_type_stores_the_same_terrain_under_one_id() {
    let app = spawn_app().await;
    let g = asymmetric(9, 12, 0.5, [10.0, 20.0]);
    let q = "rows=9&cols=12&cell_size=0.5&x0=10&y0=20";
    let uploads = [
        ("/v1/terrains".to_string(), "application/json", to_json(&g)),
        ("/v1/terrains".into(), "text/plain", to_asc_corner(&g)),
        (
            "/v1/terrains".into(),
            "application/x-esri-ascii-grid",
            to_asc_corner(&g),
        ),
        (
            "/v1/terrains".into(),
            "image/tiff",
            to_tiff_f32(&g, Compression::Lzw, Predictor::None),
        ),
        (
            "/v1/terrains?cell_size=0.5&x0=10&y0=20&z_scale=0.25&z_offset=50&nodata=0".into(),
            "image/png",
            to_png16(&g, 0.25, 50.0, 0),
        ),
        (
            format!("/v1/terrains?{q}"),
            "application/octet-stream",
            to_f32(&g),
        ),
        // The same files inline in JSON, as a job's terrain may carry them.
        (
            "/v1/terrains".into(),
            "application/json",
            inline(
                "geotiff",
                &to_tiff_f32(&g, Compression::Lzw, Predictor::None),
                json!({}),
            ),
        ),
        (
            "/v1/terrains".into(),
            "application/json",
            inline("asc", &to_asc_corner(&g), json!({})),
        ),
        (
            "/v1/terrains".into(),
            "application/json",
            inline(
                "png16",
                &to_png16(&g, 0.25, 50.0, 0),
                json!({"cell_size": 0.5, "x0": 10, "y0": 20, "z_scale": 0.25, "z_offset": 50, "nodata": 0}),
            ),
        ),
        (
            "/v1/terrains".into(),
            "application/json",
            inline(
                "f32",
                &to_f32(&g),
                json!({"rows": 9, "cols": 12, "cell_size": 0.5, "x0": 10, "y0": 20}),
            ),
        ),
    ];
    let mut id = None;
    for (i, (path, ct, body)) in uploads.into_iter().enumerate() {
        let res = post(&app, &path, ct, body).await;
        assert_eq!(
            res.status().as_u16(),
            if i == 0 { 201 } else { 200 },
            "{ct}"
        );
        let location = res.headers()["location"].to_str().unwrap().to_string();
        let info: Value = res.json().await.unwrap();
        assert_eq!(
            location,
            format!("/v1/terrains/{}", info["id"].as_str().unwrap())
        );
        let got = info["id"].as_str().unwrap().to_string();
        assert_eq!(id.get_or_insert(got.clone()), &got, "{ct} gave another id");
    }
    let info: Value = app
        .get(&format!("/v1/terrains/{}", id.unwrap()))
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(
        (info["rows"].as_u64(), info["cols"].as_u64()),
        (Some(9), Some(12))
    );
    assert_eq!(info["nodata_count"], 2);
    assert_eq!(info["origin"], json!([10.0, 20.0]));
    assert_eq!(info["stats"]["extent"]["x_max"], 10.0 + 11.0 * 0.5);
    assert_eq!(info["height_min"], 100.0);
    // The north-east corner cell is one of the two missing; the highest present
    // is row 8, col 11: 100 + 24 + 11.
    assert_eq!(info["height_max"], 135.0);
}

#[tokio::test]
async fn stats_and_layers_of_a_tilted_plane_are_exact() {
    let app = spawn_app().await;
    // 22 degrees along x on 0.5 m cells: slope 22 everywhere, step tan(22) * 0.5
    // wherever there is a neighbour along x, roughness 0.
    let res = app
        .post_json(
            "/v1/terrains",
            &json!({"generator": "plane", "rows": 6, "cols": 8, "cell_size": 0.5, "tilt_x_deg": 22}),
        )
        .await;
    assert_eq!(res.status().as_u16(), 201);
    let info: Value = res.json().await.unwrap();
    let id = info["id"].as_str().unwrap();
    assert_eq!(info["traversable_share"], 1.0);
    let hist = info["stats"]["slope_histogram"]["counts"]
        .as_array()
        .unwrap();
    // [20, 25) is bin 4 of 5-degree bins (22, away from a bin edge, so rounding in
    // acos cannot move a cell across it).
    assert_eq!(hist[4], 48);
    assert_eq!(hist.iter().map(|v| v.as_u64().unwrap()).sum::<u64>(), 48);

    let res = app.get(&format!("/v1/terrains/{id}/layers/slope")).await;
    assert_eq!(res.status().as_u16(), 200);
    assert_eq!(res.headers()["content-type"], "application/octet-stream");
    assert_eq!(res.headers()["x-terrain-rows"], "6");
    assert_eq!(res.headers()["x-terrain-cols"], "8");
    let slope = f32_values(&res.bytes().await.unwrap());
    assert_eq!(slope.len(), 48);
    assert!(slope.iter().all(|s| (s - 22.0).abs() < 1e-4), "{slope:?}");

    let step = f32_values(
        &app.get(&format!("/v1/terrains/{id}/layers/step"))
            .await
            .bytes()
            .await
            .unwrap(),
    );
    let expected = (22f64.to_radians().tan() * 0.5) as f32;
    assert!(step.iter().all(|s| (s - expected).abs() < 1e-6), "{step:?}");
    let rough = app
        .get(&format!("/v1/terrains/{id}/layers/roughness?window=5"))
        .await;
    assert_eq!(rough.status().as_u16(), 200);
    assert!(
        f32_values(&rough.bytes().await.unwrap())
            .iter()
            .all(|r| r.abs() < 1e-5)
    );

    let normals = app.get(&format!("/v1/terrains/{id}/layers/normals")).await;
    assert_eq!(normals.headers()["x-terrain-bands"], "3");
    let n = f32_values(&normals.bytes().await.unwrap());
    assert_eq!(n.len(), 3 * 48);
    let (s22, c22) = 22f32.to_radians().sin_cos();
    assert!((n[0] + s22).abs() < 1e-6 && n[1].abs() < 1e-6 && (n[2] - c22).abs() < 1e-6);

    // The ASCII form reads back with our own importer to the same slopes.
    let asc = app
        .get(&format!("/v1/terrains/{id}/layers/slope?format=asc"))
        .await;
    assert_eq!(
        asc.headers()["content-type"],
        "application/x-esri-ascii-grid"
    );
    let grid = io::asc::read(&asc.bytes().await.unwrap(), 1000).unwrap();
    assert_eq!((grid.rows(), grid.cols(), grid.cell_size()), (6, 8, 0.5));
    assert!(grid.heights().iter().all(|s| (s - 22.0).abs() < 1e-9));

    for (path, status, field) in [
        (
            format!("/v1/terrains/{id}/layers/normals?format=asc"),
            422,
            "format",
        ),
        (
            format!("/v1/terrains/{id}/layers/slope?format=png"),
            422,
            "format",
        ),
        (
            format!("/v1/terrains/{id}/layers/roughness?window=4"),
            422,
            "window",
        ),
        (
            format!("/v1/terrains/{id}/layers/slope?window=3"),
            422,
            "window",
        ),
        (format!("/v1/terrains/{id}/layers/curvature"), 404, ""),
        (
            "/v1/terrains/t-000000000000000000000000/layers/slope".to_string(),
            404,
            "",
        ),
    ] {
        let p = problem(app.get(&path).await, status).await;
        if !field.is_empty() {
            assert_eq!(p["errors"][0]["field"], field, "{path}");
        }
    }
}

#[tokio::test]
async fn a_downloaded_height_layer_uploads_back_to_the_same_id() {
    let app = spawn_app().await;
    let g = asymmetric(5, 7, 2.0, [0.0, 0.0]);
    let info: Value = post(&app, "/v1/terrains", "application/json", to_json(&g))
        .await
        .json()
        .await
        .unwrap();
    let id = info["id"].as_str().unwrap();
    let res = app.get(&format!("/v1/terrains/{id}/layers/height")).await;
    let bytes = res.bytes().await.unwrap().to_vec();
    let res = post(
        &app,
        "/v1/terrains?rows=5&cols=7&cell_size=2",
        "application/octet-stream",
        bytes,
    )
    .await;
    assert_eq!(res.status().as_u16(), 200);
    assert_eq!(res.json::<Value>().await.unwrap()["id"], id);
}

#[tokio::test]
async fn delete_forgets_a_terrain() {
    let app = spawn_app().await;
    let info: Value = app
        .post_json(
            "/v1/terrains",
            &json!({"generator": "plane", "rows": 3, "cols": 3}),
        )
        .await
        .json()
        .await
        .unwrap();
    let path = format!("/v1/terrains/{}", info["id"].as_str().unwrap());
    let res = app.client.delete(app.url(&path)).send().await.unwrap();
    assert_eq!(res.status().as_u16(), 204);
    problem(app.get(&path).await, 404).await;
    problem(app.client.delete(app.url(&path)).send().await.unwrap(), 404).await;
    problem(app.get("/v1/terrains/..%2F..%2Fetc%2Fpasswd").await, 404).await;
}

#[tokio::test]
async fn terrains_survive_a_restart_and_eviction() {
    let settings = Settings::for_tests();
    let mut small = settings.clone();
    // A budget smaller than one terrain: each new one evicts the others.
    small.service.terrain_cache_bytes = 1;
    let app = spawn_app_with(small.clone()).await;
    let mut ids = Vec::new();
    for tilt in [5, 10] {
        let res = app
            .post_json(
                "/v1/terrains",
                &json!({"generator": "plane", "rows": 20, "cols": 20, "tilt_x_deg": tilt}),
            )
            .await;
        assert_eq!(res.status().as_u16(), 201);
        ids.push(
            res.json::<Value>().await.unwrap()["id"]
                .as_str()
                .unwrap()
                .to_string(),
        );
    }
    // The first was evicted by the second, and is read back from the data dir.
    let first: Value = app
        .get(&format!("/v1/terrains/{}", ids[0]))
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(first["id"], ids[0]);

    // A second server on the same data directory (a restart) knows both, plans on
    // them, and says an upload of the same content is not new.
    let again = spawn_app_with(settings.clone()).await;
    for id in &ids {
        assert_eq!(
            again
                .get(&format!("/v1/terrains/{id}"))
                .await
                .status()
                .as_u16(),
            200
        );
    }
    let res = again
        .post_json(
            "/v1/jobs",
            &json!({"terrain": {"id": ids[1]}, "goal": {"row": 19, "col": 19}}),
        )
        .await;
    assert_eq!(res.status().as_u16(), 202);
    let job = again
        .wait_job(res.headers()["location"].to_str().unwrap())
        .await;
    assert_eq!(job["status"], "succeeded", "{job}");
    let res = again
        .post_json(
            "/v1/terrains",
            &json!({"generator": "plane", "rows": 20, "cols": 20, "tilt_x_deg": 5}),
        )
        .await;
    assert_eq!(res.status().as_u16(), 200);
    let _ = std::fs::remove_dir_all(&settings.data_dir);
}

fn rgb_tiff() -> Vec<u8> {
    let mut buf = Vec::new();
    {
        let mut enc = TiffEncoder::new(std::io::Cursor::new(&mut buf)).unwrap();
        enc.write_image::<colortype::RGB8>(2, 2, &[0u8; 12])
            .unwrap();
    }
    buf
}

fn rotated_tiff() -> Vec<u8> {
    let mut buf = Vec::new();
    {
        let mut enc = TiffEncoder::new(std::io::Cursor::new(&mut buf)).unwrap();
        let mut img = enc.new_image::<colortype::Gray32Float>(2, 2).unwrap();
        let m = [
            0.7f64, 0.7, 0.0, 0.0, -0.7, 0.7, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
        ];
        img.encoder()
            .write_tag(Tag::ModelTransformationTag, &m[..])
            .unwrap();
        img.write_data(&[0.0f32; 4]).unwrap();
    }
    buf
}

#[tokio::test]
async fn bad_uploads_get_problems_that_say_what_and_where() {
    let mut settings = Settings::for_tests();
    settings.max_terrain_body_bytes = 4096;
    let app = spawn_app_with(settings).await;
    let g = asymmetric(4, 5, 1.0, [0.0, 0.0]);
    let png = to_png16(&g, 1.0, 0.0, 0);
    let mut short_row =
        String::from("ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n4 5\n");
    // (path, content type, body, status, field named, detail says)
    type Case<'a> = (String, &'a str, Vec<u8>, u16, &'a str, &'a str);
    let cases: Vec<Case> = vec![
        (
            "/v1/terrains".into(),
            "image/jpeg",
            vec![1, 2, 3],
            415,
            "",
            "image/tiff",
        ),
        (
            "/v1/terrains?cellsize=1".into(),
            "image/png",
            png.clone(),
            422,
            "cellsize",
            "unknown query parameter",
        ),
        (
            "/v1/terrains".into(),
            "image/png",
            png.clone(),
            422,
            "cell_size",
            "required",
        ),
        (
            "/v1/terrains?cell_size=1".into(),
            "image/png",
            png[..png.len() / 2].to_vec(),
            400,
            "body",
            "PNG",
        ),
        (
            "/v1/terrains?rows=100000&cols=100000&cell_size=1".into(),
            "application/octet-stream",
            vec![0; 16],
            413,
            "rows",
            "exceeds",
        ),
        (
            "/v1/terrains?rows=2&cols=2&cell_size=1".into(),
            "application/octet-stream",
            vec![0; 15],
            400,
            "body",
            "Content-Length is 15",
        ),
        (
            "/v1/terrains?rows=1&cols=2&cell_size=1".into(),
            "application/octet-stream",
            [1.0f32, f32::INFINITY]
                .iter()
                .flat_map(|v| v.to_le_bytes())
                .collect(),
            422,
            "body",
            "column 1",
        ),
        (
            "/v1/terrains".into(),
            "text/plain",
            std::mem::take(&mut short_row).into_bytes(),
            400,
            "body",
            "data row 2 (line 7) has 2 values, expected NCOLS = 3",
        ),
        (
            "/v1/terrains".into(),
            "text/plain",
            b"ncols 3\nnrows 2\n1 2 3\n".to_vec(),
            400,
            "XLLCORNER",
            "no XLLCORNER",
        ),
        (
            "/v1/terrains".into(),
            "text/plain",
            b"ncols 30000\nnrows 30000\nxllcorner 0\nyllcorner 0\ncellsize 1\n1\n".to_vec(),
            413,
            "NROWS",
            "exceeds",
        ),
        (
            "/v1/terrains".into(),
            "image/tiff",
            rgb_tiff(),
            415,
            "SamplesPerPixel",
            "3 bands",
        ),
        (
            "/v1/terrains".into(),
            "image/tiff",
            rotated_tiff(),
            422,
            "ModelTransformationTag",
            "rotated",
        ),
        (
            "/v1/terrains".into(),
            "image/tiff",
            b"II*\0garbage".to_vec(),
            400,
            "body",
            "TIFF",
        ),
        (
            "/v1/terrains".into(),
            "application/json",
            br#"{"generator":"fractal","roughness":3}"#.to_vec(),
            422,
            "roughness",
            "roughness",
        ),
        (
            "/v1/terrains".into(),
            "application/json",
            br#"{"generator":"fractal","add":[{"generator":"rocks","count":-1}]}"#.to_vec(),
            422,
            "add[0].count",
            "",
        ),
        (
            "/v1/terrains".into(),
            "application/json",
            br#"{"rows":2,"cols":2,"cell_size":1,"heights":[1,2,3"#.to_vec(),
            400,
            "",
            "ends early",
        ),
        (
            "/v1/terrains".into(),
            "application/json",
            br#"{"format":"asc","data_base64":"not base64!"}"#.to_vec(),
            422,
            "data_base64",
            "base64",
        ),
        (
            "/v1/terrains".into(),
            "application/json",
            inline("asc", SHORT_ROW_ASC, json!({"cell_size": 1})),
            422,
            "cell_size",
            "expected one of [\"crs\"]",
        ),
        (
            "/v1/terrains".into(),
            "application/json",
            inline("asc", SHORT_ROW_ASC, json!({})),
            422,
            "data_base64",
            "row 2",
        ),
        (
            "/v1/terrains".into(),
            "application/json",
            inline("f32", &[0u8; 10], json!({"rows": 1, "cols": 3})),
            422,
            "cell_size",
            "required",
        ),
        (
            "/v1/terrains".into(),
            "application/json",
            br#"{"format":"jpeg","data_base64":""}"#.to_vec(),
            422,
            "format",
            "unknown variant",
        ),
        (
            "/v1/terrains".into(),
            "application/json",
            vec![b' '; 5000],
            413,
            "",
            "max_terrain_body_bytes",
        ),
    ];
    for (path, ct, body, status, field, says) in cases {
        let p = problem(post(&app, &path, ct, body).await, status).await;
        let detail = p["detail"].as_str().unwrap();
        assert!(detail.contains(says), "{path} {ct}: {detail}");
        if !field.is_empty() {
            assert_eq!(p["errors"][0]["field"], field, "{path} {ct}: {p}");
        }
    }
}

#[tokio::test]
async fn generators_with_layers_and_obstacles_upload_deterministically() {
    let app = spawn_app().await;
    let spec = json!({
        "generator": "fractal", "rows": 64, "cols": 64, "cell_size": 0.5, "seed": 3,
        "add": [{"generator": "craters", "seed": 1, "count": 2}, {"generator": "rocks", "seed": 2}],
        "obstacles": [{"circle": {"x": 16, "y": 16, "r": 2}}, {"mask": {"cells": [[0, 63]]}}]
    });
    let a: Value = app
        .post_json("/v1/terrains", &spec)
        .await
        .json()
        .await
        .unwrap();
    let b = app.post_json("/v1/terrains", &spec).await;
    assert_eq!(b.status().as_u16(), 200, "deterministic: the same id again");
    assert_eq!(b.json::<Value>().await.unwrap()["id"], a["id"]);
    // A disc of radius 2 m on 0.5 m cells covers the 49 centres within 4 cells
    // (the lattice points with i^2 + j^2 <= 16), plus the masked corner cell.
    assert_eq!(a["nodata_count"], 49 + 1);
}

#[tokio::test]
async fn a_real_dem_as_geotiff_and_as_ascii_grid_is_one_terrain() {
    let app = spawn_app().await;
    let a = post(
        &app,
        "/v1/terrains",
        "image/tiff",
        real("lidar_dem_tiled_deflate.tif"),
    )
    .await;
    assert_eq!(a.status().as_u16(), 201);
    let a: Value = a.json().await.unwrap();
    // The GeoTIFF's CRS is part of its content; the ASCII grid says it in the query.
    let b = post(
        &app,
        "/v1/terrains?crs=EPSG:26915",
        "application/x-esri-ascii-grid",
        real("lidar1m.asc"),
    )
    .await;
    assert_eq!(b.status().as_u16(), 200);
    assert_eq!(b.json::<Value>().await.unwrap()["id"], a["id"]);
    assert_eq!(
        (
            a["rows"].as_u64(),
            a["cols"].as_u64(),
            a["cell_size"].as_f64()
        ),
        (Some(400), Some(400), Some(1.0))
    );
    let share = a["traversable_share"].as_f64().unwrap();
    assert!((share - 0.997).abs() < 5e-4, "{share}");
}

/// The default limits take a 4096 x 4096 grid in every format. The worst case for
/// size is text: f32 heights printed in full (e.g. `1072.6416015625`, a separator
/// included up to 19 bytes a cell).
#[test]
fn default_limits_fit_a_4096_grid_in_every_format_by_size() {
    let s = Settings::default();
    let cells = 4096 * 4096;
    assert!(s.service.max_cells >= cells);
    assert!(
        s.max_terrain_body_bytes >= cells * 19 + 1024,
        "text formats"
    );
    assert!(
        s.max_terrain_body_bytes >= cells * 4 + 64 * 1024,
        "f32, GeoTIFF"
    );
}

/// Uploads a real 4096 x 4096 grid in every format against the default limits.
/// Heavy (several GiB of memory, a minute in a debug build), so run on demand:
/// `cargo test --test terrain_api -- --ignored`.
#[tokio::test]
#[ignore = "uploads 5 x 4096 x 4096 grids; run with --ignored"]
async fn default_limits_accept_a_4096_grid_in_every_format() {
    let app = spawn_app().await;
    let n = 4096;
    // Quarter metres within a PNG's 16 bits, so every format holds them exactly and
    // all five uploads are one terrain.
    let z: Vec<f64> = (0..n * n)
        .map(|i| f64::from(((i % n) * 7 + (i / n) * 3) as u32 % 60_000) / 4.0)
        .collect();
    let g = rover_planner::terrain::Grid::new(n, n, 0.5, [0.0, 0.0], z).unwrap();
    let q = format!("rows={n}&cols={n}&cell_size=0.5");
    let uploads: Vec<(String, &str, Vec<u8>)> = vec![
        (
            format!("/v1/terrains?{q}"),
            "application/octet-stream",
            to_f32(&g),
        ),
        (
            "/v1/terrains".into(),
            "image/tiff",
            to_tiff_f32(&g, Compression::Uncompressed, Predictor::None),
        ),
        (
            "/v1/terrains?cell_size=0.5&z_scale=0.25&nodata=65535".into(),
            "image/png",
            to_png16(&g, 0.25, 0.0, 65535),
        ),
        ("/v1/terrains".into(), "text/plain", to_asc_corner(&g)),
        ("/v1/terrains".into(), "application/json", to_json(&g)),
    ];
    let mut id = None;
    for (path, ct, body) in uploads {
        let len = body.len();
        let res = post(&app, &path, ct, body).await;
        let status = res.status().as_u16();
        let info: Value = res.json().await.unwrap();
        assert!(status == 200 || status == 201, "{ct} ({len} bytes): {info}");
        let got = info["id"].as_str().unwrap().to_string();
        assert_eq!(id.get_or_insert(got.clone()), &got, "{ct}");
    }
}

#[tokio::test]
async fn a_job_plans_alike_on_an_inline_file_and_on_its_stored_upload() {
    let app = spawn_app().await;
    // Gentle, uneven ground, so the path has something to avoid.
    let heights = (0..20 * 24)
        .map(|i| {
            let (r, c) = ((i / 24) as f64, (i % 24) as f64);
            0.4 * (c / 3.0).sin() * (r / 4.0).cos() + 0.05 * r
        })
        .collect();
    let g = rover_planner::terrain::Grid::new(20, 24, 0.5, [10.0, 20.0], heights).unwrap();
    let tiff = to_tiff_f32(&g, Compression::Lzw, Predictor::None);
    let res = post(&app, "/v1/terrains", "image/tiff", tiff.clone()).await;
    assert_eq!(res.status().as_u16(), 201);
    let id = res.json::<Value>().await.unwrap()["id"].clone();
    let inline_terrain: Value =
        serde_json::from_slice(&inline("geotiff", &tiff, json!({}))).unwrap();
    let mut results = Vec::new();
    for terrain in [json!({ "id": id }), inline_terrain] {
        let job = json!({
            "terrain": terrain,
            "start": {"x": 10.5, "y": 20.5},
            "goal": {"x": 21.0, "y": 29.0},
        });
        let res = app.post_json("/v1/jobs", &job).await;
        let status = res.status().as_u16();
        let location = res.headers().get("location").cloned();
        assert_eq!(status, 202, "{}", res.text().await.unwrap());
        let location = location.unwrap().to_str().unwrap().to_string();
        let done = app.wait_job(&location).await;
        assert_eq!(done["status"], "succeeded", "{done}");
        results.push(done["result"]["path"].clone());
    }
    assert_eq!(results[0], results[1]);
    assert!(results[0]["cost"].as_f64().unwrap() > 0.0);
}
