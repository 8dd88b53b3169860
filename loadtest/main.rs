//! Open-loop load generator for rover-planner.
//!
//! Requests are scheduled at a constant rate and each latency is measured from its
//! *scheduled* send time, so a stalled server cannot hide its queueing delay
//! (coordinated-omission correction). Every accepted job is polled to a terminal
//! state; the run fails if any is lost.
//!
//! With `--poll-ms 0` nothing is polled while load is offered (polling would be most
//! of the server's work at high rates): each job is fetched after the window, and
//! its submit-to-done time is the server's `finished_at` minus the scheduled send
//! time (same host, same clock). At most `--fetch-concurrency` (default 32) of those
//! fetches are in flight at once, as a client with a connection pool would have.
//!
//! cargo run --release --example loadtest -- --url http://127.0.0.1:8080 --rate 1000 --duration-s 20
//!
//! `--url a,b` sends the jobs round-robin to several replicas (one database), each
//! job polled and fetched where it was submitted.

mod scenario;

use hdrhistogram::Histogram;
use scenario::{MIX_LEN, scenario};
use serde_json::Value;
use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime};
use tokio::sync::Mutex;

struct Args {
    /// One base URL per replica; job i goes to `url[i % len]`.
    url: Vec<String>,
    rate: f64,
    duration_s: f64,
    poll_ms: u64,
    fetch_concurrency: usize,
}

fn args() -> Args {
    let mut a = Args {
        url: vec!["http://127.0.0.1:8080".into()],
        rate: 500.0,
        duration_s: 10.0,
        poll_ms: 5,
        fetch_concurrency: 32,
    };
    let v: Vec<String> = std::env::args().skip(1).collect();
    let mut i = 0;
    while i + 1 < v.len() {
        match v[i].as_str() {
            "--url" => a.url = v[i + 1].split(',').map(str::to_string).collect(),
            "--rate" => a.rate = v[i + 1].parse().expect("--rate is a number"),
            "--duration-s" => a.duration_s = v[i + 1].parse().expect("--duration-s is a number"),
            "--poll-ms" => a.poll_ms = v[i + 1].parse().expect("--poll-ms is a number"),
            "--fetch-concurrency" => {
                a.fetch_concurrency = v[i + 1].parse().expect("--fetch-concurrency is a number")
            }
            other => panic!("unknown flag {other}"),
        }
        i += 2;
    }
    a
}

#[derive(Default)]
struct Tally {
    accepted: u64,
    rejected_429: u64,
    other: u64,
    errors: u64,
    succeeded: u64,
    failed: u64,
    lost: u64,
    /// When the last job finished, microseconds after the first was scheduled.
    last_done_us: u64,
}

