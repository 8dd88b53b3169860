//! The real binary as a separate process: SIGKILL mid-run loses no accepted job;
//! overload is answered with 202 or 429 only and every 202 finishes.

use serde_json::{Value, json};
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

mod server_support;
use server_support::Server;

fn start(data_dir: &Path, extra: &[&str]) -> Server {
    server_support::serve(data_dir, extra, &[])
}

fn rss_kib(pid: u32) -> u64 {
    std::fs::read_to_string(format!("/proc/{pid}/status"))
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmRSS:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse().ok())
        })
        .unwrap_or(0)
}

async fn wait_all(client: &reqwest::Client, base: &str, ids: &[String]) -> Vec<Value> {
    let mut out = Vec::new();
    let end = Instant::now() + Duration::from_secs(240);
    for id in ids {
        loop {
            assert!(Instant::now() < end, "jobs did not finish in time");
            let v: Value = client
                .get(format!("{base}/v1/jobs/{id}"))
                .send()
                .await
                .unwrap()
                .json()
                .await
                .unwrap();
            if !["queued", "running"].contains(&v["status"].as_str().unwrap()) {
                out.push(v);
                break;
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    }
    out
}

#[tokio::test]
async fn sigkill_mid_run_loses_no_accepted_job() {
    let dir = tempfile::tempdir().unwrap();
    let client = reqwest::Client::new();
    let mut server = start(dir.path(), &["--workers", "1"]);
    let job = json!({"terrain": {"generator": "plane", "rows": 700, "cols": 700}, "planner": {"algorithm": "dijkstra"}});
    let mut ids = Vec::new();
    for _ in 0..6 {
        let res = client
            .post(format!("{}/v1/jobs", server.base))
            .json(&job)
            .send()
            .await
            .unwrap();
        assert_eq!(res.status().as_u16(), 202);
        ids.push(
            res.json::<Value>().await.unwrap()["id"]
                .as_str()
                .unwrap()
                .to_string(),
        );
    }
    // Wait until the first job runs, then kill the process without warning.
    let end = Instant::now() + Duration::from_secs(60);
    loop {
        let v: Value = client
            .get(format!("{}/v1/jobs/{}", server.base, ids[0]))
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        if v["status"] != "queued" {
            break;
        }
        assert!(Instant::now() < end);
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    server.child.kill().unwrap();
    server.child.wait().unwrap();

    let mut server = start(dir.path(), &["--workers", "2"]);
    let done = wait_all(&client, &server.base, &ids).await;
    for v in &done {
        assert_eq!(v["status"], "succeeded", "{v}");
        assert_eq!(v["result"]["waypoints"].as_array().unwrap().len(), 30);
    }
    server.child.kill().unwrap();
    server.child.wait().unwrap();
}

#[tokio::test]
async fn overload_gets_202_or_429_and_every_202_completes() {
    let dir = tempfile::tempdir().unwrap();
    let client = reqwest::Client::new();
    let mut server = start(dir.path(), &["--workers", "1", "--queue-capacity", "8"]);
    let pid = server.child.id();
    let job = json!({"terrain": {"generator": "thesis", "rows": 120, "cols": 120}, "planner": {"algorithm": "dijkstra"}});
    let mut accepted = Vec::new();
    let mut rejected = 0;
    let mut peak_rss = 0;
    for round in 0..10 {
        let futs: Vec<_> = (0..40)
            .map(|_| {
                client
                    .post(format!("{}/v1/jobs", server.base))
                    .json(&job)
                    .send()
            })
            .collect();
        for res in futures_util::future::join_all(futs).await {
            let res = res.unwrap();
            match res.status().as_u16() {
                202 => accepted.push(
                    res.json::<Value>().await.unwrap()["id"]
                        .as_str()
                        .unwrap()
                        .to_string(),
                ),
                429 => {
                    assert!(res.headers().contains_key("retry-after"));
                    rejected += 1;
                }
                s => panic!("round {round}: unexpected status {s}"),
            }
        }
        peak_rss = peak_rss.max(rss_kib(pid));
    }
    assert!(
        rejected > 0,
        "400 submissions to a queue of 8 were never refused"
    );
    assert!(!accepted.is_empty());
    // Bounded: the queue holds at most 8 jobs, so memory stays far below a few hundred MB.
    assert!(peak_rss < 400 * 1024, "server RSS grew to {peak_rss} KiB");
    let done = wait_all(&client, &server.base, &accepted).await;
    assert!(done.iter().all(|v| v["status"] == "succeeded"));
    server.child.kill().unwrap();
    server.child.wait().unwrap();
}

/// Requests past `--max-concurrent-requests` get 429 with `Retry-After` at once;
/// health stays answerable; the permits come back when the slow requests end.
#[tokio::test]
async fn requests_past_the_concurrency_bound_get_429() {
    use std::io::{ErrorKind, Read, Write};
    let dir = tempfile::tempdir().unwrap();
    let mut server = start(dir.path(), &["--max-concurrent-requests", "2"]);
    let addr = server.base.strip_prefix("http://").unwrap().to_string();
    // A submission whose body never finishes arriving holds a permit.
    let open_slow = || {
        let mut s = std::net::TcpStream::connect(&addr).unwrap();
        write!(
            s,
            "POST /v1/jobs HTTP/1.1\r\nhost: x\r\ncontent-type: application/json\r\ncontent-length: 1000\r\n\r\n{{\"terrain\""
        )
        .unwrap();
        s.set_nonblocking(true).unwrap();
        s
    };
    let mut slow: Vec<std::net::TcpStream> = (0..2).map(|_| open_slow()).collect();
    let client = reqwest::Client::new();
    let mut refused = None;
    // Up to 10 s: with the rest of the suite on two cores, the slow connections can
    // take seconds to be accepted.
    for _ in 0..500 {
        let res = client
            .get(format!("{}/v1/jobs", server.base))
            .send()
            .await
            .unwrap();
        if res.status() == 429 {
            refused = Some(res);
            break;
        }
        // A slow submission that raced a probe for the last permit was itself
        // refused (it has an answer, or its connection closed): open another.
        for s in &mut slow {
            match s.read(&mut [0u8; 256]) {
                Err(e) if e.kind() == ErrorKind::WouldBlock => {}
                _ => *s = open_slow(),
            }
        }
        // The slow requests may not have reached the server yet.
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let res = refused.expect("a third request was refused");
    assert_eq!(res.headers()["retry-after"], "1");
    assert_eq!(res.headers()["content-type"], "application/problem+json");
    let p: Value = res.json().await.unwrap();
    assert!(
        p["type"].as_str().unwrap().ends_with("too-many-requests"),
        "{p}"
    );
    assert!(
        p["detail"]
            .as_str()
            .unwrap()
            .contains("max_concurrent_requests"),
        "{p}"
    );
    // Health is exempt.
    let h = client
        .get(format!("{}/healthz", server.base))
        .send()
        .await
        .unwrap();
    assert_eq!(h.status(), 200);
    // The clients give up: their permits come back.
    drop(slow);
    let mut ok = false;
    for _ in 0..100 {
        if client
            .get(format!("{}/v1/jobs", server.base))
            .send()
            .await
            .unwrap()
            .status()
            == 200
        {
            ok = true;
            break;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    assert!(ok, "the bound never freed");
    server.child.kill().unwrap();
    server.child.wait().unwrap();
}

#[tokio::test]
async fn sigterm_drains_and_queued_jobs_run_after_restart() {
    let dir = tempfile::tempdir().unwrap();
    let client = reqwest::Client::new();
    let mut server = start(dir.path(), &["--workers", "1"]);
    let job = json!({"terrain": {"generator": "plane", "rows": 600, "cols": 600}, "planner": {"algorithm": "dijkstra"}});
    let mut ids = Vec::new();
    for _ in 0..4 {
        let res = client
            .post(format!("{}/v1/jobs", server.base))
            .json(&job)
            .send()
            .await
            .unwrap();
        ids.push(
            res.json::<Value>().await.unwrap()["id"]
                .as_str()
                .unwrap()
                .to_string(),
        );
    }
    // SIGTERM: the running job may finish; the process exits on its own.
    let pid = server.child.id() as i32;
    unsafe_kill_term(pid);
    let end = Instant::now() + Duration::from_secs(60);
    loop {
        if let Some(status) = server.child.try_wait().unwrap() {
            assert!(status.success(), "graceful exit expected, got {status}");
            break;
        }
        assert!(Instant::now() < end, "server did not exit after SIGTERM");
        std::thread::sleep(Duration::from_millis(20));
    }
    let mut server = start(dir.path(), &["--workers", "2"]);
    let done = wait_all(&client, &server.base, &ids).await;
    assert!(done.iter().all(|v| v["status"] == "succeeded"), "{done:?}");
    server.child.kill().unwrap();
    server.child.wait().unwrap();
}

/// SIGTERM through the `kill` command (no libc dependency needed).
fn unsafe_kill_term(pid: i32) {
    let ok = Command::new("kill")
        .args(["-TERM", &pid.to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok);
}
