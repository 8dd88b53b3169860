//! Result formats over HTTP: GeoJSON and CSV parsed with real parsers, PNG maps
//! decoded and checked pixel by pixel (path colour, south at the bottom).

mod common;

use common::{TestApp, spawn_app, spawn_app_with};
use rover_planner::api::auth::ApiKeys;
use rover_planner::config::Settings;
use rover_planner::render::{GOAL, Layout, PATH, START};
use serde_json::{Value, json};

const N: usize = 64;

/// A gentle tilted plane, 64 x 64 cells of 1 m, south-west to north-east.
fn grid() -> Value {
    let mut heights = Vec::with_capacity(N * N);
    for r in 0..N {
        for c in 0..N {
            heights.push(json!(0.05 * c as f64 + 0.02 * r as f64));
        }
    }
    json!({"rows": N, "cols": N, "cell_size": 1.0, "heights": heights})
}

fn job() -> Value {
    json!({
        "terrain": grid(),
        "start": {"row": 0, "col": 0},
        "goal": {"row": N - 1, "col": N - 1},
        "waypoints": 12
    })
}

async fn finished_job(app: &TestApp) -> (String, Value) {
    let res = app.post_json("/v1/jobs", &job()).await;
    assert_eq!(res.status().as_u16(), 202);
    let location = res.headers()["location"].to_str().unwrap().to_string();
    let view = app.wait_job(&location).await;
    assert_eq!(view["status"], "succeeded", "{view}");
    (location, view["result"].clone())
}

async fn fetch(app: &TestApp, path: &str) -> (u16, String, Vec<u8>) {
    let res = app.get(path).await;
    let status = res.status().as_u16();
    let ct = res
        .headers()
        .get("content-type")
        .map(|v| v.to_str().unwrap().to_string())
        .unwrap_or_default();
    (status, ct, res.bytes().await.unwrap().to_vec())
}

fn decode_png(bytes: &[u8]) -> (usize, usize, Vec<u8>) {
    let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .expect("a PNG header");
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).expect("PNG data");
    assert_eq!(info.color_type, png::ColorType::Rgb);
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    (info.width as usize, info.height as usize, buf)
}

fn pixel(img: &(usize, usize, Vec<u8>), x: usize, y: usize) -> [u8; 3] {
    let i = (y * img.0 + x) * 3;
    [img.2[i], img.2[i + 1], img.2[i + 2]]
}

/// Centre pixel of cell (row, col) in the map panel: row 0 is the bottom.
fn cell_pixel(l: &Layout, row: usize, col: usize) -> (usize, usize) {
    let x = l.map_x as f64 + (col as f64 + 0.5) * l.map_w as f64 / N as f64;
    let y = l.map_y as f64 + l.map_h as f64 - (row as f64 + 0.5) * l.map_h as f64 / N as f64;
    (x as usize, y as usize)
}

#[tokio::test]
async fn geojson_linestring_is_the_path_and_points_are_the_waypoints() {
    let app = spawn_app().await;
    let (location, result) = finished_job(&app).await;
    let (status, ct, body) = fetch(&app, &format!("{location}/result?format=geojson")).await;
    assert_eq!(status, 200);
    assert_eq!(ct, "application/geo+json");
    let gj: geojson::GeoJson = std::str::from_utf8(&body).unwrap().parse().unwrap();
    let geojson::GeoJson::FeatureCollection(fc) = gj else {
        panic!("not a FeatureCollection")
    };
    let line = fc.features[0].geometry.as_ref().unwrap();
    let geojson::Value::LineString(coords) = &line.value else {
        panic!("feature 0 is not a LineString: {:?}", line.value)
    };
    let points = result["path"]["points"].as_array().unwrap();
    assert_eq!(coords.len(), points.len());
    assert!(coords.len() >= N);
    for (c, p) in coords.iter().zip(points) {
        assert_eq!(c.len(), 3, "3-D coordinates");
        for k in 0..3 {
            assert_eq!(c[k], p[k].as_f64().unwrap());
        }
    }
    let wps = result["waypoints"].as_array().unwrap();
    let wp_features: Vec<_> = fc
        .features
        .iter()
        .filter(|f| f.property("kind") == Some(&json!("waypoint")))
        .collect();
    assert_eq!(wp_features.len(), wps.len());
    assert_eq!(wps.len(), 12);
    for (f, w) in wp_features.iter().zip(wps) {
        let geojson::Value::Point(p) = &f.geometry.as_ref().unwrap().value else {
            panic!("waypoint is not a Point")
        };
        assert_eq!(p[0], w["x"].as_f64().unwrap());
        assert_eq!(p[1], w["y"].as_f64().unwrap());
        assert_eq!(f.property("slope_deg"), Some(&w["slope_deg"]));
    }
    for kind in ["start", "goal"] {
        assert_eq!(
            fc.features
                .iter()
                .filter(|f| f.property("kind") == Some(&json!(kind)))
                .count(),
            1
        );
    }
}