#[tokio::main]
async fn main() {
    let a = args();
    let client = reqwest::Client::builder()
        .pool_max_idle_per_host(512)
        .build()
        .unwrap();
    let submit_h = Arc::new(Mutex::new(Histogram::<u64>::new(3).unwrap()));
    // How late the generator itself starts each request (its share of the latency
    // when it and the server share the cores).
    let lag_h = Arc::new(Mutex::new(Histogram::<u64>::new(3).unwrap()));
    let done_h = Arc::new(Mutex::new(Histogram::<u64>::new(3).unwrap()));
    let tally = Arc::new(Mutex::new(Tally::default()));
    let total = (a.rate * a.duration_s) as u64;
    let fetch_slots = Arc::new(tokio::sync::Semaphore::new(a.fetch_concurrency.max(1)));
    // The mix repeats: serialise each body once, so the generator's own CPU (it
    // shares the machine with the server) goes to sending, not to JSON.
    let bodies: Arc<Vec<Vec<u8>>> = Arc::new(
        (0..MIX_LEN)
            .map(|i| serde_json::to_vec(&scenario(i)).expect("JSON"))
            .collect(),
    );
    let interval = Duration::from_secs_f64(1.0 / a.rate);
    let t0 = Instant::now();
    let mut tasks = Vec::with_capacity(total as usize);
    let wall0 = SystemTime::now();
    let window_end = t0 + Duration::from_secs_f64(a.duration_s);
    for i in 0..total {
        let scheduled = t0 + interval.mul_f64(i as f64);
        let scheduled_wall = wall0 + interval.mul_f64(i as f64);
        let offset_us = interval.mul_f64(i as f64).as_micros() as u64;
        tokio::time::sleep_until(scheduled.into()).await;
        let lag = lag_h.clone();
        let (client, url, sh, dh, tally) = (
            client.clone(),
            a.url[i as usize % a.url.len()].clone(),
            submit_h.clone(),
            done_h.clone(),
            tally.clone(),
        );
        let poll = Duration::from_millis(a.poll_ms);
        let body = bodies[(i % MIX_LEN) as usize].clone();
        let fetch_slots = fetch_slots.clone();
        tasks.push(tokio::spawn(async move {
            lag.lock()
                .await
                .record(scheduled.elapsed().as_micros() as u64)
                .ok();
            let res = client
                .post(format!("{url}/v1/jobs"))
                .header("content-type", "application/json")
                .body(body)
                .send()
                .await;
            let submitted = Instant::now();
            sh.lock()
                .await
                .record(submitted.duration_since(scheduled).as_micros() as u64)
                .ok();
            let res = match res {
                Ok(r) => r,
                Err(_) => {
                    tally.lock().await.errors += 1;
                    return;
                }
            };
            match res.status().as_u16() {
                202 => tally.lock().await.accepted += 1,
                429 => {
                    tally.lock().await.rejected_429 += 1;
                    return;
                }
                _ => {
                    tally.lock().await.other += 1;
                    return;
                }
            }
            let loc = res.headers()["location"].to_str().unwrap().to_string();
            let deadline = Instant::now() + Duration::from_secs(120);
            let after_window = poll.is_zero();
            if after_window {
                tokio::time::sleep_until(window_end.into()).await;
            }
            // Submit-to-done: measured here, or from the server's clock after the window.
            let done_us = |v: &Value| -> u64 {
                if !after_window {
                    return scheduled.elapsed().as_micros() as u64;
                }
                v["finished_at"]
                    .as_str()
                    .and_then(|t| humantime::parse_rfc3339(t).ok())
                    .and_then(|f| f.duration_since(scheduled_wall).ok())
                    .map_or(0, |d| d.as_micros() as u64)
            };
            loop {
                tokio::time::sleep(if after_window {
                    Duration::from_millis(100)
                } else {
                    poll
                })
                .await;
                let permit = if after_window {
                    Some(
                        fetch_slots
                            .acquire()
                            .await
                            .expect("the semaphore stays open"),
                    )
                } else {
                    None
                };
                let Ok(r) = client.get(format!("{url}{loc}")).send().await else {
                    continue;
                };
                let Ok(v) = r.json::<Value>().await else {
                    continue;
                };
                drop(permit);
                match v["status"].as_str() {
                    Some("succeeded") => {
                        let d = done_us(&v);
                        dh.lock().await.record(d).ok();
                        let mut t = tally.lock().await;
                        t.succeeded += 1;
                        t.last_done_us = t.last_done_us.max(offset_us + d);
                        return;
                    }
                    Some("failed") | Some("cancelled") => {
                        let d = done_us(&v);
                        dh.lock().await.record(d).ok();
                        let mut t = tally.lock().await;
                        t.failed += 1;
                        t.last_done_us = t.last_done_us.max(offset_us + d);
                        return;
                    }
                    _ if Instant::now() > deadline => {
                        tally.lock().await.lost += 1;
                        return;
                    }
                    _ => {}
                }
            }
        }));
    }
    let offered_s = t0.elapsed().as_secs_f64();
    for t in tasks {
        let _ = t.await;
    }
    let wall = t0.elapsed().as_secs_f64();
    let t = tally.lock().await;
    let sh = submit_h.lock().await;
    let lag = lag_h.lock().await;
    let dh = done_h.lock().await;
    let ms = |h: &Histogram<u64>, q: f64| h.value_at_quantile(q) as f64 / 1000.0;
    println!(
        "offered {total} requests at {} req/s over {offered_s:.1} s (wall {wall:.1} s)",
        a.rate
    );
    println!(
        "accepted {} | 429 {} ({:.1} %) | other {} | transport errors {}",
        t.accepted,
        t.rejected_429,
        100.0 * t.rejected_429 as f64 / total.max(1) as f64,
        t.other,
        t.errors
    );
    println!(
        "completed {} (succeeded {}, failed {}) = {:.0} jobs/s over the offered window; lost {}",
        t.succeeded + t.failed,
        t.succeeded,
        t.failed,
        (t.succeeded + t.failed) as f64 / offered_s,
        t.lost
    );
    let done = t.succeeded + t.failed;
    println!(
        "sustained: {done} jobs finished {:.2} s after the first was scheduled = {:.0} jobs/s",
        t.last_done_us as f64 / 1e6,
        done as f64 / (t.last_done_us.max(1) as f64 / 1e6)
    );
    // The same four quantiles for every latency reported.
    let quantiles = |h: &Histogram<u64>| {
        format!(
            "p50 {:.2} p90 {:.2} p99 {:.2} max {:.2}",
            ms(h, 0.5),
            ms(h, 0.9),
            ms(h, 0.99),
            h.max() as f64 / 1000.0
        )
    };
    println!("submit latency ms: {}", quantiles(&sh));
    println!(
        "generator start lag ms: {} (part of the submit latency)",
        quantiles(&lag)
    );
    println!(
        "submit-to-done ms: {} (poll interval {} ms)",
        quantiles(&dh),
        a.poll_ms
    );
    if t.lost > 0 || t.accepted != t.succeeded + t.failed {
        eprintln!(
            "FAIL: {} accepted jobs did not reach a terminal state",
            t.accepted - (t.succeeded + t.failed)
        );
        std::process::exit(1);
    }
}
