//! The bad-input matrix: every case gets the expected 4xx problem+json naming the
//! field, and the server answers the next request.

mod common;

use serde_json::{Value, json};

struct Case {
    name: &'static str,
    path: &'static str,
    content_type: &'static str,
    body: Vec<u8>,
    status: u16,
    /// A substring the problem's `detail` or an `errors[].field` must contain.
    mentions: &'static str,
}

fn j(v: Value) -> Vec<u8> {
    v.to_string().into_bytes()
}

fn with(field: &str, value: Value) -> Vec<u8> {
    let mut base = json!({"terrain": {"generator": "thesis", "rows": 30, "cols": 30}});
    let mut cur = &mut base;
    let parts: Vec<&str> = field.split('.').collect();
    for p in &parts[..parts.len() - 1] {
        if cur.get(*p).is_none() {
            cur[*p] = json!({});
        }
        cur = &mut cur[*p];
    }
    cur[parts[parts.len() - 1]] = value;
    j(base)
}

fn cases() -> Vec<Case> {
    let c = |name, body, status, mentions| Case {
        name,
        path: "/v1/jobs",
        content_type: "application/json",
        body,
        status,
        mentions,
    };
    let grid = |rows: Value, cols: Value, cell: Value, heights: Value| {
        j(json!({"terrain": {"rows": rows, "cols": cols, "cell_size": cell, "heights": heights}}))
    };
    vec![
        c("empty body", vec![], 400, ""),
        c(
            "truncated JSON",
            b"{\"terrain\": {\"generator\": \"thes".to_vec(),
            400,
            "ends early",
        ),
        c("not JSON", b"hello".to_vec(), 400, ""),
        c("JSON array", j(json!([1, 2, 3])), 422, ""),
        c("JSON string", j(json!("thesis")), 422, ""),
        c("null", b"null".to_vec(), 422, ""),
        c(
            "missing terrain",
            j(json!({"start": {"row": 0, "col": 0}})),
            422,
            "terrain",
        ),
        c(
            "terrain is a number",
            j(json!({"terrain": 5})),
            422,
            "terrain",
        ),
        c(
            "unknown top-level field",
            with("colour", json!("red")),
            422,
            "colour",
        ),
        c(
            "unknown generator",
            j(json!({"terrain": {"generator": "moon"}})),
            422,
            "terrain.generator",
        ),
        c(
            "unknown generator parameter",
            j(json!({"terrain": {"generator": "thesis", "bumpiness": 3}})),
            422,
            "bumpiness",
        ),
        c(
            "generator rows wrong type",
            j(json!({"terrain": {"generator": "thesis", "rows": "many"}})),
            422,
            "terrain.rows",
        ),
        c(
            "generator rows negative",
            j(json!({"terrain": {"generator": "thesis", "rows": -4}})),
            422,
            "terrain.rows",
        ),
        c(
            "generator absurd size",
            j(
                json!({"terrain": {"generator": "plane", "rows": 1_000_000_000u64, "cols": 1_000_000_000u64}}),
            ),
            422,
            "terrain.rows",
        ),
        c(
            "thesis non-square",
            j(json!({"terrain": {"generator": "thesis", "rows": 20, "cols": 30}})),
            422,
            "terrain.cols",
        ),
        c(
            "extent zero",
            j(json!({"terrain": {"generator": "thesis", "extent_m": 0}})),
            422,
            "terrain.extent_m",
        ),
        c(
            "grid rows x cols mismatch",
            grid(json!(2), json!(2), json!(1.0), json!([1, 2, 3])),
            422,
            "terrain.heights",
        ),
        c(
            "grid zero rows",
            grid(json!(0), json!(2), json!(1.0), json!([])),
            422,
            "terrain.rows",
        ),
        c(
            "grid rows = 10^9",
            grid(
                json!(1_000_000_000u64),
                json!(1_000_000_000u64),
                json!(1.0),
                json!([1]),
            ),
            422,
            "terrain.rows",
        ),
        c(
            "grid cell size zero",
            grid(json!(2), json!(2), json!(0.0), json!([1, 2, 3, 4])),
            422,
            "terrain.cell_size",
        ),
        c(
            "grid cell size negative",
            grid(json!(2), json!(2), json!(-1.0), json!([1, 2, 3, 4])),
            422,
            "terrain.cell_size",
        ),
        c(
            "grid cell size string",
            grid(json!(2), json!(2), json!("NaN"), json!([1, 2, 3, 4])),
            422,
            "terrain.cell_size",
        ),
        c(
            "grid height is a string",
            grid(json!(2), json!(2), json!(1.0), json!([1, "x", 3, 4])),
            422,
            "terrain.heights",
        ),
        c(
            "grid heights NaN literal",
            b"{\"terrain\":{\"rows\":1,\"cols\":2,\"cell_size\":1,\"heights\":[NaN,1]}}".to_vec(),
            400,
            "",
        ),
        c(
            "grid heights Infinity literal",
            b"{\"terrain\":{\"rows\":1,\"cols\":2,\"cell_size\":1,\"heights\":[Infinity,1]}}"
                .to_vec(),
            400,
            "",
        ),
        c(
            "grid height overflow to inf",
            b"{\"terrain\":{\"rows\":1,\"cols\":2,\"cell_size\":1,\"heights\":[1e999,1]}}".to_vec(),
            400,
            "",
        ),
        c(
            "unknown stored terrain",
            j(json!({"terrain": {"id": "t-000000000000000000000000"}})),
            404,
            "terrain",
        ),
        c(
            "start outside grid",
            with("start", json!({"row": 500, "col": 0})),
            422,
            "start",
        ),
        c(
            "start negative",
            with("start", json!({"row": -1, "col": 0})),
            422,
            "start",
        ),
        c(
            "goal outside in metres",
            with("goal", json!({"x": 1e6, "y": 0})),
            422,
            "goal",
        ),
        c(
            "start mixes row and x",
            with("start", json!({"row": 1, "x": 2.0})),
            422,
            "start",
        ),
        c(
            "start with unknown key",
            with("start", json!({"lat": 1})),
            422,
            "start",
        ),
        c(
            "start on a steep cell",
            j(json!({"terrain": {"generator": "plane", "rows": 10, "cols": 10, "tilt_x_deg": 40}})),
            422,
            "max_slope_deg",
        ),
        c(
            "unknown algorithm",
            with("planner.algorithm", json!("teleport")),
            422,
            "planner.algorithm",
        ),
        c(
            "connectivity 6",
            with("planner.connectivity", json!(6)),
            422,
            "planner.connectivity",
        ),
        c(
            "negative weight",
            with("planner.weight", json!(-2.0)),
            422,
            "planner.weight",
        ),
        c(
            "weight below one",
            with("planner.weight", json!(0.5)),
            422,
            "planner.weight",
        ),
        c(
            "iterations 10^12 is fine but zero is not",
            with("planner.max_iterations", json!(0)),
            422,
            "planner.max_iterations",
        ),
        c(
            "iterations negative",
            with("planner.max_iterations", json!(-5)),
            422,
            "planner.max_iterations",
        ),
        c(
            "iterations way beyond u64",
            b"{\"terrain\":{\"generator\":\"thesis\"},\"planner\":{\"max_iterations\":1e30}}"
                .to_vec(),
            422,
            "planner.max_iterations",
        ),
        c(
            "waypoints zero",
            with("waypoints", json!(0)),
            422,
            "waypoints",
        ),
        c(
            "waypoints 10^9",
            with("waypoints", json!(1_000_000_000u64)),
            422,
            "waypoints",
        ),
        c(
            "slope limit above 90",
            with("constraints.max_slope_deg", json!(120)),
            422,
            "constraints.max_slope_deg",
        ),
        c(
            "step limit negative",
            with("constraints.max_step_m", json!(-0.1)),
            422,
            "constraints.max_step_m",
        ),
        c(
            "normal weight negative",
            with("cost.normal_weight", json!(-1)),
            422,
            "cost.normal_weight",
        ),
        c(
            "unknown cost model",
            with("cost.model", json!("reference-v9")),
            422,
            "cost.model",
        ),
        c(
            "unknown heuristic",
            with("planner.heuristic", json!("psychic")),
            422,
            "planner.heuristic",
        ),
        c(
            "time limit zero",
            with("planner.time_limit_ms", json!(0)),
            422,
            "planner.time_limit_ms",
        ),
        c(
            "deadline zero",
            with("deadline_ms", json!(0)),
            422,
            "deadline_ms",
        ),
        c(
            "priority unknown",
            with("priority", json!("urgent")),
            422,
            "priority",
        ),
        c(
            "too many via points",
            with("via", json!(vec![json!({"row": 1, "col": 1}); 100])),
            422,
            "via",
        ),
        c(
            "goal tolerance negative",
            with("planner.goal_tolerance_m", json!(-1)),
            422,
            "planner.goal_tolerance_m",
        ),
        Case {
            name: "wrong content type",
            path: "/v1/jobs",
            content_type: "text/plain",
            body: with("waypoints", json!(5)),
            status: 415,
            mentions: "Content-Type",
        },
        Case {
            name: "form content type",
            path: "/v1/jobs",
            content_type: "application/x-www-form-urlencoded",
            body: b"a=b".to_vec(),
            status: 415,
            mentions: "Content-Type",
        },
        Case {
            name: "plan endpoint bad JSON",
            path: "/v1/plan",
            content_type: "application/json",
            body: b"{".to_vec(),
            status: 400,
            mentions: "",
        },
    ]
}

