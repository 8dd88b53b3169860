//! Two replicas of the real binary on one PostgreSQL database (a database of its
//! own per test): jobs submitted to either run on both; a replica killed with
//! SIGKILL mid-run loses no accepted job and none runs to completion twice; a
//! cancel on one replica stops a job running on the other within 200 ms; SSE on
//! one follows a job running on the other.

use serde_json::{Value, json};
use std::collections::{BTreeMap, HashSet};
use std::path::Path;
use std::time::{Duration, Instant};

mod pg_support;
mod server_support;
use pg_support::{TestDb, admin_url, query};
use server_support::Server as Replica;

/// The tests here run one at a time: each starts two replicas, and on a
/// two-core machine the 500-job run would otherwise time the other's cancel.
static SERIAL: tokio::sync::Mutex<()> = tokio::sync::Mutex::const_new(());

/// Starts a replica over the database at `url`, with room for the 500-job run.
fn replica(url: &str, node: &str, data_dir: &Path, lease_ms: u64) -> Replica {
    let lease = lease_ms.to_string();
    let args = [
        "--workers",
        "1",
        "--node-name",
        node,
        "--queue-capacity",
        "2000",
        "--lease-ms",
        &lease,
    ];
    server_support::serve(data_dir, &args, &[("ROVER_PLANNER_DATABASE_URL", url)])
}

