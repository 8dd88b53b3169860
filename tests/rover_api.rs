//! The rover simulation inside a planning job, over HTTP and through `plan`.

mod common;

use common::spawn_app;
use serde_json::{Value, json};
use std::process::Command;

fn request(simulate: Value) -> Value {
    json!({
        "terrain": {"generator": "thesis"},
        "start": {"row": 0, "col": 0},
        "goal": {"row": 99, "col": 99},
        "simulate": simulate
    })
}

#[tokio::test]
async fn a_job_with_simulate_returns_the_simulation_and_the_cli_agrees() {
    let app = spawn_app().await;
    let simulate = json!({
        "rover": {"preset": "open-source-rover", "mass_kg": 15},
        "controller": {"algorithm": "stanley"},
        "max_samples": 20
    });
    let res = app.post_json("/v1/jobs", &request(simulate.clone())).await;
    assert_eq!(res.status().as_u16(), 202);
    let location = res.headers()["location"].to_str().unwrap().to_string();
    let job = app.wait_job(&location).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    let result = &job["result"];
    // The plan is still there, flattened as before.
    assert!(result["path"]["points"].as_array().unwrap().len() > 100);
    let sim = &result["simulation"];
    assert_eq!(
        sim["metrics"]["reached_goal"],
        json!(true),
        "{}",
        sim["metrics"]
    );
    assert_eq!(sim["rover"]["preset"], "open-source-rover");
    assert_eq!(sim["rover"]["mass_kg"], json!(15.0));
    assert_eq!(sim["rover"]["d1"], json!(0.184));
    assert_eq!(sim["controller"]["algorithm"], "stanley");
    assert_eq!(sim["samples"].as_array().unwrap().len(), 20);
    assert!(sim["verdict"]["feasible"].is_boolean());

    let dir = std::env::temp_dir().join(format!("rp-rover-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("sim.json");
    std::fs::write(&file, request(simulate).to_string()).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_rover-planner"))
        .args(["plan", "--request", file.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let cli: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(&cli["simulation"], sim);
}

#[tokio::test]
async fn simulate_false_or_absent_adds_nothing_and_bad_settings_are_named() {
    let app = spawn_app().await;
    let res = app.post_json("/v1/jobs", &request(json!(false))).await;
    let location = res.headers()["location"].to_str().unwrap().to_string();
    let job = app.wait_job(&location).await;
    assert_eq!(job["status"], "succeeded");
    assert!(job["result"].get("simulation").is_none());

    for (simulate, field) in [
        (
            json!({"controller": {"algorithm": "mpc"}}),
            "simulate.controller.algorithm",
        ),
        (
            json!({"rover": {"wheel_radius_m": 0}}),
            "simulate.rover.wheel_radius_m",
        ),
        (json!({"dt": 0.1}), "simulate.dt"),
        (json!("yes"), "simulate"),
    ] {
        let res = app.post_json("/v1/jobs", &request(simulate.clone())).await;
        assert_eq!(res.status().as_u16(), 422, "{simulate}");
        let p: Value = res.json().await.unwrap();
        assert_eq!(p["errors"][0]["field"], field, "{simulate}: {p}");
    }
    // Nothing to drive when start and goal coincide.
    let mut same = request(json!(true));
    same["goal"] = json!({"row": 0, "col": 0});
    let res = app.post_json("/v1/jobs", &same).await;
    assert_eq!(res.status().as_u16(), 422);
}

#[tokio::test]
async fn a_supplied_path_is_driven_by_its_own_endpoint() {
    let app = spawn_app().await;
    // 10 degrees up along +x: pitch 10, and a point in [x, y] form.
    let body = json!({
        "terrain": {"generator": "plane", "tilt_x_deg": 10},
        "path": [[5.0, 20.0, 0.0], [15.0, 20.0], [25.0, 20.0, 3.0]],
        "simulate": {"max_samples": 10}
    });
    let res = app.post_json("/v1/simulate", &body).await;
    assert_eq!(res.status().as_u16(), 200);
    let sim: Value = res.json().await.unwrap();
    assert_eq!(sim["metrics"]["reached_goal"], json!(true), "{sim}");
    let pitch = sim["metrics"]["max_pitch_deg"].as_f64().unwrap();
    assert!((pitch - 10.0).abs() < 1e-6, "{pitch}");
    assert_eq!(sim["samples"].as_array().unwrap().len(), 10);
    assert_eq!(sim["verdict"]["feasible"], json!(true));

    // Without settings: the defaults.
    let res = app
        .post_json(
            "/v1/simulate",
            &json!({"terrain": {"generator": "plane"}, "path": [[1, 1], [4, 1]]}),
        )
        .await;
    assert_eq!(res.status().as_u16(), 200);

    for (body, status, field) in [
        (
            json!({"terrain": {"generator": "plane"}, "path": [[1, 1], [2, 2, 2, 2]]}),
            422,
            "path[1]",
        ),
        (
            json!({"terrain": {"generator": "plane"}, "path": [[1, 1], [80, 1]]}),
            422,
            "path[1]",
        ),
        (
            json!({"terrain": {"generator": "plane"}, "path": [[1, 1], [2, 1]], "simulate": {"dt_s": 5}}),
            422,
            "simulate.dt_s",
        ),
        (
            json!({"terrain": {"generator": "plane"}, "path": [[1, 1]]}),
            422,
            "path",
        ),
    ] {
        let res = app.post_json("/v1/simulate", &body).await;
        assert_eq!(res.status().as_u16(), status, "{body}");
        let p: Value = res.json().await.unwrap();
        assert_eq!(p["errors"][0]["field"], field, "{body}: {p}");
    }
    let res = app
        .post_json(
            "/v1/simulate",
            &json!({"terrain": {"id": "t-000000000000000000000000"}, "path": [[1, 1], [2, 1]]}),
        )
        .await;
    assert_eq!(res.status().as_u16(), 404);
    let doc: Value = app.get("/openapi.json").await.json().await.unwrap();
    assert!(doc["paths"].get("/v1/simulate").is_some());
}