#[tokio::test]
async fn every_bad_input_gets_a_named_4xx_and_the_server_stays_healthy() {
    let app = common::spawn_app().await;
    let cases = cases();
    assert!(cases.len() >= 40, "the matrix has {} cases", cases.len());
    for case in cases {
        let res = app
            .client
            .post(app.url(case.path))
            .header("content-type", case.content_type)
            .body(case.body.clone())
            .send()
            .await
            .unwrap();
        let status = res.status().as_u16();
        let ct = res
            .headers()
            .get("content-type")
            .map(|v| v.to_str().unwrap().to_string());
        let body: Value = res.json().await.unwrap_or(Value::Null);
        assert_eq!(status, case.status, "{}: got {status} {body}", case.name);
        assert_eq!(
            ct.as_deref(),
            Some("application/problem+json"),
            "{}",
            case.name
        );
        for key in ["type", "title", "status", "detail"] {
            assert!(
                body.get(key).is_some(),
                "{}: problem lacks {key}: {body}",
                case.name
            );
        }
        let fields: Vec<String> = body["errors"]
            .as_array()
            .map(|a| {
                a.iter()
                    .map(|e| e["field"].as_str().unwrap_or("").to_string())
                    .collect()
            })
            .unwrap_or_default();
        let detail = body["detail"].as_str().unwrap_or("");
        assert!(
            detail.contains(case.mentions) || fields.iter().any(|f| f.contains(case.mentions)),
            "{}: neither detail {detail:?} nor fields {fields:?} mention {:?}",
            case.name,
            case.mentions
        );
        // Still healthy after each one.
        assert_eq!(
            app.get("/healthz").await.status().as_u16(),
            200,
            "{}",
            case.name
        );
    }
}

