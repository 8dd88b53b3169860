//! The job service over HTTP: auth isolation, idempotency, listing, events, sync
//! planning, deadlines, metrics.

mod common;

use common::{TestApp, spawn_app, spawn_app_with};
use rover_planner::api::auth::ApiKeys;
use rover_planner::config::Settings;
use serde_json::{Value, json};

fn small_job() -> Value {
    json!({"terrain": {"generator": "thesis", "rows": 40, "cols": 40}})
}

async fn submit_as(app: &TestApp, key: Option<&str>, body: &Value) -> reqwest::Response {
    let mut rb = app.client.post(app.url("/v1/jobs")).json(body);
    if let Some(k) = key {
        rb = rb.bearer_auth(k);
    }
    rb.send().await.unwrap()
}

#[tokio::test]
async fn keys_see_only_their_own_jobs() {
    let settings = Settings {
        api_keys: ApiKeys::parse("alice:ka,bob:kb"),
        ..Settings::for_tests()
    };
    let app = spawn_app_with(settings).await;
    // Missing and wrong keys are 401 with a problem and a challenge.
    let res = submit_as(&app, None, &small_job()).await;
    assert_eq!(res.status().as_u16(), 401);
    assert!(
        res.headers()["www-authenticate"]
            .to_str()
            .unwrap()
            .starts_with("Bearer")
    );
    assert_eq!(res.headers()["content-type"], "application/problem+json");
    assert_eq!(
        submit_as(&app, Some("nope"), &small_job())
            .await
            .status()
            .as_u16(),
        401
    );
    // Health stays open.
    assert_eq!(app.get("/healthz").await.status().as_u16(), 200);

    let res = submit_as(&app, Some("ka"), &small_job()).await;
    assert_eq!(res.status().as_u16(), 202);
    let loc = res.headers()["location"].to_str().unwrap().to_string();
    let id = loc.rsplit('/').next().unwrap().to_string();
    // Ids are UUID v4.
    assert_eq!(uuid::Uuid::parse_str(&id).unwrap().get_version_num(), 4);
    let as_bob = |path: String| app.client.get(app.url(&path)).bearer_auth("kb").send();
    assert_eq!(as_bob(loc.clone()).await.unwrap().status().as_u16(), 404);
    assert_eq!(
        as_bob(format!("{loc}/events"))
            .await
            .unwrap()
            .status()
            .as_u16(),
        404
    );
    let res = app
        .client
        .delete(app.url(&loc))
        .bearer_auth("kb")
        .send()
        .await
        .unwrap();
    assert_eq!(res.status().as_u16(), 404);
    let page: Value = as_bob("/v1/jobs".into())
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(page["jobs"].as_array().unwrap().len(), 0);
    // Alice sees it.
    let res = app
        .client
        .get(app.url(&loc))
        .bearer_auth("ka")
        .send()
        .await
        .unwrap();
    assert_eq!(res.status().as_u16(), 200);
    let page: Value = app
        .client
        .get(app.url("/v1/jobs"))
        .bearer_auth("ka")
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(page["jobs"][0]["id"], id);
}

