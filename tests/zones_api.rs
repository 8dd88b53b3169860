//! Zones through the API: a keep-out across the thesis scenario's optimal path
//! moves the path out of it, on a stored terrain and an inline one alike; bad
//! geometry names its ring and vertex; a keep-out wall is named in the no-path
//! explanation; lon/lat keep-outs on a map.

mod common;
mod gis_support;
mod terrain_support;

use common::{TestApp, spawn_app};
use serde_json::{Value, json};

async fn plan(app: &TestApp, job: Value) -> (u16, Value) {
    let res = app.post_json("/v1/plan", &job).await;
    (res.status().as_u16(), res.json().await.unwrap())
}

fn square(cx: f64, cy: f64, h: f64) -> Value {
    json!({"type": "Polygon", "coordinates": [[
        [cx - h, cy - h], [cx + h, cy - h], [cx + h, cy + h], [cx - h, cy + h], [cx - h, cy - h]
    ]]})
}

fn inside(p: &Value, cx: f64, cy: f64, h: f64) -> bool {
    let (x, y) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
    (x - cx).abs() <= h && (y - cy).abs() <= h
}

/// The arc length at which a polyline first enters the square (Liang-Barsky
/// clipping per segment, from the test's own geometry).
fn entry_arc_length(pts: &[Value], cx: f64, cy: f64, h: f64) -> f64 {
    let xy = |p: &Value| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
    let mut s = 0.0;
    for w in pts.windows(2) {
        let ((x0, y0), (x1, y1)) = (xy(&w[0]), xy(&w[1]));
        let (dx, dy) = (x1 - x0, y1 - y0);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        let mut ok = true;
        for (p, q) in [
            (-dx, x0 - (cx - h)),
            (dx, cx + h - x0),
            (-dy, y0 - (cy - h)),
            (dy, cy + h - y0),
        ] {
            if p == 0.0 {
                ok &= q >= 0.0;
            } else {
                let r = q / p;
                if p < 0.0 {
                    t0 = t0.max(r)
                } else {
                    t1 = t1.min(r)
                }
            }
        }
        let len = (dx * dx + dy * dy).sqrt();
        if ok && t0 <= t1 {
            return s + t0 * len;
        }
        s += len;
    }
    panic!("the path never enters the square");
}

#[tokio::test]
async fn a_keep_out_across_the_thesis_path_moves_it_on_stored_and_inline_terrains() {
    let app = spawn_app().await;
    let res = app
        .post_json("/v1/terrains", &json!({"generator": "thesis"}))
        .await;
    let id = res.json::<Value>().await.unwrap()["id"]
        .as_str()
        .unwrap()
        .to_string();
    let ends = json!({"start": {"row": 0, "col": 0}, "goal": {"row": 99, "col": 99}});
    let job = |terrain: Value, constraints: Value| {
        let mut j = ends.clone();
        j["terrain"] = terrain;
        j["constraints"] = constraints;
        j
    };
    let (status, free) = plan(&app, job(json!({"id": id}), json!({"max_slope_deg": 30}))).await;
    assert_eq!(status, 200, "{free}");
    let pts = free["result"]["path"]["points"].as_array().unwrap().clone();
    let mid = &pts[pts.len() / 2];
    let (cx, cy, h) = (mid[0].as_f64().unwrap(), mid[1].as_f64().unwrap(), 3.0);
    let fenced = json!({"max_slope_deg": 30, "keep_out": [square(cx, cy, h)]});
    let mut costs = Vec::new();
    for terrain in [json!({"id": id}), json!({"generator": "thesis"})] {
        let (status, v) = plan(&app, job(terrain, fenced.clone())).await;
        assert_eq!(status, 200, "{v}");
        let path = &v["result"]["path"];
        assert!(
            !path["points"]
                .as_array()
                .unwrap()
                .iter()
                .any(|p| inside(p, cx, cy, h)),
            "the path enters the keep-out"
        );
        costs.push(path["cost"].as_f64().unwrap());
    }
    assert_eq!(costs[0], costs[1], "stored and inline terrains plan alike");
    // Yesterday's path against today's keep-out: one violation, where it enters.
    let check = |path: &Vec<Value>| {
        json!({"terrain": {"id": id}, "path": path.iter().map(|p| json!([p[0], p[1]])).collect::<Vec<_>>(),
               "constraints": fenced.clone()})
    };
    let res = app.post_json("/v1/validate", &check(&pts)).await;
    assert_eq!(res.status().as_u16(), 200);
    let report: Value = res.json().await.unwrap();
    assert_eq!(report["valid"], false, "{report}");
    let v: Vec<&Value> = report["violations"].as_array().unwrap().iter().collect();
    assert_eq!(v.len(), 1, "{report}");
    assert_eq!(v[0]["code"], "keep-out");
    let entry = entry_arc_length(&pts, cx, cy, h);
    let s_m = v[0]["s_m"].as_f64().unwrap();
    // Sampled every quarter cell (0.125 m on the thesis terrain).
    assert!(
        s_m >= entry - 1e-9 && s_m - entry <= 0.125 + 1e-9,
        "reported {s_m} m, enters at {entry} m"
    );
    eprintln!(
        "keep-out entered at {entry:.4} m along the old path; /v1/validate reports {s_m:.4} m"
    );
    // The path planned around it passes every check.
    let (_, v) = plan(&app, job(json!({"id": id}), fenced.clone())).await;
    let around = v["result"]["path"]["points"].as_array().unwrap().clone();
    let report: Value = app
        .post_json("/v1/validate", &check(&around))
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(report["valid"], true, "{report}");
    assert!(costs[0] > free["result"]["path"]["cost"].as_f64().unwrap());
    // A penalty zone on the same square: the path leaves it or pays for it.
    let zoned = json!({"max_slope_deg": 30});
    let mut j = job(json!({"id": id}), zoned);
    j["cost"] = json!({"zones": [{"geometry": square(cx, cy, h), "factor": 50}]});
    let (status, v) = plan(&app, j).await;
    assert_eq!(status, 200, "{v}");
    assert!(
        v["result"]["path"]["cost"].as_f64().unwrap()
            >= free["result"]["path"]["cost"].as_f64().unwrap()
    );
}