#[tokio::test]
async fn csv_has_one_row_per_waypoint_and_json_is_the_result() {
    let app = spawn_app().await;
    let (location, result) = finished_job(&app).await;
    let (status, ct, body) = fetch(&app, &format!("{location}/result?format=csv")).await;
    assert_eq!(status, 200);
    assert!(ct.starts_with("text/csv"), "{ct}");
    let mut rdr = csv::Reader::from_reader(body.as_slice());
    let headers = rdr.headers().unwrap().clone();
    let x_col = headers.iter().position(|h| h == "x_m").unwrap();
    let slope_col = headers.iter().position(|h| h == "slope_deg").unwrap();
    let rows: Vec<csv::StringRecord> = rdr.records().map(Result::unwrap).collect();
    let wps = result["waypoints"].as_array().unwrap();
    assert_eq!(rows.len(), wps.len());
    for (row, w) in rows.iter().zip(wps) {
        assert_eq!(row[x_col].parse::<f64>().unwrap(), w["x"].as_f64().unwrap());
        assert_eq!(
            row[slope_col].parse::<f64>().unwrap(),
            w["slope_deg"].as_f64().unwrap()
        );
    }
    for q in ["", "?format=json"] {
        let (status, ct, body) = fetch(&app, &format!("{location}/result{q}")).await;
        assert_eq!((status, ct.as_str()), (200, "application/json"));
        assert_eq!(serde_json::from_slice::<Value>(&body).unwrap(), result);
    }
}

#[tokio::test]
async fn png_map_shows_the_path_in_red_with_south_at_the_bottom() {
    let app = spawn_app().await;
    let (location, result) = finished_job(&app).await;
    let (status, ct, body) = fetch(&app, &format!("{location}/result?format=png")).await;
    assert_eq!((status, ct.as_str()), (200, "image/png"));
    let img = decode_png(&body);
    let l = Layout::new(N, N, true);
    assert_eq!((img.0, img.1), (l.width, l.height));
    // Start (row 0, col 0: south-west) is green at the bottom-left, goal blue top-right.
    let (sx, sy) = cell_pixel(&l, 0, 0);
    assert!(sy > l.map_y + l.map_h * 3 / 4 && sx < l.map_x + l.map_w / 4);
    assert_eq!(pixel(&img, sx, sy), START);
    let (gx, gy) = cell_pixel(&l, N - 1, N - 1);
    assert!(gy < l.map_y + l.map_h / 4);
    assert_eq!(pixel(&img, gx, gy), GOAL);
    // Every path cell away from the end markers is red.
    let cells = result["path"]["cells"].as_array().unwrap();
    let mut checked = 0;
    for cell in cells {
        let (r, c) = (
            cell[0].as_u64().unwrap() as usize,
            cell[1].as_u64().unwrap() as usize,
        );
        let (x, y) = cell_pixel(&l, r, c);
        let near = |(ex, ey): (usize, usize)| x.abs_diff(ex) + y.abs_diff(ey) < 12;
        if near((sx, sy)) || near((gx, gy)) {
            continue;
        }
        assert_eq!(pixel(&img, x, y), PATH, "cell ({r},{c}) at pixel ({x},{y})");
        checked += 1;
    }
    assert!(checked > N / 2, "checked {checked} path pixels");
    // Off the path (the north-west corner) is terrain, not path colour.
    let (x, y) = cell_pixel(&l, N - 1, 0);
    assert_ne!(pixel(&img, x, y), PATH);
    // Deterministic: the same request gives the same bytes.
    let (_, _, again) = fetch(&app, &format!("{location}/result?format=png")).await;
    assert_eq!(again, body);
}

