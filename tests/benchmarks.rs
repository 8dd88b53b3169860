//! `POST /v1/benchmarks` through the HTTP service: each run's record equals the
//! separate path job with the same settings and seed, bit for bit; the summary
//! matches statistics computed here from the records; the CSV and the figure;
//! bad entries named; the run limit; cancellation.

mod common;

use common::{TestApp, spawn_app, spawn_app_with};
use rover_planner::config::Settings;
use serde_json::{Value, json};
use std::time::{Duration, Instant};

fn problem() -> Value {
    json!({"terrain": {"generator": "thesis"},
           "start": {"x": 2.0, "y": 2.0}, "goal": {"x": 48.0, "y": 48.0}})
}

fn with(mut base: Value, extra: Value) -> Value {
    for (k, v) in extra.as_object().unwrap() {
        base[k] = v.clone();
    }
    base
}

/// Submits a benchmark and waits for it.
async fn run(app: &TestApp, body: &Value) -> Value {
    let res = app.post_json("/v1/benchmarks", body).await;
    assert_eq!(res.status(), 202, "{}", res.text().await.unwrap());
    let loc = res.headers()["location"].to_str().unwrap().to_string();
    let job = app.wait_job(&loc).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    assert_eq!(job["algorithm"], "benchmark");
    job
}