#[tokio::test]
async fn bad_geometry_walls_clearance_and_other_planners_are_explained() {
    let app = spawn_app().await;
    let base = |constraints: Value| {
        json!({"terrain": {"generator": "plane", "rows": 40, "cols": 40},
               "start": {"row": 2, "col": 2}, "goal": {"row": 37, "col": 37},
               "constraints": constraints})
    };
    let bow = json!({"type": "Polygon", "coordinates": [[[0,0],[10,10],[10,0],[0,10],[0,0]]]});
    let (status, p) = plan(
        &app,
        base(json!({"keep_out": [square(5.0, 5.0, 1.0), bow]})),
    )
    .await;
    assert_eq!(status, 422, "{p}");
    assert_eq!(p["errors"][0]["field"], "constraints.keep_out[1]");
    assert!(
        p["errors"][0]["message"]
            .as_str()
            .unwrap()
            .contains("ring 0: crosses itself"),
        "{p}"
    );
    // A wall across the whole plane (40 cells over the default 50 m).
    let wall = json!({"type": "Polygon", "coordinates": [[[-1,9],[60,9],[60,11],[-1,11],[-1,9]]]});
    let (status, v) = plan(&app, base(json!({"keep_out": [wall]}))).await;
    assert_eq!(status, 200, "{v}");
    assert_eq!(v["status"], "failed", "{v}");
    let detail = v["error"]["detail"].as_str().unwrap();
    assert!(detail.contains("into keep-outs"), "{detail}");
    // Clearance that swallows the start, named.
    // The start is cell (2, 2) at (2.56, 2.56) m; its east neighbour, 1.28 m off, is fenced.
    let hole = json!({"type": "Polygon", "coordinates": [[[3.5,2.2],[4.2,2.2],[4.2,2.9],[3.5,2.9],[3.5,2.2]]]});
    let (status, p) = plan(&app, base(json!({"keep_out": [hole], "clearance_m": 1.5}))).await;
    assert_eq!(status, 422, "{p}");
    assert_eq!(p["errors"][0]["field"], "start", "{p}");
    // Path checks refuse what they cannot place.
    for (body, field) in [
        (
            json!({"terrain": {"generator": "plane"}, "path": [[1.0, 1.0]]}),
            "path",
        ),
        (
            json!({"terrain": {"generator": "plane"}, "path": [{"lon": 1.0, "lat": 2.0}, [3.0, 3.0]]}),
            "path[0]",
        ),
        (
            json!({"terrain": {"generator": "plane"}, "path": [[1.0, 1.0], "x"]}),
            "path[1]",
        ),
    ] {
        let res = app.post_json("/v1/validate", &body).await;
        assert_eq!(res.status().as_u16(), 422);
        let p: Value = res.json().await.unwrap();
        assert!(
            p["errors"][0]["field"].as_str().unwrap().starts_with(field),
            "{p}"
        );
    }
    // Off the terrain, and over a step.
    let body = json!({"terrain": {"generator": "plane", "rows": 40, "cols": 40},
                      "path": [[10.0, 10.0], [70.0, 10.0]]});
    let report: Value = app
        .post_json("/v1/validate", &body)
        .await
        .json()
        .await
        .unwrap();
    let off = &report["violations"][0];
    assert_eq!(off["code"], "off-terrain", "{report}");
    // The grid's last centre is at 50 m; the nearest cell changes half a cell beyond.
    let s_off = off["s_m"].as_f64().unwrap();
    assert!((40.0..41.0).contains(&s_off), "{report}");
    // The other planner families apply zones too (they used to refuse them).
    for planner in [
        json!({"algorithm": "rrt-star", "seed": 1}),
        json!({"algorithm": "hybrid-astar"}),
    ] {
        let mut j = base(json!({"keep_out": [square(5.0, 5.0, 1.0)]}));
        j["planner"] = planner.clone();
        let (status, p) = plan(&app, j).await;
        assert_eq!(status, 200, "{p}");
        let points = p["result"]["path"]["points"].as_array().unwrap();
        assert!(
            !points.iter().any(|q| inside(q, 5.0, 5.0, 1.0)),
            "{planner}: {p}"
        );
    }
}

