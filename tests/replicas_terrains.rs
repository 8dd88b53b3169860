//! Stored terrains across replicas: two replicas of the real binary on one
//! PostgreSQL database (a database of its own), each with a data dir of its own.
//! A terrain and a layer uploaded through one are used by jobs submitted through
//! the other, are visible to their uploader only, and a delete through either
//! holds on both, although the first still has the terrain in its cache.

use serde_json::{Value, json};
use std::path::Path;
use std::time::{Duration, Instant};

mod pg_support;
mod server_support;
use pg_support::{TestDb, admin_url, query};
use server_support::Server as Replica;

/// Starts a replica over the database at `url`, with keys `alice:ka` and `bob:kb`.
fn replica(url: &str, node: &str, data_dir: &Path) -> Replica {
    let env = [
        ("ROVER_PLANNER_DATABASE_URL", url),
        ("ROVER_PLANNER_API_KEYS", "alice:ka,bob:kb"),
    ];
    server_support::serve(data_dir, &["--workers", "1", "--node-name", node], &env)
}

/// A wall of rocks (value 9) across column 15, rows 0..25, on a 30 x 30 grid; 0
/// elsewhere.
fn wall(r: usize, c: usize) -> f32 {
    if c == 15 && r < 25 { 9.0 } else { 0.0 }
}

fn job(id: &str, layers: Value) -> Value {
    json!({"terrain": {"id": id}, "start": {"row": 5, "col": 5}, "goal": {"row": 5, "col": 25},
           "planner": {"algorithm": "astar"}, "cost": {"layers": layers}})
}

async fn status_of(res: reqwest::Response) -> (u16, Value) {
    let status = res.status().as_u16();
    (status, res.json().await.unwrap_or(Value::Null))
}

async fn get(c: &reqwest::Client, base: &str, key: &str, path: &str) -> (u16, Value) {
    status_of(
        c.get(format!("{base}{path}"))
            .bearer_auth(key)
            .send()
            .await
            .unwrap(),
    )
    .await
}

