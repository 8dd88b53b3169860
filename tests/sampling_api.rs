//! The sampling planners through the job request and the HTTP service: names as in
//! `api-contract.md`, result extras, problems naming `planner.<field>`.

mod common;

use rover_planner::jobs::request::{DecodeError, JobRequest};
use rover_planner::jobs::service::{ServiceConfig, run_once};
use serde_json::{Value, json};

fn job(planner: Value) -> Value {
    json!({"terrain": {"generator": "thesis"}, "planner": planner})
}

#[test]
fn every_sampling_algorithm_name_runs_from_json() {
    for name in ["rrt", "rrt-star", "informed-rrt-star", "theta-rrt"] {
        // The thesis's budget. Its turn-limited RRT misses the goal within it for some
        // seeds (7 among them); the thesis's own seed 42 gets there.
        let seed = if name == "rrt" { 42 } else { 7 };
        let body = job(json!({"algorithm": name, "max_iterations": 10000, "seed": seed}));
        let req = JobRequest::from_json(body.to_string().as_bytes()).unwrap();
        let out =
            run_once(&req, &ServiceConfig::default()).unwrap_or_else(|p| panic!("{name}: {p:?}"));
        let v = serde_json::to_value(&out).unwrap();
        let path = &v["path"];
        assert!(path["points"].as_array().unwrap().len() >= 2, "{name}");
        assert!(path["cost"].as_f64().unwrap() >= path["length_m"].as_f64().unwrap());
        // Grid-only fields are absent, not empty, for a sampling planner.
        assert!(path.get("cells").is_none(), "{name}: {path}");
        assert!(v["stats"].get("connectivity").is_none(), "{name}");
        assert_eq!(path["optimal"], false);
        let s = &v["sampling"];
        assert_eq!(s["seed"], seed);
        assert!(s["iterations"].as_u64().unwrap() <= 10000);
        assert!(s["tree_size"].as_u64().unwrap() >= 2);
        assert!(!s["cost_history"].as_array().unwrap().is_empty());
        assert!(s["time_to_first_solution_ms"].is_number());
        assert!(s["rejections"]["slope"].is_u64());
        assert!(s.get("tree").is_none(), "{name}: tree only on request");
        assert_eq!(v["stats"]["algorithm"], name);
        assert_eq!(v["waypoints"].as_array().unwrap().len(), 30);
    }
}

#[test]
fn the_tree_comes_back_on_request() {
    let body = job(json!({"algorithm": "rrt-star", "max_iterations": 1500, "return_tree": true}));
    let req = JobRequest::from_json(body.to_string().as_bytes()).unwrap();
    let v = serde_json::to_value(run_once(&req, &ServiceConfig::default()).unwrap()).unwrap();
    let tree = &v["sampling"]["tree"];
    let (points, parent) = (
        tree["points"].as_array().unwrap(),
        tree["parent"].as_array().unwrap(),
    );
    assert_eq!(
        points.len() as u64,
        v["sampling"]["tree_size"].as_u64().unwrap()
    );
    assert_eq!(points.len(), parent.len());
    assert!(parent[0].is_null());
    assert!(
        parent[1..]
            .iter()
            .all(|p| (p.as_u64().unwrap() as usize) < points.len())
    );
}

#[test]
fn bad_planner_fields_are_named() {
    for (field, value) in [
        ("goal_bias", json!(2)),
        ("step_size_m", json!(-1)),
        ("max_turn_deg", json!(400)),
        ("max_height_step_m", json!(-0.5)),
        ("min_turning_radius_m", json!(-1)),
        ("goal_tolerance_m", json!(0)),
    ] {
        let mut planner = json!({"algorithm": "rrt"});
        planner[field] = value;
        let e = JobRequest::from_json(job(planner).to_string().as_bytes()).unwrap_err();
        let DecodeError::Invalid(errs) = e else {
            panic!("{e:?}")
        };
        assert_eq!(errs[0].field, format!("planner.{field}"));
    }
    // Unknown algorithm names are refused too.
    assert!(
        JobRequest::from_json(
            job(json!({"algorithm": "rrt-connect"}))
                .to_string()
                .as_bytes()
        )
        .is_err()
    );
}

#[tokio::test]
async fn a_sampling_job_over_http_and_a_failure_that_names_the_limit() {
    let app = common::spawn_app().await;
    let res = app
        .post_json(
            "/v1/jobs",
            &job(json!({"algorithm": "informed-rrt-star", "max_iterations": 2000})),
        )
        .await;
    assert_eq!(res.status().as_u16(), 202);
    let loc = res.headers()["location"].to_str().unwrap().to_string();
    let done = app.wait_job(&loc).await;
    assert_eq!(done["status"], "succeeded", "{done}");
    assert_eq!(done["result"]["sampling"]["iterations"], 2000);
    assert_eq!(done["progress"]["expanded"], 2000);

    // A 30 m wall of missing cells across a small grid: the budget runs out (a
    // sampling planner proves nothing about no path), and the problem says which
    // limit refused the extensions.
    let (rows, cols) = (30usize, 30usize);
    let heights: Vec<Value> = (0..rows * cols)
        .map(|i| {
            if i / cols == 15 {
                Value::Null
            } else {
                json!(0.0)
            }
        })
        .collect();
    let body = json!({
        "terrain": {"rows": rows, "cols": cols, "cell_size": 1.0, "heights": heights},
        "planner": {"algorithm": "rrt", "max_iterations": 1000, "max_turn_deg": 180}
    });
    let res = app.post_json("/v1/jobs", &body).await;
    assert_eq!(res.status().as_u16(), 202, "{}", res.text().await.unwrap());
    let loc = res.headers()["location"].to_str().unwrap().to_string();
    let done = app.wait_job(&loc).await;
    assert_eq!(done["status"], "failed");
    let err = &done["error"];
    assert!(
        err["type"].as_str().unwrap().ends_with("budget-exhausted"),
        "{err}"
    );
    assert!(
        err["detail"].as_str().unwrap().contains("missing cells"),
        "{err}"
    );
}
