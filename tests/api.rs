//! End to end over HTTP against a server on port 0.

mod common;

use common::{spawn_app, spawn_app_with};
use rover_planner::config::Settings;
use serde_json::{Value, json};
use std::process::Command;

fn thesis_request() -> Value {
    json!({
        "terrain": {"generator": "thesis"},
        "start": {"row": 0, "col": 0},
        "goal": {"row": 99, "col": 99},
        "constraints": {"max_slope_deg": 30},
        "cost": {"model": "reference-v1", "normal_weight": 1.0}
    })
}

fn assert_problem(res: &reqwest::Response, status: u16) {
    assert_eq!(res.status().as_u16(), status);
    assert_eq!(
        res.headers()["content-type"].to_str().unwrap(),
        "application/problem+json"
    );
}

#[tokio::test]
async fn submit_poll_and_read_the_thesis_scenario() {
    let app = spawn_app().await;
    let res = app.post_json("/v1/jobs", &thesis_request()).await;
    assert_eq!(res.status().as_u16(), 202);
    let location = res.headers()["location"].to_str().unwrap().to_string();
    let body: Value = res.json().await.unwrap();
    // A fast worker may already have picked it up.
    assert!(["queued", "running", "succeeded"].contains(&body["status"].as_str().unwrap()));
    assert_eq!(
        location,
        format!("/v1/jobs/{}", body["id"].as_str().unwrap())
    );

    let job = app.wait_job(&location).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    let result = &job["result"];
    let wps = result["waypoints"].as_array().unwrap();
    assert_eq!(wps.len(), 30);
    for w in wps {
        assert!(w["slope_deg"].as_f64().unwrap() <= 30.0 + 1e-9);
        for k in ["x", "y", "z", "heading_deg"] {
            assert!(w[k].is_number(), "{k} missing in {w}");
        }
    }
    let cells = result["path"]["cells"].as_array().unwrap();
    assert_eq!(cells.first().unwrap(), &json!([0, 0]));
    assert_eq!(cells.last().unwrap(), &json!([99, 99]));
    assert_eq!(result["path"]["optimal"], true);
    assert!(
        result["path"]["cost"].as_f64().unwrap() >= result["path"]["length_m"].as_f64().unwrap()
    );
    assert!(result["stats"]["expanded"].as_u64().unwrap() > 0);
}