/// A 422 naming `field` among its errors.
async fn refused(app: &TestApp, body: &Value, field: &str) -> Value {
    let res = app.post_json("/v1/benchmarks", body).await;
    assert_eq!(res.status(), 422, "{field}");
    let p: Value = res.json().await.unwrap();
    let fields: Vec<&str> = p["errors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["field"].as_str().unwrap())
        .collect();
    assert!(fields.contains(&field), "{field} not in {fields:?}: {p}");
    p
}

/// The records of the acceptance: `rrt-star` (its iterations from `budget`),
/// `astar` and the thesis's `rrt` over two seeds, one of which makes that RRT miss
/// the goal within its budget.
#[tokio::test]
async fn records_equal_separate_jobs_bit_for_bit() {
    let app = spawn_app().await;
    let entries = json!([
        {"algorithm": "rrt-star"},
        {"algorithm": "astar", "max_iterations": 1000000},
        {"algorithm": "rrt", "max_iterations": 10000, "label": "thesis rrt"},
    ]);
    let body = with(
        problem(),
        json!({"planners": entries, "seeds": [7, 42], "budget": {"max_iterations": 1500}}),
    );
    let job = run(&app, &body).await;
    let runs = job["result"]["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 6);
    // The finished job's progress is every run's expansions.
    let total: u64 = runs.iter().filter_map(|r| r["expanded"].as_u64()).sum();
    assert_eq!(job["progress"]["expanded"], total);
    assert_eq!(job["result"]["stats"]["expanded"], total);
    let mut failed = 0;
    for (k, rec) in runs.iter().enumerate() {
        let entry = &entries[k / 2];
        let seed = [7, 42][k % 2];
        assert_eq!(rec["seed"], seed);
        assert_eq!(rec["planner"], entry["algorithm"]);
        // The separate job: the entry as its planner, the seed, the budget's
        // iterations where the entry has none.
        let mut planner = entry.clone();
        planner.as_object_mut().unwrap().remove("label");
        planner["seed"] = json!(seed);
        if planner.get("max_iterations").is_none() {
            planner["max_iterations"] = json!(1500);
        }
        let res = app
            .post_json("/v1/jobs", &with(problem(), json!({"planner": planner})))
            .await;
        assert_eq!(res.status(), 202);
        let loc = res.headers()["location"].to_str().unwrap().to_string();
        let single = app.wait_job(&loc).await;
        if single["status"] != "succeeded" {
            failed += 1;
            assert_eq!(rec["succeeded"], false, "{rec}");
            let kind = single["error"]["type"].as_str().unwrap();
            assert!(
                kind.ends_with(rec["status"].as_str().unwrap()),
                "{kind} {rec}"
            );
            assert!(rec["cost"].is_null());
            continue;
        }
        let r = &single["result"];
        assert_eq!(rec["succeeded"], true, "{rec}");
        for (mine, theirs) in [
            ("cost", &r["path"]["cost"]),
            ("length_m", &r["path"]["length_m"]),
            ("energy_wh", &r["path"]["energy_wh"]),
            ("time_s", &r["path"]["time_s"]),
        ] {
            let (a, b) = (rec[mine].as_f64().unwrap(), theirs.as_f64().unwrap());
            assert!(
                a == b,
                "{} seed {seed} {mine}: {a:?} != {b:?}",
                rec["label"]
            );
        }
        assert_eq!(rec["expanded"], r["stats"]["expanded"], "{rec}");
        match r.get("sampling") {
            Some(s) => assert_eq!(rec["iterations"], s["iterations"]),
            None => assert!(rec.get("iterations").is_none()),
        }
    }
    // Seed 7 is among those the thesis's RRT misses the goal with in 10,000
    // iterations (tests/sampling_api.rs); the record says so, as the job did.
    assert!(failed >= 1, "{runs:?}");
    // A* is deterministic: both seeds give the same record.
    assert_eq!(runs[2]["cost"], runs[3]["cost"]);
    assert_eq!(runs[2]["expanded"], runs[3]["expanded"]);
    // The same body through POST /v1/jobs with `task: benchmark` runs the same.
    let res = app
        .post_json(
            "/v1/jobs",
            &with(body.clone(), json!({"task": "benchmark"})),
        )
        .await;
    assert_eq!(res.status(), 202);
    let loc = res.headers()["location"].to_str().unwrap().to_string();
    let again = app.wait_job(&loc).await;
    for (a, b) in runs.iter().zip(again["result"]["runs"].as_array().unwrap()) {
        for f in [
            "cost",
            "length_m",
            "energy_wh",
            "time_s",
            "expanded",
            "status",
        ] {
            assert_eq!(a[f], b[f]);
        }
    }
}

/// numpy's default quantile, written out again here: h = (n - 1) p.
fn linear_quantile(v: &[f64], p: f64) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let h = (s.len() - 1) as f64 * p;
    let (i, f) = (h.floor() as usize, h - h.floor());
    if i + 1 < s.len() {
        s[i] * (1.0 - f) + s[i + 1] * f
    } else {
        s[i]
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(1.0)
}

#[tokio::test]
async fn summary_csv_and_figure_follow_the_records() {
    let app = spawn_app().await;
    let body = with(
        problem(),
        json!({"planners": [
            {"algorithm": "rrt-star", "max_iterations": 2000, "label": "rrt*, short"},
            {"algorithm": "rrt-star", "max_iterations": 5000, "label": "rrt* \"long\""},
        ], "seeds": 5}),
    );
    let job = run(&app, &body).await;
    let result = &job["result"];
    let runs = result["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 10);
    let seeds: Vec<u64> = runs[..5]
        .iter()
        .map(|r| r["seed"].as_u64().unwrap())
        .collect();
    assert_eq!(seeds, [0, 1, 2, 3, 4], "a count n is the seeds 0..n");
    assert_eq!(result["quantiles"], "linear");
    assert_eq!(result["cost_unit"], "m");
    let summary = result["summary"].as_array().unwrap();
    assert_eq!(summary.len(), 2);
    for s in summary {
        let mine: Vec<&Value> = runs.iter().filter(|r| r["label"] == s["label"]).collect();
        let ok: Vec<&&Value> = mine.iter().filter(|r| r["succeeded"] == true).collect();
        assert_eq!(s["runs"], mine.len());
        assert_eq!(s["successes"], ok.len());
        assert!(close(
            s["success_rate"].as_f64().unwrap(),
            ok.len() as f64 / mine.len() as f64
        ));
        assert!(ok.len() >= 2, "too few successes to check spreads: {s}");
        for field in ["cost", "length_m", "energy_wh", "time_s", "plan_ms"] {
            let v: Vec<f64> = ok.iter().map(|r| r[field].as_f64().unwrap()).collect();
            let sp = &s[field];
            let min = v.iter().cloned().fold(f64::INFINITY, f64::min);
            let max = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            for (k, want) in [
                ("min", min),
                ("q1", linear_quantile(&v, 0.25)),
                ("median", linear_quantile(&v, 0.5)),
                ("q3", linear_quantile(&v, 0.75)),
                ("max", max),
                ("mean", mean),
            ] {
                let got = sp[k].as_f64().unwrap();
                assert!(close(got, want), "{field}.{k}: {got} != {want}");
            }
        }
        assert_eq!(s["median_cost"], s["cost"]["median"]);
        assert_eq!(s["q1_cost"], s["cost"]["q1"]);
        assert_eq!(s["q3_cost"], s["cost"]["q3"]);
        assert_eq!(s["median_plan_ms"], s["plan_ms"]["median"]);
        assert_eq!(s["planner"], "rrt-star");
        assert!(s["settings"]["max_iterations"].is_u64());
    }

    // CSV: a header, then one row per record, numbers reading back to the JSON's.
    let id = job["id"].as_str().unwrap();
    for path in [
        format!("/v1/jobs/{id}/result.csv"),
        format!("/v1/jobs/{id}/result?format=csv"),
    ] {
        let res = app.get(&path).await;
        assert_eq!(res.status(), 200);
        assert!(
            res.headers()["content-type"]
                .to_str()
                .unwrap()
                .starts_with("text/csv")
        );
        let text = res.text().await.unwrap();
        let mut rd = csv::Reader::from_reader(text.as_bytes());
        let header: Vec<String> = rd.headers().unwrap().iter().map(String::from).collect();
        for col in [
            "label",
            "planner",
            "seed",
            "succeeded",
            "cost",
            "length_m",
            "plan_ms",
        ] {
            assert!(header.iter().any(|h| h == col), "{col} missing: {header:?}");
        }
        let col = |name: &str| header.iter().position(|h| h == name).unwrap();
        let rows: Vec<csv::StringRecord> = rd.records().map(Result::unwrap).collect();
        assert_eq!(rows.len(), runs.len());
        for (row, rec) in rows.iter().zip(runs) {
            assert_eq!(&row[col("label")], rec["label"].as_str().unwrap());
            assert_eq!(
                row[col("seed")].parse::<u64>().unwrap(),
                rec["seed"].as_u64().unwrap()
            );
            assert_eq!(&row[col("succeeded")], rec["succeeded"].to_string());
            for f in ["cost", "length_m", "energy_wh", "time_s", "plan_ms"] {
                match rec[f].as_f64() {
                    Some(x) => assert!(row[col(f)].parse::<f64>().unwrap() == x, "{f}"),
                    None => assert_eq!(&row[col(f)], ""),
                }
            }
        }
    }

    // The figure: a PNG of the documented size (two panels of 1 to 2 boxes fit the
    // narrowest figure, 720 x 560).
    let res = app.get(&format!("/v1/jobs/{id}/result.png")).await;
    assert_eq!(res.status(), 200);
    assert_eq!(res.headers()["content-type"], "image/png");
    let bytes = res.bytes().await.unwrap();
    let mut reader = png::Decoder::new(std::io::Cursor::new(bytes.to_vec()))
        .read_info()
        .unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (720, 560));
    let res = app.get(&format!("/v1/jobs/{id}/result?format=svg")).await;
    assert_eq!(res.status(), 200);
    let svg = res.text().await.unwrap();
    assert!(svg.contains("Planning time (ms)"), "axis caption missing");
    assert!(svg.contains("rrt*, short"), "planner label missing");
    // Forms a benchmark has not: named.
    let res = app
        .get(&format!("/v1/jobs/{id}/result?format=geojson"))
        .await;
    assert_eq!(res.status(), 422);
}

#[tokio::test]
async fn bad_entries_are_named() {
    let app = spawn_app().await;
    let bench = |extra: Value| with(problem(), extra);
    let astar = json!({"algorithm": "astar"});
    refused(
        &app,
        &bench(json!({"planners": [astar, astar.clone(), {"algorithm": "warp"}], "seeds": 1})),
        "planners[2].algorithm",
    )
    .await;
    refused(
        &app,
        &bench(json!({"planners": [astar, {"algorithm": "rrt", "step_size_m": -1}], "seeds": 1})),
        "planners[1].step_size_m",
    )
    .await;
    refused(
        &app,
        &bench(json!({"planners": [{"algorithm": "rrt", "seed": 3}], "seeds": 1})),
        "planners[0].seed",
    )
    .await;
    let p = refused(
        &app,
        &bench(json!({"planners": [astar, astar], "seeds": 1})),
        "planners[1].label",
    )
    .await;
    assert!(p["detail"].as_str().unwrap().contains("label"), "{p}");
    refused(&app, &bench(json!({"planners": [astar]})), "seeds").await;
    refused(
        &app,
        &bench(json!({"planners": [astar], "seeds": [1, -2]})),
        "seeds[1]",
    )
    .await;
    refused(
        &app,
        &bench(json!({"planners": [astar], "seeds": "many"})),
        "seeds",
    )
    .await;
    refused(
        &app,
        &bench(json!({"planners": [], "seeds": 2})),
        "planners",
    )
    .await;
    refused(
        &app,
        &bench(json!({"planners": [astar], "seeds": 2, "planner": astar})),
        "planner",
    )
    .await;
    refused(
        &app,
        &bench(json!({"planners": [astar], "seeds": 2, "budget": {"max_iterations": 0}})),
        "budget.max_iterations",
    )
    .await;
    refused(
        &app,
        &bench(json!({"planners": [astar], "seeds": 2, "task": "path"})),
        "task",
    )
    .await;
    // Against the terrain: a goal off the grid is named once, as sent.
    let p = refused(
        &app,
        &bench(
            json!({"planners": [astar, {"algorithm": "dijkstra"}], "seeds": 1,
                      "goal": {"row": 500, "col": 5}}),
        ),
        "goal",
    )
    .await;
    assert_eq!(p["errors"].as_array().unwrap().len(), 1, "{p}");
    // A path job is not given a benchmark's fields.
    let res = app
        .post_json("/v1/jobs", &bench(json!({"planners": [astar], "seeds": 2})))
        .await;
    assert_eq!(res.status(), 422);
    let p: Value = res.json().await.unwrap();
    assert!(p["detail"].as_str().unwrap().contains("planners"), "{p}");
    // Not JSON: 415; broken JSON: 400.
    let res = app
        .client
        .post(app.url("/v1/benchmarks"))
        .body("{\"planners\":")
        .header("content-type", "application/json")
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), 400);
    let res = app
        .client
        .post(app.url("/v1/benchmarks"))
        .body("planners")
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), 415);
}

