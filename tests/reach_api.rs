//! `task: "reachability"` and `task: "matrix"` through the API, checked against
//! separate single-path jobs (another search, run per pair): the raster's cost
//! at a cell is the single job's, the path `/path` walks from the stored
//! predecessors ends at the cell with exactly that cost, the isochrones enclose
//! the cells within their thresholds, several sources give the least of their
//! single-source rasters, `max_cost` leaves costlier cells unreached, matrix
//! entries are single jobs' figures, and bad requests name their field.

mod common;
mod polygon_support;

use common::{TestApp, spawn_app};
use polygon_support::inside;
use serde_json::{Value, json};

const N: usize = 40;
/// An island of cells (30..33 square) cut off by a ring of missing cells.
const ISLAND: (usize, usize) = (31, 31);

fn heights() -> Vec<f64> {
    let mut z = Vec::with_capacity(N * N);
    for r in 0..N {
        for c in 0..N {
            let (x, y) = (c as f64, r as f64);
            let ring = (28..=34).contains(&r)
                && (28..=34).contains(&c)
                && (r == 28 || r == 34 || c == 28 || c == 34);
            z.push(if ring {
                f64::NAN
            } else {
                0.8 * (x * 0.3).sin() + 0.6 * (y * 0.25).cos() + 0.02 * x
            });
        }
    }
    z
}

fn terrain() -> Value {
    let z: Vec<Value> = heights()
        .into_iter()
        .map(|h| if h.is_nan() { Value::Null } else { json!(h) })
        .collect();
    json!({"rows": N, "cols": N, "cell_size": 1.0, "heights": z})
}

fn cell(r: usize, c: usize) -> Value {
    json!({"row": r, "col": c})
}

async fn finished(app: &TestApp, job: Value) -> (String, Value) {
    let res = app.post_json("/v1/jobs", &job).await;
    assert_eq!(res.status(), 202, "{}", res.text().await.unwrap());
    let location = res.headers()["location"].to_str().unwrap().to_string();
    let v = app.wait_job(&location).await;
    assert_eq!(v["status"], "succeeded", "{v}");
    (location, v)
}

async fn raster(app: &TestApp, location: &str) -> Vec<f32> {
    let res = app.get(&format!("{location}/result?format=f32")).await;
    assert_eq!(res.status(), 200);
    let bytes = res.bytes().await.unwrap();
    assert_eq!(bytes.len(), N * N * 4);
    bytes
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
        .collect()
}

/// A single path job's result (`None` when it has no path).
async fn single(app: &TestApp, from: (usize, usize), to: (usize, usize)) -> Option<Value> {
    let job =
        json!({"terrain": terrain(), "start": cell(from.0, from.1), "goal": cell(to.0, to.1)});
    let res = app.post_json("/v1/plan", &job).await;
    assert_eq!(res.status(), 200);
    // A finished job's own URL, not a redirect.
    assert!(res.headers().get("location").is_none());
    assert!(
        res.headers()["content-location"]
            .to_str()
            .unwrap()
            .starts_with("/v1/jobs/")
    );
    let v: Value = res.json().await.unwrap();
    match v["status"].as_str() {
        Some("succeeded") => Some(v["result"].clone()),
        _ => {
            let kind = v["error"]["type"].as_str().unwrap_or_default();
            assert!(kind.ends_with("no-path"), "{v}");
            None
        }
    }
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()).max(1.0)
}