#[tokio::test]
async fn terrain_render_puts_row_zero_at_the_bottom_and_classes_by_slope() {
    let app = spawn_app().await;
    // South half flat, north half a 63-degree ramp.
    let mut heights = Vec::with_capacity(N * N);
    for r in 0..N {
        for _ in 0..N {
            heights.push(json!(if r < N / 2 {
                0.0
            } else {
                2.0 * (r - N / 2) as f64
            }));
        }
    }
    let body = json!({"rows": N, "cols": N, "cell_size": 1.0, "heights": heights});
    let res = app.post_json("/v1/terrains", &body).await;
    assert!(res.status().is_success());
    let id = res.json::<Value>().await.unwrap()["id"]
        .as_str()
        .unwrap()
        .to_string();
    let (status, ct, png) = fetch(
        &app,
        &format!("/v1/terrains/{id}/render.png?max_slope_deg=30"),
    )
    .await;
    assert_eq!((status, ct.as_str()), (200, "image/png"));
    let img = decode_png(&png);
    let l = Layout::new(N, N, false);
    assert_eq!((img.0, img.1), (l.width, l.height));
    let lum = |p: [u8; 3]| p.iter().map(|&v| v as u32).sum::<u32>();
    let (bx, by) = cell_pixel(&l, 5, 10);
    let (tx, ty) = cell_pixel(&l, N - 5, 10);
    let (south, north) = (pixel(&img, bx, by), pixel(&img, tx, ty));
    assert!(
        lum(south) > lum(north) + 100,
        "south {south:?} north {north:?}"
    );
    // Colour ramp mode works too and differs from class mode.
    let (status, _, ramp) = fetch(&app, &format!("/v1/terrains/{id}/render.png")).await;
    assert_eq!(status, 200);
    assert_ne!(ramp, png);

    let (status, _, body) = fetch(
        &app,
        &format!("/v1/terrains/{id}/render.png?max_slope_deg=95"),
    )
    .await;
    assert_eq!(status, 422);
    assert!(String::from_utf8_lossy(&body).contains("max_slope_deg"));
    let (status, _, _) = fetch(&app, "/v1/terrains/t-nope/render.png").await;
    assert_eq!(status, 404);
}

#[tokio::test]
async fn unknown_formats_unfinished_and_foreign_jobs_get_problems() {
    let settings = Settings {
        api_keys: ApiKeys::parse("alice:ka,bob:kb"),
        ..Settings::for_tests()
    };
    let app = spawn_app_with(settings).await;
    let get = |path: String, key: &'static str| {
        let rb = app.client.get(app.url(&path)).bearer_auth(key);
        async move { rb.send().await.unwrap() }
    };
    let res = app
        .client
        .post(app.url("/v1/jobs"))
        .bearer_auth("ka")
        .json(&job())
        .send()
        .await
        .unwrap();
    let location = res.headers()["location"].to_str().unwrap().to_string();
    // Poll as alice.
    let mut done = false;
    for _ in 0..1200 {
        let v: Value = get(location.clone(), "ka").await.json().await.unwrap();
        if v["status"] == "succeeded" {
            done = true;
            break;
        }
        tokio::time::sleep(std::time::Duration::from_millis(50)).await;
    }
    assert!(done);
    let res = get(format!("{location}/result?format=kml"), "ka").await;
    assert_eq!(res.status().as_u16(), 422);
    assert_eq!(res.headers()["content-type"], "application/problem+json");
    let p: Value = res.json().await.unwrap();
    assert!(p.to_string().contains("\"format\""), "{p}");
    assert_eq!(
        get(format!("{location}/result"), "kb")
            .await
            .status()
            .as_u16(),
        404
    );
    let unknown = "/v1/jobs/00000000-0000-4000-8000-000000000000/result";
    assert_eq!(get(unknown.to_string(), "ka").await.status().as_u16(), 404);
    assert_eq!(
        get("/v1/jobs/nope/result".to_string(), "ka")
            .await
            .status()
            .as_u16(),
        404
    );

    // A big job is queued or running when asked right away: 409 not-finished.
    let big = json!({
        "terrain": {"generator": "plane", "rows": 1500, "cols": 1500},
        "planner": {"algorithm": "dijkstra"}
    });
    let res = app
        .client
        .post(app.url("/v1/jobs"))
        .bearer_auth("ka")
        .json(&big)
        .send()
        .await
        .unwrap();
    assert_eq!(res.status().as_u16(), 202);
    let loc = res.headers()["location"].to_str().unwrap().to_string();
    let res = get(format!("{loc}/result?format=png"), "ka").await;
    if res.status().as_u16() != 200 {
        assert_eq!(res.status().as_u16(), 409);
        let p: Value = res.json().await.unwrap();
        assert!(
            p["type"]
                .as_str()
                .unwrap()
                .ends_with("/problems/not-finished"),
            "{p}"
        );
    }
    let _ = app
        .client
        .delete(app.url(&loc))
        .bearer_auth("ka")
        .send()
        .await;
}