#[tokio::test]
async fn a_body_over_the_limit_is_413() {
    let settings = rover_planner::config::Settings {
        max_body_bytes: 1000,
        ..rover_planner::config::Settings::for_tests()
    };
    let app = common::spawn_app_with(settings).await;
    let big = json!({"terrain": {"rows": 100, "cols": 100, "cell_size": 1.0, "heights": vec![0.0; 10_000]}});
    let res = app.post_json("/v1/jobs", &big).await;
    assert_eq!(res.status().as_u16(), 413);
    let p: Value = res.json().await.unwrap();
    assert!(
        p["detail"].as_str().unwrap().contains("max_body_bytes"),
        "{p}"
    );
    assert_eq!(app.get("/healthz").await.status().as_u16(), 200);
}

#[tokio::test]
async fn a_job_over_the_memory_limit_is_413_naming_what_to_shrink() {
    use rover_planner::plan::memory::{GRID_SEARCH_BYTES_PER_CELL, TREE_BYTES_PER_VERTEX};
    let mut settings = rover_planner::config::Settings::for_tests();
    // Room for a 100 x 100 grid search and a 10k-vertex tree, not for more.
    settings.service.max_job_memory =
        (10_000 * GRID_SEARCH_BYTES_PER_CELL).max(10_001 * TREE_BYTES_PER_VERTEX);
    let app = common::spawn_app_with(settings).await;
    let terrain = |n: usize| json!({"generator": "plane", "rows": n, "cols": n});
    let cases = [
        (json!({"terrain": terrain(400)}), "terrain"),
        (
            json!({"terrain": terrain(50), "planner": {"algorithm": "rrt-star", "max_iterations": 1_000_000}}),
            "planner.max_iterations",
        ),
    ];
    for (job, field) in cases {
        let res = app.post_json("/v1/jobs", &job).await;
        assert_eq!(res.status().as_u16(), 413, "{job}");
        let p: Value = res.json().await.unwrap();
        assert_eq!(p["type"], "/problems/job-too-large", "{p}");
        assert_eq!(p["errors"][0]["field"], field, "{p}");
        assert!(
            p["detail"].as_str().unwrap().contains("max_job_memory"),
            "{p}"
        );
    }
    // Within the limit, the same shapes are accepted.
    for job in [
        json!({"terrain": terrain(100)}),
        json!({"terrain": terrain(50), "planner": {"algorithm": "rrt-star", "max_iterations": 10_000}}),
    ] {
        let res = app.post_json("/v1/jobs", &job).await;
        assert_eq!(res.status().as_u16(), 202, "{job}");
    }
}