#[tokio::test]
async fn keys_see_only_their_own_terrains() {
    let settings = Settings {
        api_keys: ApiKeys::parse("alice:ka,bob:kb"),
        ..Settings::for_tests()
    };
    let app = spawn_app_with(settings).await;
    let req = |method: reqwest::Method, path: &str, key: &str| {
        app.client
            .request(method, app.url(path))
            .bearer_auth(key.to_string())
    };
    let terrain = json!({"generator": "plane", "rows": 30, "cols": 30});
    let res = req(reqwest::Method::POST, "/v1/terrains", "ka")
        .json(&terrain)
        .send()
        .await
        .unwrap();
    assert_eq!(res.status().as_u16(), 201);
    let loc = res.headers()["location"].to_str().unwrap().to_string();
    let id = loc.rsplit('/').next().unwrap().to_string();
    // Without a key: 401; as Bob every use of Alice's terrain is a 404.
    let anon = app.client.get(app.url(&loc)).send().await.unwrap();
    assert_eq!(anon.status().as_u16(), 401);
    for path in [
        loc.clone(),
        format!("{loc}/layers/slope"),
        format!("{loc}/render.png"),
    ] {
        let res = req(reqwest::Method::GET, &path, "kb").send().await.unwrap();
        assert_eq!(res.status().as_u16(), 404, "{path}");
        let res = req(reqwest::Method::GET, &path, "ka").send().await.unwrap();
        assert_eq!(res.status().as_u16(), 200, "{path}");
    }
    let job = json!({"terrain": {"id": id}});
    let res = submit_as(&app, Some("kb"), &job).await;
    assert_eq!(res.status().as_u16(), 404);
    let sim = json!({"terrain": {"id": id}, "path": [[1.0, 1.0], [10.0, 10.0]]});
    let res = req(reqwest::Method::POST, "/v1/simulate", "kb")
        .json(&sim)
        .send()
        .await
        .unwrap();
    assert_eq!(res.status().as_u16(), 404);
    let res = req(reqwest::Method::DELETE, &loc, "kb")
        .send()
        .await
        .unwrap();
    assert_eq!(res.status().as_u16(), 404);
    assert_eq!(
        submit_as(&app, Some("ka"), &job).await.status().as_u16(),
        202
    );
    // Bob uploading the same content gets his own access (201, the same id); his
    // delete then takes only his access away, Alice keeps hers.
    let res = req(reqwest::Method::POST, "/v1/terrains", "kb")
        .json(&terrain)
        .send()
        .await
        .unwrap();
    assert_eq!(res.status().as_u16(), 201);
    assert_eq!(res.headers()["location"].to_str().unwrap(), loc);
    let res = req(reqwest::Method::DELETE, &loc, "kb")
        .send()
        .await
        .unwrap();
    assert_eq!(res.status().as_u16(), 204);
    let res = req(reqwest::Method::GET, &loc, "kb").send().await.unwrap();
    assert_eq!(res.status().as_u16(), 404);
    let res = req(reqwest::Method::GET, &loc, "ka").send().await.unwrap();
    assert_eq!(res.status().as_u16(), 200);
    // Alice's delete is the last: the terrain is gone for everyone.
    let res = req(reqwest::Method::DELETE, &loc, "ka")
        .send()
        .await
        .unwrap();
    assert_eq!(res.status().as_u16(), 204);
    let res = req(reqwest::Method::GET, &loc, "ka").send().await.unwrap();
    assert_eq!(res.status().as_u16(), 404);
}

#[tokio::test]
async fn idempotency_keys_replay_and_refuse_changed_bodies() {
    let app = spawn_app().await;
    let send = |body: Value| {
        app.client
            .post(app.url("/v1/jobs"))
            .header("idempotency-key", "mission-42")
            .json(&body)
            .send()
    };
    let a = send(small_job()).await.unwrap();
    assert_eq!(a.status().as_u16(), 202);
    let a: Value = a.json().await.unwrap();
    let b = send(small_job()).await.unwrap();
    assert_eq!(b.status().as_u16(), 202);
    assert_eq!(b.headers()["idempotent-replayed"], "true");
    let b: Value = b.json().await.unwrap();
    assert_eq!(a["id"], b["id"]);
    let mut other = small_job();
    other["waypoints"] = json!(10);
    let c = send(other).await.unwrap();
    assert_eq!(c.status().as_u16(), 422);
    let p: Value = c.json().await.unwrap();
    assert_eq!(p["errors"][0]["field"], "Idempotency-Key");
}