#[test]
fn the_cli_writes_every_format_and_renders_terrain_files() {
    let bin = env!("CARGO_BIN_EXE_rover-planner");
    let dir = tempfile::tempdir().unwrap();
    let req = dir.path().join("req.json");
    std::fs::write(&req, job().to_string()).unwrap();
    let run = |args: &[&str]| {
        let out = std::process::Command::new(bin).args(args).output().unwrap();
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        out.stdout
    };
    let req_s = req.to_str().unwrap();
    let json: Value = serde_json::from_slice(&run(&["plan", "--request", req_s])).unwrap();
    let wps = json["waypoints"].as_array().unwrap().len();
    let csv = run(&["plan", "--request", req_s, "--format", "csv"]);
    assert_eq!(
        csv::Reader::from_reader(csv.as_slice()).records().count(),
        wps
    );
    let gj = run(&["plan", "--request", req_s, "--format", "geojson"]);
    let gj: geojson::GeoJson = std::str::from_utf8(&gj).unwrap().parse().unwrap();
    assert!(matches!(gj, geojson::GeoJson::FeatureCollection(_)));
    // PNG to stdout as bytes and to --out give the same image.
    let png_stdout = run(&["plan", "--request", req_s, "--format", "png"]);
    let map = dir.path().join("map.png");
    let map_s = map.to_str().unwrap();
    assert!(
        run(&[
            "plan",
            "--request",
            req_s,
            "--format",
            "png",
            "--out",
            map_s
        ])
        .is_empty()
    );
    assert_eq!(std::fs::read(&map).unwrap(), png_stdout);
    let l = Layout::new(N, N, true);
    let img = decode_png(&png_stdout);
    assert_eq!((img.0, img.1), (l.width, l.height));

    let terrain = dir.path().join("terrain.json");
    std::fs::write(&terrain, grid().to_string()).unwrap();
    let t_s = terrain.to_str().unwrap();
    let info: Value = serde_json::from_slice(&run(&["terrain", "info", "--terrain", t_s])).unwrap();
    assert_eq!(
        (info["rows"].as_u64(), info["cols"].as_u64()),
        (Some(N as u64), Some(N as u64))
    );
    assert!(info["id"].as_str().unwrap().starts_with("t-"));
    let tmap = dir.path().join("terrain.png");
    let tmap_s = tmap.to_str().unwrap();
    run(&[
        "terrain",
        "render",
        "--terrain",
        t_s,
        "--out",
        tmap_s,
        "--max-slope-deg",
        "20",
    ]);
    let img = decode_png(&std::fs::read(&tmap).unwrap());
    let l = Layout::new(N, N, false);
    assert_eq!((img.0, img.1), (l.width, l.height));
    // SVG: the result figure from `plan`, the terrain's map from `render .svg`.
    let svg = String::from_utf8(run(&["plan", "--request", req_s, "--format", "svg"])).unwrap();
    assert!(svg.contains("<svg") && svg.contains("Arc length along the path (m)"));
    let tsvg = dir.path().join("terrain.svg");
    run(&[
        "terrain",
        "render",
        "--terrain",
        t_s,
        "--out",
        tsvg.to_str().unwrap(),
    ]);
    let tsvg = std::fs::read_to_string(&tsvg).unwrap();
    assert!(tsvg.contains("<svg") && tsvg.contains("Elevation (m)"));
}