#[tokio::test]
async fn the_raster_paths_and_isochrones_agree_with_single_jobs() {
    let app = spawn_app().await;
    let start = (2, 2);
    let thresholds = [8.0, 20.0, 35.0];
    let (loc, job) = finished(
        &app,
        json!({"terrain": terrain(), "task": "reachability", "start": cell(2, 2), "isochrones": thresholds}),
    )
    .await;
    let r = &job["result"]["reachability"];
    assert_eq!(job["algorithm"], "dijkstra");
    let cost = raster(&app, &loc).await;
    let reached = cost.iter().filter(|c| !c.is_nan()).count();
    assert_eq!(r["reached_cells"], reached);
    assert!(cost[ISLAND.0 * N + ISLAND.1].is_nan());
    assert_eq!(cost[start.0 * N + start.1], 0.0);

    for target in [(37, 37), (20, 5), (5, 30), (38, 1), ISLAND] {
        let want = single(&app, start, target).await;
        let res = app
            .get(&format!("{loc}/path?row={}&col={}", target.0, target.1))
            .await;
        let status = res.status().as_u16();
        let got: Value = res.json().await.unwrap();
        let Some(want) = want else {
            assert_eq!(status, 422, "{got}");
            assert_eq!(
                got["type"].as_str().unwrap().rsplit('/').next(),
                Some("no-path")
            );
            assert_eq!(got["errors"][0]["field"], "row");
            continue;
        };
        assert_eq!(status, 200, "{got}");
        let cells = got["path"]["cells"].as_array().unwrap();
        assert_eq!(cells[0], json!([start.0, start.1]));
        assert_eq!(cells.last().unwrap(), &json!([target.0, target.1]));
        let (c, w) = (
            got["path"]["cost"].as_f64().unwrap(),
            want["path"]["cost"].as_f64().unwrap(),
        );
        assert!(close(c, w, 1e-9), "{target:?}: path {c} vs single job {w}");
        let f = f64::from(cost[target.0 * N + target.1]);
        assert!(close(c, f, 1e-6), "{target:?}: path {c} vs raster {f}");
        assert_eq!(got["waypoints"].as_array().unwrap().len(), 30);
        assert!(got["path"]["energy_wh"].as_f64().unwrap() > 0.0);
        assert!(close(
            got["path"]["length_m"].as_f64().unwrap(),
            want["path"]["length_m"].as_f64().unwrap(),
            1e-9
        ));
        // The same cell named by its centre's coordinates.
        let by_xy: Value = app
            .get(&format!(
                "{loc}/path?x={}&y={}",
                target.1 as f64 + 0.2,
                target.0 as f64 - 0.3
            ))
            .await
            .json()
            .await
            .unwrap();
        assert_eq!(by_xy["path"]["cells"], got["path"]["cells"]);
    }
    let sim: Value = app
        .get(&format!("{loc}/path?row=20&col=20&simulate=true"))
        .await
        .json()
        .await
        .unwrap();
    assert!(sim["simulation"]["metrics"].is_object(), "{sim}");

    // Isochrones: every cell within T is inside T's polygons; every centre
    // inside costs at most T plus one move (a move here costs at most
    // sqrt(2 + dz^2) (1 + 2k) with k = 1 and |dz| <= 2 m).
    let fc: Value = app
        .get(&format!("{loc}/result?format=geojson"))
        .await
        .json()
        .await
        .unwrap();
    let features = fc["features"].as_array().unwrap();
    assert_eq!(features.len(), thresholds.len());
    let one_move = (2.0f64 + 4.0).sqrt() * 3.0;
    for (f, &t) in features.iter().zip(&thresholds) {
        assert_eq!(f["properties"]["threshold"], t);
        let rings: Vec<Vec<[f64; 2]>> = f["geometry"]["coordinates"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|poly| poly.as_array().unwrap().iter())
            .map(|ring| {
                ring.as_array()
                    .unwrap()
                    .iter()
                    .map(|p| [p[0].as_f64().unwrap(), p[1].as_f64().unwrap()])
                    .collect()
            })
            .collect();
        assert!(!rings.is_empty());
        let mut within = 0;
        for r in 0..N {
            for c in 0..N {
                let p = [c as f64, r as f64];
                let is_in = rings.iter().filter(|ring| inside(ring, p)).count() % 2 == 1;
                let v = cost[r * N + c];
                if !v.is_nan() && f64::from(v) <= t {
                    within += 1;
                    assert!(is_in, "T {t}: cell ({r}, {c}) costs {v} but lies outside");
                }
                if is_in {
                    assert!(
                        !v.is_nan() && f64::from(v) <= t + one_move,
                        "T {t}: cell ({r}, {c}) inside costs {v}"
                    );
                }
            }
        }
        let counted = r["isochrones"]
            .as_array()
            .unwrap()
            .iter()
            .find(|i| i["threshold"] == t)
            .unwrap()["cells"]
            .as_u64()
            .unwrap();
        assert_eq!(counted, within);
    }

    // Other thresholds on request, without a new job; a bad one is named.
    let other: Value = app
        .get(&format!("{loc}/result?format=geojson&isochrones=12.5,30"))
        .await
        .json()
        .await
        .unwrap();
    let got: Vec<f64> = other["features"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["properties"]["threshold"].as_f64().unwrap())
        .collect();
    assert_eq!(got, [12.5, 30.0]);
    let bad: Value = app
        .get(&format!("{loc}/result?format=geojson&isochrones=5,-1"))
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(bad["errors"][0]["field"], "isochrones");

    // The other forms: a PNG, a GeoTIFF, and a refusal naming the format.
    let png = app.get(&format!("{loc}/result?format=png")).await;
    assert_eq!(png.headers()["content-type"], "image/png");
    assert!(png.bytes().await.unwrap().starts_with(b"\x89PNG"));
    let tif = app.get(&format!("{loc}/result?format=geotiff")).await;
    assert_eq!(tif.headers()["content-type"], "image/tiff");
    assert!(tif.bytes().await.unwrap().starts_with(b"II*\0"));
    let csv: Value = app
        .get(&format!("{loc}/result?format=csv"))
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(csv["errors"][0]["field"], "format");
}