#[tokio::test]
async fn list_filters_and_pages() {
    let app = spawn_app().await;
    let mut ids = Vec::new();
    for _ in 0..5 {
        let res = app.post_json("/v1/jobs", &small_job()).await;
        ids.push(
            res.json::<Value>().await.unwrap()["id"]
                .as_str()
                .unwrap()
                .to_string(),
        );
    }
    for id in &ids {
        app.wait_job(&format!("/v1/jobs/{id}")).await;
    }
    let mut seen = Vec::new();
    let mut token: Option<String> = None;
    loop {
        let url = match &token {
            Some(t) => format!("/v1/jobs?page_size=2&status=succeeded&page_token={t}"),
            None => "/v1/jobs?page_size=2&status=succeeded".to_string(),
        };
        let page: Value = app.get(&url).await.json().await.unwrap();
        for j in page["jobs"].as_array().unwrap() {
            assert_eq!(j["status"], "succeeded");
            assert!(j.get("result").is_none(), "lists leave results out");
            seen.push(j["id"].as_str().unwrap().to_string());
        }
        match page["next_page_token"].as_str() {
            Some(t) => token = Some(t.to_string()),
            None => break,
        }
    }
    let mut sorted = ids.clone();
    sorted.sort();
    seen.sort();
    assert_eq!(seen, sorted);
    let page: Value = app
        .get("/v1/jobs?status=queued")
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(page["jobs"].as_array().unwrap().len(), 0);
    assert_eq!(
        app.get("/v1/jobs?page_token=garbage")
            .await
            .status()
            .as_u16(),
        422
    );
}

#[tokio::test]
async fn sync_plan_events_and_metrics() {
    let app = spawn_app().await;
    let res = app.post_json("/v1/plan", &small_job()).await;
    assert_eq!(res.status().as_u16(), 200);
    let job: Value = res.json().await.unwrap();
    assert_eq!(job["status"], "succeeded");
    assert_eq!(job["result"]["waypoints"].as_array().unwrap().len(), 30);

    // Events of a finished job: one final event, then the stream ends.
    let id = job["id"].as_str().unwrap();
    let text = app
        .get(&format!("/v1/jobs/{id}/events"))
        .await
        .text()
        .await
        .unwrap();
    assert!(text.contains("event: job"), "{text}");
    assert!(text.contains("\"status\":\"succeeded\""), "{text}");

    // Events of a fresh job end with its final state.
    let res = app.post_json("/v1/jobs", &json!({"terrain": {"generator": "plane", "rows": 300, "cols": 300}, "planner": {"algorithm": "dijkstra"}})).await;
    let loc = res.headers()["location"].to_str().unwrap().to_string();
    let text = app
        .get(&format!("{loc}/events"))
        .await
        .text()
        .await
        .unwrap();
    let statuses: Vec<&str> = text
        .lines()
        .filter_map(|l| l.strip_prefix("data: "))
        .map(|d| {
            let v: Value = serde_json::from_str(d).unwrap();
            match v["status"].as_str().unwrap() {
                "queued" => "queued",
                "running" => "running",
                "succeeded" => "succeeded",
                _ => "other",
            }
        })
        .collect();
    assert_eq!(statuses.last(), Some(&"succeeded"), "{text}");

    let metrics = app.get("/metrics").await.text().await.unwrap();
    assert!(
        metrics.contains("rover_planner_jobs_submitted_total 2"),
        "{metrics}"
    );
    assert!(
        metrics.contains("rover_planner_job_latency_seconds_bucket{"),
        "{metrics}"
    );
    assert!(
        metrics.contains("rover_planner_jobs_finished_total{status=\"succeeded\"} 2"),
        "{metrics}"
    );
    // Store errors are exported from the start, at 0 while there are none.
    for op in ["checkpoint", "fsync", "purge", "commit", "read"] {
        let line = format!("rover_planner_store_errors_total{{op=\"{op}\"}} 0");
        assert!(metrics.contains(&line), "{line} in {metrics}");
    }
}

#[tokio::test]
async fn a_deadline_that_cannot_be_met_fails_the_job() {
    let app = spawn_app().await;
    let body = json!({
        "terrain": {"generator": "plane", "rows": 1500, "cols": 1500},
        "planner": {"algorithm": "dijkstra"},
        "deadline_ms": 5
    });
    let res = app.post_json("/v1/jobs", &body).await;
    assert_eq!(res.status().as_u16(), 202);
    let job = app
        .wait_job(res.headers()["location"].to_str().unwrap())
        .await;
    assert_eq!(job["status"], "failed");
    assert!(
        job["error"]["type"]
            .as_str()
            .unwrap()
            .ends_with("deadline-exceeded"),
        "{job}"
    );
    assert!(job["deadline_at"].is_string());
}