#[tokio::test]
async fn keep_outs_in_lon_lat_on_a_map() {
    let app = spawn_app().await;
    let res = app
        .client
        .post(app.url("/v1/terrains"))
        .header("content-type", "image/tiff")
        .body(terrain_support::real("lidar_dem.tif"))
        .send()
        .await
        .unwrap();
    let id = res.json::<Value>().await.unwrap()["id"]
        .as_str()
        .unwrap()
        .to_string();
    let pts = gis_support::fixture_json("reference_points.json")["utm15n"]["points"].clone();
    let (sw, ne, c) = (&pts[2], &pts[1], &pts[4]);
    let f = |v: &Value| v.as_f64().unwrap();
    let h = 0.0004; // degrees, ~30 m
    let fence = json!({"type": "Polygon", "coordinates": [[
        [f(&c["lon"]) - h, f(&c["lat"]) - h], [f(&c["lon"]) + h, f(&c["lat"]) - h],
        [f(&c["lon"]) + h, f(&c["lat"]) + h], [f(&c["lon"]) - h, f(&c["lat"]) + h],
        [f(&c["lon"]) - h, f(&c["lat"]) - h]]]});
    let job = json!({"terrain": {"id": id},
        "start": {"lon": sw["lon"], "lat": sw["lat"]}, "goal": {"lon": ne["lon"], "lat": ne["lat"]},
        "constraints": {"max_slope_deg": 45, "keep_out": [fence], "frame": "lonlat"}});
    let (status, v) = plan(&app, job.clone()).await;
    assert_eq!(status, 200, "{v}");
    assert_eq!(v["status"], "succeeded", "{v}");
    // The centre cell lies inside the fence: the path keeps ~30 m away from it.
    let (cx, cy) = (f(&c["x"]), f(&c["y"]));
    for p in v["result"]["path"]["points"].as_array().unwrap() {
        let d = ((f(&p[0]) - cx).powi(2) + (f(&p[1]) - cy).powi(2)).sqrt();
        assert!(d > 20.0, "path point {p} is {d} m from the fenced centre");
    }
    // The same fence without `frame` is far off the terrain: refused, and says why.
    let mut j = job;
    j["constraints"]["frame"] = Value::Null;
    let (status, p) = plan(&app, j).await;
    assert_eq!(status, 422, "{p}");
    assert!(p.to_string().contains("far off the terrain"), "{p}");
}
