//! `hybrid-astar` over HTTP: the request and result JSON of issue 6, and its errors.

mod common;

use common::spawn_app;
use serde_json::{Value, json};

fn request(planner: Value) -> Value {
    json!({
        "terrain": {"generator": "thesis"},
        "start": {"row": 5, "col": 5},
        "goal": {"x": 45.0, "y": 46.0},
        "planner": planner,
        "waypoints": 12
    })
}

async fn run(app: &common::TestApp, body: &Value) -> Value {
    let res = app.post_json("/v1/jobs", body).await;
    assert_eq!(res.status().as_u16(), 202, "{}", res.text().await.unwrap());
    let location = res.headers()["location"].to_str().unwrap().to_string();
    app.wait_job(&location).await
}

async fn rejected(app: &common::TestApp, body: &Value) -> Vec<String> {
    let res = app.post_json("/v1/jobs", body).await;
    assert_eq!(res.status().as_u16(), 422);
    let p: Value = res.json().await.unwrap();
    p["errors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["field"].as_str().unwrap().to_string())
        .collect()
}

#[tokio::test]
async fn a_hybrid_job_returns_poses_and_the_common_table() {
    let app = spawn_app().await;
    let body = request(json!({
        "algorithm": "hybrid-astar",
        "min_turning_radius_m": 1.0,
        "heading_bins": 72,
        "allow_reverse": true,
        "allow_point_turn": false,
        "start_heading_deg": 45,
        "goal_heading_deg": 90,
        "goal_heading": "bidirectional"
    }));
    let job = run(&app, &body).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    let r = &job["result"];
    assert_eq!(r["stats"]["algorithm"], "hybrid-astar");
    // Grid-only fields are absent for an SE(2) path.
    assert!(r["path"].get("cells").is_none(), "{r}");
    assert!(r["stats"].get("connectivity").is_none(), "{r}");
    assert!(r["path"]["cost"].as_f64().unwrap() > 0.0);
    assert_eq!(r["path"]["optimal"], false);
    let points = r["path"]["points"].as_array().unwrap();
    assert!(points.len() > 50);
    assert_eq!(r["waypoints"].as_array().unwrap().len(), 12);
    let poses = r["poses"].as_array().unwrap();
    for p in poses {
        for k in [
            "x",
            "y",
            "z",
            "heading_deg",
            "curvature",
            "s_m",
            "pitch_deg",
            "roll_deg",
        ] {
            assert!(p[k].is_number(), "{k} missing in {p}");
        }
        assert!(p["curvature"].as_f64().unwrap().abs() <= 1.0 + 1e-12);
        assert!(
            ["forward", "reverse", "turn-in-place"].contains(&p["direction"].as_str().unwrap())
        );
    }
    assert_eq!(poses[0]["heading_deg"].as_f64().unwrap(), 45.0);
    let last = poses.last().unwrap();
    let h = last["heading_deg"].as_f64().unwrap();
    assert!(
        (h - 90.0).abs() <= 2.5 + 1e-9 || (h - 270.0).abs() <= 2.5 + 1e-9,
        "{h}"
    );
    assert_eq!(r["hybrid"]["heading_bins"], 72);
    assert_eq!(r["hybrid"]["min_turning_radius_m"], 1.0);

    // The same request again: the same path, now with the cached heuristic.
    let again = run(&app, &body).await;
    let r2 = &again["result"];
    assert_eq!(r2["path"], r["path"]);
    assert_eq!(r2["poses"], r["poses"]);
    assert_eq!(r2["hybrid"]["heuristic_cache"], "hit");

    // A grid job's result has no SE(2) fields at all.
    let grid = run(&app, &request(json!({"algorithm": "astar"}))).await;
    assert!(grid["result"].get("poses").is_none() && grid["result"].get("hybrid").is_none());
}

#[tokio::test]
async fn bad_hybrid_parameters_are_422s_naming_the_field() {
    let app = spawn_app().await;
    for (planner, constraints, field) in [
        (
            json!({"min_turning_radius_m": -1}),
            json!({}),
            "planner.min_turning_radius_m",
        ),
        (
            json!({"min_turning_radius_m": 0}),
            json!({}),
            "planner.min_turning_radius_m",
        ),
        (
            json!({"heading_bins": 2}),
            json!({}),
            "planner.heading_bins",
        ),
        (
            json!({"heading_bins": 100000}),
            json!({}),
            "planner.heading_bins",
        ),
        (
            json!({"goal_heading": "forward"}),
            json!({}),
            "planner.goal_heading_deg",
        ),
        (
            json!({"goal_heading": "any", "goal_heading_deg": 3}),
            json!({}),
            "planner.goal_heading_deg",
        ),
        (
            json!({"goal_heading_tolerance_deg": 200}),
            json!({}),
            "planner.goal_heading_tolerance_deg",
        ),
        (
            json!({"goal_tolerance_m": -0.1}),
            json!({}),
            "planner.goal_tolerance_m",
        ),
        (
            json!({"non_straight_penalty": 0.5}),
            json!({}),
            "planner.non_straight_penalty",
        ),
        (
            json!({"reverse_penalty": 0.9}),
            json!({}),
            "planner.reverse_penalty",
        ),
        (
            json!({"change_penalty": -1}),
            json!({}),
            "planner.change_penalty",
        ),
        (
            json!({"point_turn_penalty": -1}),
            json!({}),
            "planner.point_turn_penalty",
        ),
        (
            json!({"analytic_expansion_ratio": 0}),
            json!({}),
            "planner.analytic_expansion_ratio",
        ),
        (
            json!({"analytic_expansion_max_length_m": -3}),
            json!({}),
            "planner.analytic_expansion_max_length_m",
        ),
        (
            json!({"start_heading_deg": 1e300}),
            json!({}),
            "planner.start_heading_deg",
        ),
        (
            json!({}),
            json!({"max_roll_deg": 120}),
            "constraints.max_roll_deg",
        ),
        (
            json!({}),
            json!({"max_pitch_deg": -5}),
            "constraints.max_pitch_deg",
        ),
    ] {
        let mut p = planner.clone();
        p["algorithm"] = json!("hybrid-astar");
        let mut body = request(p);
        body["constraints"] = constraints;
        let fields = rejected(&app, &body).await;
        assert!(
            fields.contains(&field.to_string()),
            "{planner} -> {fields:?}"
        );
    }
    // A mistyped value is named by the decoder.
    let fields = rejected(
        &app,
        &request(json!({"algorithm": "hybrid-astar", "allow_reverse": "yes"})),
    )
    .await;
    assert_eq!(fields, ["planner.allow_reverse"]);
    // Hybrid-only parameters on another algorithm are refused, not ignored.
    let fields = rejected(
        &app,
        &request(json!({"algorithm": "astar", "heading_bins": 72})),
    )
    .await;
    assert_eq!(fields, ["planner.heading_bins"]);
    let mut body = request(json!({"algorithm": "dijkstra"}));
    body["constraints"] = json!({"max_roll_deg": 20});
    assert_eq!(rejected(&app, &body).await, ["constraints.max_roll_deg"]);
}

#[tokio::test]
async fn a_start_pose_that_breaks_the_roll_limit_is_named() {
    let app = spawn_app().await;
    // A plane tilted 20 deg up to the north: facing east the rover rolls 20 deg.
    let body = json!({
        "terrain": {"generator": "plane", "rows": 40, "cols": 40, "extent_m": 20, "tilt_y_deg": 20},
        "start": {"row": 10, "col": 10},
        "goal": {"row": 30, "col": 30},
        "planner": {"algorithm": "hybrid-astar", "start_heading_deg": 0},
        "constraints": {"max_roll_deg": 15}
    });
    let res = app.post_json("/v1/jobs", &body).await;
    assert_eq!(res.status().as_u16(), 422);
    let p: Value = res.json().await.unwrap();
    assert_eq!(p["errors"][0]["field"], "start");
    assert!(p["detail"].as_str().unwrap().contains("roll 20.0"), "{p}");
    // Facing up the slope it is fine.
    let mut ok = body.clone();
    ok["planner"]["start_heading_deg"] = json!(90);
    let job = run(&app, &ok).await;
    assert_eq!(job["status"], "succeeded", "{job}");
}