#[tokio::test]
async fn a_slow_drip_body_is_answered_and_does_not_wedge_the_server() {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    let app = common::spawn_app().await;
    let addr = app.base.strip_prefix("http://").unwrap().to_string();
    let mut s = tokio::net::TcpStream::connect(&addr).await.unwrap();
    let body = "{\"terrain\": {\"generator\": \"thesis\", \"rows\": 20, \"cols\": 20}}";
    let head = format!(
        "POST /v1/jobs HTTP/1.1\r\nhost: x\r\ncontent-type: application/json\r\ncontent-length: {}\r\nconnection: close\r\n\r\n",
        body.len()
    );
    s.write_all(head.as_bytes()).await.unwrap();
    // Drip the body a few bytes at a time while other requests go through.
    for chunk in body.as_bytes().chunks(8) {
        s.write_all(chunk).await.unwrap();
        assert_eq!(app.get("/healthz").await.status().as_u16(), 200);
        tokio::time::sleep(std::time::Duration::from_millis(20)).await;
    }
    let mut out = String::new();
    s.read_to_string(&mut out).await.unwrap();
    assert!(out.starts_with("HTTP/1.1 202"), "{out}");
}

#[tokio::test]
async fn a_body_slower_than_the_body_timeout_is_408() {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    let settings = rover_planner::config::Settings {
        body_timeout: std::time::Duration::from_millis(200),
        ..rover_planner::config::Settings::for_tests()
    };
    let app = common::spawn_app_with(settings).await;
    let addr = app.base.strip_prefix("http://").unwrap().to_string();
    let mut s = tokio::net::TcpStream::connect(&addr).await.unwrap();
    let head = "POST /v1/jobs HTTP/1.1\r\nhost: x\r\ncontent-type: application/json\r\ncontent-length: 100\r\nconnection: close\r\n\r\n{\"ter";
    s.write_all(head.as_bytes()).await.unwrap();
    // Then nothing: the body never completes.
    let mut out = String::new();
    tokio::time::timeout(
        std::time::Duration::from_secs(10),
        s.read_to_string(&mut out),
    )
    .await
    .expect("the server answers instead of waiting forever")
    .unwrap();
    assert!(out.starts_with("HTTP/1.1 408"), "{out}");
    assert!(out.contains("application/problem+json"), "{out}");
    assert_eq!(app.get("/healthz").await.status().as_u16(), 200);
}