#[tokio::test]
async fn several_sources_give_the_least_and_max_cost_bounds() {
    let app = spawn_app().await;
    let a = (2, 2);
    let b = (37, 5);
    let mut single_rasters = Vec::new();
    for s in [a, b] {
        let (loc, _) = finished(
            &app,
            json!({"terrain": terrain(), "task": "reachability", "start": cell(s.0, s.1)}),
        )
        .await;
        single_rasters.push(raster(&app, &loc).await);
    }
    let bound = 15.0;
    let (loc, job) = finished(
        &app,
        json!({"terrain": terrain(), "task": "reachability",
               "sources": [cell(a.0, a.1), cell(b.0, b.1)], "max_cost": bound}),
    )
    .await;
    let both = raster(&app, &loc).await;
    let mut reached = 0;
    for i in 0..N * N {
        let least = single_rasters[0][i].min(single_rasters[1][i]);
        let want = if least.is_nan() || f64::from(least) > bound {
            f32::NAN
        } else {
            least
        };
        if want.is_nan() {
            assert!(both[i].is_nan(), "cell {i}: {} beyond the bound", both[i]);
        } else {
            reached += 1;
            assert!(close(f64::from(both[i]), f64::from(want), 1e-6), "cell {i}");
        }
    }
    let r = &job["result"]["reachability"];
    assert_eq!(r["reached_cells"], reached);
    assert_eq!(r["sources"].as_array().unwrap().len(), 2);
    // With a bound the search stops early: fewer cells expanded than reachable.
    assert!(job["result"]["stats"]["expanded"].as_u64().unwrap() < (N * N) as u64);
    // A cell beyond the bound has no path.
    let far = (0..N * N).find(|&i| both[i].is_nan() && !single_rasters[0][i].is_nan());
    let far = far.expect("some cell is beyond the bound");
    let res = app
        .get(&format!("{loc}/path?row={}&col={}", far / N, far % N))
        .await;
    assert_eq!(res.status(), 422);
}

#[tokio::test]
async fn matrix_entries_are_single_jobs() {
    let app = spawn_app().await;
    let sources = [(2, 2), (37, 5)];
    let targets = [(37, 37), (20, 20), ISLAND];
    let (_, job) = finished(
        &app,
        json!({"terrain": terrain(), "task": "matrix", "paths": true,
               "sources": sources.iter().map(|s| cell(s.0, s.1)).collect::<Vec<_>>(),
               "targets": targets.iter().map(|t| cell(t.0, t.1)).collect::<Vec<_>>()}),
    )
    .await;
    let m = &job["result"]["matrix"];
    let mut unreachable = 0;
    for (i, &s) in sources.iter().enumerate() {
        for (j, &t) in targets.iter().enumerate() {
            let want = single(&app, s, t).await;
            let Some(want) = want else {
                assert!(m["cost"][i][j].is_null());
                assert!(m["paths"][i][j].is_null());
                unreachable += 1;
                continue;
            };
            for (table, field) in [
                ("cost", "cost"),
                ("length_m", "length_m"),
                ("energy_wh", "energy_wh"),
                ("time_s", "time_s"),
            ] {
                let (g, w) = (
                    m[table][i][j].as_f64().unwrap(),
                    want["path"][field].as_f64().unwrap(),
                );
                assert!(close(g, w, 1e-9), "{table} {s:?}->{t:?}: {g} vs {w}");
            }
            let pts = m["paths"][i][j].as_array().unwrap();
            assert_eq!(pts.len(), want["path"]["cells"].as_array().unwrap().len());
        }
    }
    assert_eq!(unreachable, 2);
    let u = m["unreachable"].as_array().unwrap();
    assert_eq!(u.len(), 2);
    assert!(
        u.iter()
            .all(|e| e["target"] == 2 && e["reason"].is_string())
    );
}