#[tokio::test]
async fn server_limits_are_named() {
    let mut settings = Settings::for_tests();
    settings.service.max_benchmark_runs = 4;
    settings.service.max_job_memory = 8 << 20;
    let app = spawn_app_with(settings).await;
    // An entry the memory limit refuses (checked against the terrain, before the
    // job is queued) is named by its index: 2,000,000 RRT* iterations need far
    // more than 8 MiB, A* on 100 x 100 cells does not.
    let res = app
        .post_json(
            "/v1/benchmarks",
            &with(
                problem(),
                json!({"planners": [{"algorithm": "astar"},
                                    {"algorithm": "rrt-star", "max_iterations": 2000000}],
                       "seeds": 1}),
            ),
        )
        .await;
    assert_eq!(res.status(), 413);
    let p: Value = res.json().await.unwrap();
    assert!(
        p["type"].as_str().unwrap().ends_with("job-too-large"),
        "{p}"
    );
    assert_eq!(p["errors"][0]["field"], "planners[1].max_iterations", "{p}");
    assert!(
        p["detail"]
            .as_str()
            .unwrap()
            .contains("planners[1].max_iterations"),
        "{p}"
    );
    let two = json!([{"algorithm": "astar"}, {"algorithm": "dijkstra"}]);
    let p = refused(
        &app,
        &with(problem(), json!({"planners": two, "seeds": 3})),
        "seeds",
    )
    .await;
    assert!(
        p["type"].as_str().unwrap().ends_with("benchmark-too-large"),
        "{p}"
    );
    let detail = p["detail"].as_str().unwrap();
    assert!(
        detail.contains("6 runs") && detail.contains("max_benchmark_runs = 4"),
        "{detail}"
    );
    // At the limit it runs.
    run(&app, &with(problem(), json!({"planners": two, "seeds": 2}))).await;
}

#[tokio::test]
async fn cancelling_stops_a_long_benchmark() {
    let app = spawn_app().await;
    // 40 runs of a long RRT*: minutes of work.
    let body = with(
        problem(),
        json!({"planners": [{"algorithm": "rrt-star", "max_iterations": 200000}], "seeds": 40}),
    );
    let res = app.post_json("/v1/benchmarks", &body).await;
    assert_eq!(res.status(), 202);
    let loc = res.headers()["location"].to_str().unwrap().to_string();
    let t0 = Instant::now();
    loop {
        let v: Value = app.get(&loc).await.json().await.unwrap();
        if v["status"] == "running" {
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(20), "never started: {v}");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    tokio::time::sleep(Duration::from_millis(200)).await;
    let at = Instant::now();
    let res = app.client.delete(app.url(&loc)).send().await.unwrap();
    assert!(res.status().is_success(), "{}", res.status());
    let done = app.wait_job(&loc).await;
    assert_eq!(done["status"], "cancelled", "{done}");
    assert!(
        at.elapsed() < Duration::from_secs(5),
        "took {:?}",
        at.elapsed()
    );
    assert!(
        done["error"]["detail"].as_str().unwrap().contains("of 40"),
        "{done}"
    );
}