#[tokio::test]
async fn http_and_the_plan_command_agree() {
    let app = spawn_app().await;
    let res = app.post_json("/v1/jobs", &thesis_request()).await;
    let location = res.headers()["location"].to_str().unwrap().to_string();
    let job = app.wait_job(&location).await;
    let mut http = job["result"].clone();

    let dir = std::env::temp_dir().join(format!("rp-plan-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("thesis.json");
    std::fs::write(&file, thesis_request().to_string()).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_rover-planner"))
        .args(["plan", "--request", file.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut cli: Value = serde_json::from_slice(&out.stdout).unwrap();
    // Timing is the only field allowed to differ.
    http["stats"]["plan_ms"] = json!(0);
    cli["stats"]["plan_ms"] = json!(0);
    assert_eq!(http, cli);
}

#[tokio::test]
async fn an_endpoint_that_breaks_a_limit_is_a_422_naming_it() {
    let app = spawn_app().await;
    let mut req = thesis_request();
    req["constraints"]["max_slope_deg"] = json!(5);
    let res = app.post_json("/v1/jobs", &req).await;
    assert_problem(&res, 422);
    let p: Value = res.json().await.unwrap();
    let detail = p["detail"].as_str().unwrap();
    assert!(
        detail.contains("start (0,0) has slope") && detail.contains("> max_slope_deg 5"),
        "{detail}"
    );
    assert_eq!(p["errors"][0]["field"], "start");

    let mut req = thesis_request();
    req["goal"] = json!({"row": 100, "col": 3});
    let res = app.post_json("/v1/jobs", &req).await;
    assert_problem(&res, 422);
    let p: Value = res.json().await.unwrap();
    assert!(
        p["detail"].as_str().unwrap().contains("outside the grid"),
        "{p}"
    );

    let mut req = thesis_request();
    req["planner"] = json!({"connectivity": 6});
    let res = app.post_json("/v1/jobs", &req).await;
    assert_problem(&res, 422);
    let p: Value = res.json().await.unwrap();
    assert_eq!(p["errors"][0]["field"], "planner.connectivity");
}

#[tokio::test]
async fn malformed_and_mistyped_bodies_get_problems() {
    let app = spawn_app().await;
    let res = app
        .client
        .post(app.url("/v1/jobs"))
        .header("content-type", "application/json")
        .body("{\"terrain\": ")
        .send()
        .await
        .unwrap();
    assert_problem(&res, 400);
    let res = app
        .client
        .post(app.url("/v1/jobs"))
        .header("content-type", "text/plain")
        .body(thesis_request().to_string())
        .send()
        .await
        .unwrap();
    assert_problem(&res, 415);
    let res = app
        .get("/v1/jobs/00000000-0000-4000-8000-000000000000")
        .await;
    assert_problem(&res, 404);
    let res = app.get("/v1/jobs/not-a-uuid").await;
    assert_problem(&res, 404);
    // The server still answers.
    assert_eq!(app.get("/healthz").await.status().as_u16(), 200);
}

#[tokio::test]
async fn unreachable_goal_is_a_failed_job_of_type_no_path() {
    let app = spawn_app().await;
    // A ring of missing cells around the goal.
    let (rows, cols) = (7usize, 7usize);
    let mut heights = vec![json!(0.0); rows * cols];
    for r in 3..7 {
        for c in 3..7 {
            if r == 3 || c == 3 {
                heights[r * cols + c] = Value::Null;
            }
        }
    }
    let req = json!({
        "terrain": {"rows": rows, "cols": cols, "cell_size": 1.0, "heights": heights},
        "goal": {"row": 6, "col": 6}
    });
    let res = app.post_json("/v1/jobs", &req).await;
    assert_eq!(res.status().as_u16(), 202);
    let location = res.headers()["location"].to_str().unwrap().to_string();
    let job = app.wait_job(&location).await;
    assert_eq!(job["status"], "failed");
    assert!(
        job["error"]["type"].as_str().unwrap().ends_with("no-path"),
        "{job}"
    );
}

#[tokio::test]
async fn a_full_queue_answers_429_with_retry_after() {
    let settings = Settings {
        service: rover_planner::jobs::ServiceConfig {
            workers: 1,
            queue_capacity: 1,
            ..Settings::for_tests().service
        },
        ..Settings::for_tests()
    };
    let app = spawn_app_with(settings).await;
    // A large flat terrain stored once, so that submitting is cheap and running is not.
    let res = app
        .post_json(
            "/v1/terrains",
            &json!({"generator": "plane", "rows": 1200, "cols": 1200}),
        )
        .await;
    assert_eq!(res.status().as_u16(), 201);
    let id = res.json::<Value>().await.unwrap()["id"]
        .as_str()
        .unwrap()
        .to_string();
    let job = json!({"terrain": {"id": id}, "planner": {"algorithm": "dijkstra"}});

    let mut accepted = Vec::new();
    let mut saw_429 = false;
    for _ in 0..6 {
        let res = app.post_json("/v1/jobs", &job).await;
        match res.status().as_u16() {
            202 => accepted.push(res.headers()["location"].to_str().unwrap().to_string()),
            429 => {
                let retry: u64 = res.headers()["retry-after"]
                    .to_str()
                    .unwrap()
                    .parse()
                    .unwrap();
                assert!(retry >= 1);
                assert_problem(&res, 429);
                let p: Value = res.json().await.unwrap();
                assert!(p["type"].as_str().unwrap().ends_with("queue-full"));
                saw_429 = true;
            }
            s => panic!("unexpected status {s}"),
        }
    }
    assert!(
        saw_429,
        "six quick submissions to a queue of one never got a 429"
    );
    assert!(!accepted.is_empty());
    // Cancel what was accepted: queued ones at once, the running one within its search.
    for loc in &accepted {
        let res = app.client.delete(app.url(loc)).send().await.unwrap();
        assert_eq!(res.status().as_u16(), 200);
        // A job still running says at once that it was asked to stop.
        let v: Value = res.json().await.unwrap();
        if v["status"] == "running" {
            assert_eq!(v["cancel_requested"], true, "{v}");
        } else {
            assert!(v.get("cancel_requested").is_none(), "{v}");
        }
    }
    for loc in &accepted {
        let job = app.wait_job(loc).await;
        assert!(
            ["cancelled", "succeeded"].contains(&job["status"].as_str().unwrap()),
            "{job}"
        );
    }
}

#[tokio::test]
async fn terrains_are_stored_by_content() {
    let app = spawn_app().await;
    let body = json!({"generator": "thesis", "rows": 50, "cols": 50});
    let a = app.post_json("/v1/terrains", &body).await;
    assert_eq!(a.status().as_u16(), 201);
    let a: Value = a.json().await.unwrap();
    let b = app.post_json("/v1/terrains", &body).await;
    assert_eq!(b.status().as_u16(), 200);
    let b: Value = b.json().await.unwrap();
    assert_eq!(a["id"], b["id"]);
    assert_eq!(a["rows"], 50);
    let got: Value = app
        .get(&format!("/v1/terrains/{}", a["id"].as_str().unwrap()))
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(got, a);
    let res = app
        .post_json("/v1/terrains", &json!({"generator": "thesis", "rows": 0}))
        .await;
    assert_problem(&res, 422);
}