/// Submits a job and waits for its final view.
async fn run_job(c: &reqwest::Client, base: &str, key: &str, body: &Value) -> Value {
    let (status, v) = status_of(
        c.post(format!("{base}/v1/jobs"))
            .bearer_auth(key)
            .json(body)
            .send()
            .await
            .unwrap(),
    )
    .await;
    assert_eq!(status, 202, "{v}");
    let id = v["id"].as_str().unwrap().to_string();
    let end = Instant::now() + Duration::from_secs(60);
    loop {
        let (_, v) = get(c, base, key, &format!("/v1/jobs/{id}")).await;
        if !["queued", "running"].contains(&v["status"].as_str().unwrap_or("")) {
            return v;
        }
        assert!(Instant::now() < end, "job {id} did not finish: {v}");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_terrain_and_layer_stored_through_one_replica_serve_jobs_through_the_other() {
    let Some(admin) = admin_url() else { return };
    let db = TestDb::new(&admin);
    let dirs = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let a = replica(&db.url, "a", dirs.0.path());
    let b = replica(&db.url, "b", dirs.1.path());
    let c = reqwest::Client::new();

    // Alice stores a terrain and a layer through a.
    let terrain = json!({"rows": 30, "cols": 30, "cell_size": 1.0, "origin": [0.0, 0.0],
                         "heights": vec![10.0; 900]});
    let (status, t) = status_of(
        c.post(format!("{}/v1/terrains", a.base))
            .bearer_auth("ka")
            .json(&terrain)
            .send()
            .await
            .unwrap(),
    )
    .await;
    assert_eq!(status, 201, "{t}");
    let id = t["id"].as_str().unwrap().to_string();
    let values: Vec<u8> = (0..900)
        .flat_map(|i| wall(i / 30, i % 30).to_le_bytes())
        .collect();
    let (status, info) = status_of(
        c.put(format!("{}/v1/terrains/{id}/layers/rocks", a.base))
            .bearer_auth("ka")
            .header("content-type", "application/octet-stream")
            .body(values)
            .send()
            .await
            .unwrap(),
    )
    .await;
    assert_eq!(status, 201, "{info}");
    // Nothing of it is in b's data dir, or in a's: it is in the database.
    for dir in [dirs.0.path(), dirs.1.path()] {
        for sub in ["terrains", "layers"] {
            let files = std::fs::read_dir(dir.join(sub)).map_or(0, |d| d.count());
            assert_eq!(files, 0, "{}/{sub}", dir.display());
        }
    }
    let rows = query(
        &db.url,
        &format!(
            "SELECT (SELECT count(*) FROM terrains WHERE id = '{id}'),
                    (SELECT string_agg(owner, ',') FROM terrain_owners WHERE terrain_id = '{id}'),
                    (SELECT count(*) FROM layers WHERE terrain_id = '{id}' AND owner = 'alice')"
        ),
    );
    assert_eq!(
        rows[0],
        [Some("1".into()), Some("alice".into()), Some("1".into())]
    );

    // b describes it to alice, with her layer, and to nobody else; so does a.
    let (status, t) = get(&c, &b.base, "ka", &format!("/v1/terrains/{id}")).await;
    assert_eq!(status, 200, "{t}");
    assert_eq!(
        (t["rows"].as_u64(), t["cols"].as_u64()),
        (Some(30), Some(30))
    );
    let names: Vec<&str> = t["layers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l["name"].as_str().unwrap())
        .collect();
    assert!(names.contains(&"rocks"), "{names:?}");
    for base in [&a.base, &b.base] {
        let (status, _) = get(&c, base, "kb", &format!("/v1/terrains/{id}")).await;
        assert_eq!(status, 404, "bob on {base}");
        let (status, _) = get(&c, base, "kb", &format!("/v1/terrains/{id}/layers/rocks")).await;
        assert_eq!(status, 404, "bob's layer on {base}");
    }

    // A job submitted through b, wherever it is claimed, runs on the terrain with
    // the layer blocking the wall: the path goes round it through the gap.
    let blocked = json!([{"name": "rocks", "weight": 0.0, "impassable_above": 5.0}]);
    let v = run_job(&c, &b.base, "ka", &job(&id, blocked.clone())).await;
    assert_eq!(v["status"], "succeeded", "{v}");
    let pts = v["result"]["path"]["points"].as_array().unwrap();
    for p in pts {
        let (x, y) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
        assert_eq!(
            wall(y.round() as usize, x.round() as usize),
            0.0,
            "({x}, {y})"
        );
    }
    assert!(
        pts.iter().any(|p| p[1].as_f64().unwrap() >= 24.5),
        "{pts:?}"
    );
    // Several more, so both replicas get to claim some (each loads it once).
    let mut nodes = std::collections::BTreeSet::new();
    for _ in 0..6 {
        let v = run_job(&c, &b.base, "ka", &job(&id, blocked.clone())).await;
        assert_eq!(v["status"], "succeeded", "{v}");
        nodes.insert(v["node"].as_str().unwrap().to_string());
    }
    eprintln!("jobs on the stored terrain ran on {nodes:?}");
    // Bob cannot draw on it through either.
    for base in [&a.base, &b.base] {
        let (status, v) = status_of(
            c.post(format!("{base}/v1/jobs"))
                .bearer_auth("kb")
                .json(&job(&id, json!([])))
                .send()
                .await
                .unwrap(),
        )
        .await;
        assert_eq!(status, 404, "bob's job on {base}: {v}");
    }

    // Deleted through b, it is gone on a too, though a has it in its cache.
    let (status, _) = status_of(
        c.delete(format!("{}/v1/terrains/{id}", b.base))
            .bearer_auth("ka")
            .send()
            .await
            .unwrap(),
    )
    .await;
    assert_eq!(status, 204);
    for base in [&a.base, &b.base] {
        let (status, _) = get(&c, base, "ka", &format!("/v1/terrains/{id}")).await;
        assert_eq!(status, 404, "alice's terrain on {base} after the delete");
        let (status, _) = get(&c, base, "ka", &format!("/v1/terrains/{id}/layers/rocks")).await;
        assert_eq!(status, 404, "alice's layer on {base} after the delete");
        let (status, v) = status_of(
            c.post(format!("{base}/v1/jobs"))
                .bearer_auth("ka")
                .json(&job(&id, json!([])))
                .send()
                .await
                .unwrap(),
        )
        .await;
        assert_eq!(status, 404, "alice's job on {base} after the delete: {v}");
    }
    let rows = query(
        &db.url,
        "SELECT (SELECT count(*) FROM terrains), (SELECT count(*) FROM terrain_owners), (SELECT count(*) FROM layers)",
    );
    assert_eq!(
        rows[0],
        [Some("0".into()), Some("0".into()), Some("0".into())]
    );
}