async fn view(client: &reqwest::Client, base: &str, id: &str) -> Value {
    client
        .get(format!("{base}/v1/jobs/{id}"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap()
}

async fn submit(client: &reqwest::Client, base: &str, job: &Value) -> String {
    let res = client
        .post(format!("{base}/v1/jobs"))
        .json(job)
        .send()
        .await
        .unwrap();
    assert_eq!(res.status().as_u16(), 202, "{}", res.text().await.unwrap());
    res.json::<Value>().await.unwrap()["id"]
        .as_str()
        .unwrap()
        .to_string()
}

/// A job of a few milliseconds on one core.
fn small_job(i: usize) -> Value {
    json!({"terrain": {"generator": "plane", "rows": 300, "cols": 300},
           "start": [i % 7, 0], "goal": [290, 250 - i % 11],
           "planner": {"algorithm": "dijkstra"}})
}

/// A job of seconds, for cancelling and following.
fn long_job() -> Value {
    json!({"terrain": {"generator": "plane", "rows": 2000, "cols": 2000},
           "planner": {"algorithm": "dijkstra", "bidirectional": false}})
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_replica_killed_mid_run_loses_no_job_and_none_runs_twice() {
    let _serial = SERIAL.lock().await;
    let Some(admin) = admin_url() else { return };
    let db = TestDb::new(&admin);
    let dirs = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let a = replica(&db.url, "a", dirs.0.path(), 1_500);
    let mut b = replica(&db.url, "b", dirs.1.path(), 1_500);
    let client = reqwest::Client::new();
    let mut ids = Vec::new();
    for i in 0..500 {
        let base = if i % 2 == 0 { &a.base } else { &b.base };
        ids.push(submit(&client, base, &small_job(i)).await);
    }
    // Kill b once both have finished some jobs, and b runs one now.
    let end = Instant::now() + Duration::from_secs(120);
    loop {
        assert!(Instant::now() < end, "the replicas did not get going");
        let by_node = query(
            &db.url,
            "SELECT node, status, count(*) FROM jobs GROUP BY node, status",
        );
        let count = |node: &str, status: &str| {
            by_node
                .iter()
                .find(|r| r[0].as_deref() == Some(node) && r[1].as_deref() == Some(status))
                .map_or(0, |r| r[2].as_deref().unwrap().parse::<i64>().unwrap())
        };
        if count("a", "succeeded") >= 20
            && count("b", "succeeded") >= 20
            && count("b", "running") >= 1
        {
            break;
        }
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
    b.child.kill().unwrap();
    b.child.wait().unwrap();
    let killed_at_ms = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_millis() as i64;
    // What b was running when it died: nothing can change these rows now but a
    // takeover once their leases run out.
    let orphans: Vec<String> = query(
        &db.url,
        "SELECT id FROM jobs WHERE node = 'b' AND status = 'running'",
    )
    .into_iter()
    .map(|r| r[0].clone().unwrap())
    .collect();
    assert!(!orphans.is_empty(), "b ran nothing when it was killed");
    // Every accepted job reaches a final state with a result, read through a.
    let end = Instant::now() + Duration::from_secs(240);
    for id in &ids {
        loop {
            assert!(Instant::now() < end, "job {id} did not finish");
            let v = view(&client, &a.base, id).await;
            if v["status"] == "succeeded" {
                assert!(
                    v["result"]["waypoints"].as_array().unwrap().len() >= 2,
                    "{v}"
                );
                assert!(["a", "b"].contains(&v["node"].as_str().unwrap()), "{v}");
                break;
            }
            assert!(
                ["queued", "running"].contains(&v["status"].as_str().unwrap()),
                "{v}"
            );
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    }
    // Independently of the views: the rows themselves.
    let rows = query(
        &db.url,
        "SELECT id, status, node, finished_ms, result_z IS NOT NULL FROM jobs",
    );
    assert_eq!(rows.len(), 500);
    let unique: HashSet<&str> = rows.iter().map(|r| r[0].as_deref().unwrap()).collect();
    assert_eq!(unique, ids.iter().map(String::as_str).collect());
    let mut by_node: BTreeMap<String, i64> = BTreeMap::new();
    for r in &rows {
        assert_eq!(r[1].as_deref(), Some("succeeded"), "{r:?}");
        assert_eq!(r[4].as_deref(), Some("t"), "a result: {r:?}");
        let node = r[2].clone().unwrap();
        if node == "b" {
            // b wrote nothing after it died.
            let finished: i64 = r[3].as_deref().unwrap().parse().unwrap();
            assert!(finished <= killed_at_ms, "{r:?}");
        }
        *by_node.entry(node).or_default() += 1;
    }
    assert!(by_node["a"] > 0 && by_node["b"] > 0, "{by_node:?}");
    for id in &orphans {
        let r = rows.iter().find(|r| r[0].as_deref() == Some(id)).unwrap();
        assert_eq!(r[2].as_deref(), Some("a"), "taken over by a: {r:?}");
    }
    // None ran to completion twice: a committed exactly as many final states as
    // rows name it (a job b had finished and a ran again would count twice), and
    // every job of b's that was running when it died was taken over by a.
    let metrics = client
        .get(format!("{}/metrics", a.base))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    let finished_on_a: f64 = metrics
        .lines()
        .filter(|l| l.starts_with("rover_planner_jobs_finished_total{"))
        .filter_map(|l| l.rsplit(' ').next()?.parse::<f64>().ok())
        .sum();
    assert_eq!(finished_on_a as i64, by_node["a"], "{by_node:?}");
    eprintln!(
        "rows by node after b was killed: {by_node:?}; taken over from b: {}",
        orphans.len()
    );
    drop(a);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_cancel_on_one_replica_stops_a_job_on_the_other_and_sse_follows_it() {
    let _serial = SERIAL.lock().await;
    let Some(admin) = admin_url() else { return };
    let db = TestDb::new(&admin);
    let dirs = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let a = replica(&db.url, "a", dirs.0.path(), 10_000);
    let b = replica(&db.url, "b", dirs.1.path(), 10_000);
    let client = reqwest::Client::new();
    let bases: BTreeMap<&str, &str> = [("a", a.base.as_str()), ("b", b.base.as_str())].into();

    // Cancel: wait until the job runs (on either), then DELETE on the other.
    let id = submit(&client, &a.base, &long_job()).await;
    let (runner, v) = running_on(&client, &a.base, &id).await;
    assert!(v["progress"]["expanded"].as_u64().is_some());
    let other = if runner == "a" { "b" } else { "a" };
    let t0 = Instant::now();
    let res = client
        .delete(format!("{}/v1/jobs/{id}", bases[other]))
        .send()
        .await
        .unwrap();
    assert!(res.status().is_success(), "{}", res.status());
    loop {
        let v = view(&client, bases[runner.as_str()], &id).await;
        if v["status"] != "running" {
            assert_eq!(v["status"], "cancelled", "{v}");
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(5), "not stopped: {v}");
        tokio::time::sleep(Duration::from_millis(2)).await;
    }
    let stopped = t0.elapsed();
    assert!(
        stopped < Duration::from_millis(200),
        "stopped {stopped:?} after the DELETE on the other replica"
    );
    eprintln!("cancelled through the other replica in {stopped:?}");
    // Both replicas agree.
    assert_eq!(
        view(&client, bases[other], &id).await["status"],
        "cancelled"
    );

    // SSE: follow a job through the replica that does not run it.
    let id = submit(&client, &b.base, &long_job()).await;
    let (runner, _) = running_on(&client, &b.base, &id).await;
    let other = if runner == "a" { "b" } else { "a" };
    let mut res = client
        .get(format!("{}/v1/jobs/{id}/events", bases[other]))
        .send()
        .await
        .unwrap();
    assert_eq!(res.status().as_u16(), 200);
    let mut text = String::new();
    let mut events: Vec<Value> = Vec::new();
    let end = Instant::now() + Duration::from_secs(120);
    while events.last().is_none_or(|e| e["status"] != "succeeded") {
        assert!(Instant::now() < end, "no final event: {events:?}");
        let chunk = tokio::time::timeout(Duration::from_secs(60), res.chunk())
            .await
            .expect("an event within 60 s")
            .unwrap()
            .expect("the stream stays open until the job is done");
        text.push_str(&String::from_utf8_lossy(&chunk));
        while let Some(end) = text.find("\n\n") {
            let event: String = text.drain(..end + 2).collect();
            if let Some(data) = event.lines().find_map(|l| l.strip_prefix("data: ")) {
                events.push(serde_json::from_str(data).unwrap());
            }
        }
    }
    let running: Vec<u64> = events
        .iter()
        .filter(|e| e["status"] == "running")
        .map(|e| e["progress"]["expanded"].as_u64().unwrap())
        .collect();
    assert!(
        running.iter().filter(|&&n| n > 0).count() >= 2,
        "progress of the remote run: {running:?}"
    );
    assert!(running.windows(2).all(|w| w[0] < w[1]), "{running:?}");
    let last = events.last().unwrap();
    assert_eq!(last["node"], runner.as_str());
    assert!(last["progress"]["expanded"].as_u64().unwrap() >= *running.last().unwrap());
}

/// Waits until job `id` runs and has expanded something; returns its node.
async fn running_on(client: &reqwest::Client, base: &str, id: &str) -> (String, Value) {
    let end = Instant::now() + Duration::from_secs(60);
    loop {
        let v = view(client, base, id).await;
        if v["status"] == "running" && v["progress"]["expanded"].as_u64() > Some(0) {
            return (v["node"].as_str().unwrap().to_string(), v);
        }
        assert!(Instant::now() < end, "job {id} did not start: {v}");
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
}