#[tokio::test]
async fn bad_requests_name_the_field() {
    let app = spawn_app().await;
    let t = terrain();
    let cases = [
        (
            json!({"terrain": t, "task": "reachability", "goal": cell(5, 5)}),
            "goal",
        ),
        (
            json!({"terrain": t, "task": "reachability", "max_cost": 0}),
            "max_cost",
        ),
        (
            json!({"terrain": t, "task": "reachability", "isochrones": [5, -1]}),
            "isochrones[1]",
        ),
        (
            json!({"terrain": t, "task": "reachability", "start": cell(1, 1), "sources": [cell(2, 2)]}),
            "sources",
        ),
        (
            json!({"terrain": t, "task": "reachability", "sources": [cell(1, 1), cell(99, 1)]}),
            "sources[1]",
        ),
        (
            json!({"terrain": t, "task": "matrix", "sources": [cell(1, 1)]}),
            "targets",
        ),
        (
            json!({"terrain": t, "task": "matrix", "sources": [cell(1, 1)], "targets": [cell(2, 2), cell(28, 28)]}),
            "targets[1]",
        ),
        (
            json!({"terrain": t, "task": "matrix", "sources": [cell(1, 1)], "targets": [cell(2, 2)], "simulate": true}),
            "simulate",
        ),
        (
            json!({"terrain": t, "task": "reachability", "planner": {"algorithm": "rrt"}}),
            "planner.algorithm",
        ),
        (json!({"terrain": t, "max_cost": 5}), "max_cost"),
    ];
    for (job, field) in cases {
        let res = app.post_json("/v1/jobs", &job).await;
        let status = res.status().as_u16();
        let out: Value = res.json().await.unwrap();
        assert_eq!(status, 422, "{field}: {out}");
        assert!(
            out["errors"]
                .as_array()
                .unwrap()
                .iter()
                .any(|e| e["field"] == field),
            "expected {field}: {out}"
        );
    }
    // /path wants a finished reachability job and one target.
    let (path_job, _) = finished(&app, json!({"terrain": t})).await;
    let res = app.get(&format!("{path_job}/path?row=1&col=1")).await;
    assert_eq!(res.status(), 409);
    let (loc, _) = finished(&app, json!({"terrain": t, "task": "reachability"})).await;
    for (query, field) in [
        ("row=1", "col"),
        ("", "row"),
        ("row=a&col=1", "row"),
        ("row=1&col=1&x=1&y=1", "row"),
    ] {
        let res = app.get(&format!("{loc}/path?{query}")).await;
        assert_eq!(res.status(), 422, "{query}");
        let v: Value = res.json().await.unwrap();
        assert_eq!(v["errors"][0]["field"], field, "{query}: {v}");
    }
}

#[tokio::test]
async fn big_jobs_are_refused_up_front_and_running_ones_show_progress_and_cancel() {
    let mut settings = rover_planner::config::Settings::for_tests();
    settings.service.max_job_memory = 16 << 20;
    let app = common::spawn_app_with(settings).await;
    let big = |n: usize| {
        json!({"terrain": {"generator": "fractal", "rows": n, "cols": n, "cell_size": 0.5, "seed": 7},
               "task": "reachability"})
    };
    // 1024^2 cells at 38 B a cell is over 16 MiB.
    let res = app.post_json("/v1/jobs", &big(1024)).await;
    assert_eq!(res.status(), 413);
    let v: Value = res.json().await.unwrap();
    assert!(
        v["type"].as_str().unwrap().ends_with("job-too-large"),
        "{v}"
    );
    assert_eq!(v["errors"][0]["field"], "terrain");
    // 640^2 fits; while it runs its view counts the cells expanded; a DELETE ends it.
    let res = app.post_json("/v1/jobs", &big(640)).await;
    assert_eq!(res.status(), 202);
    let location = res.headers()["location"].to_str().unwrap().to_string();
    let mut seen = 0;
    for _ in 0..2000 {
        let v: Value = app.get(&location).await.json().await.unwrap();
        if v["status"] != "queued" {
            seen = v["progress"]["expanded"].as_u64().unwrap();
            if seen > 0 || v["status"] != "running" {
                break;
            }
        }
        tokio::time::sleep(std::time::Duration::from_millis(2)).await;
    }
    let v: Value = app.get(&location).await.json().await.unwrap();
    if v["status"] == "running" {
        assert!(seen > 0, "no progress while running");
        let res = app.client.delete(app.url(&location)).send().await.unwrap();
        assert!(res.status().is_success());
        let v: Value = res.json().await.unwrap();
        assert!(
            v["status"] != "running" || v["cancel_requested"] == true,
            "{v}"
        );
        let v = app.wait_job(&location).await;
        assert_eq!(v["status"], "cancelled", "{v}");
    }
}
