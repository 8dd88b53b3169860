//! Compact stored results (issue 23): a thesis job's result is stored in at most a
//! quarter of its JSON and reads back byte for byte, on both stores; rows from
//! before compaction still read; and the generator of the results dictionary.
//!
//! The dictionary (`src/jobs/store/dictionaries/results-1.zdict`) is trained on
//! results of every task and family on several terrains, none of them the load
//! test's thesis mix (so the ratio below is measured on results it never saw):
//!
//!   UPDATE_DICTIONARY=1 cargo test --release --test compaction -- --ignored generator
//!
//! writes it; without the variable the same test checks that the committed file
//! is what the generator makes. A new dictionary needs a new format byte in
//! `compact.rs` (rows written with the old one must stay readable).

#[path = "../loadtest/scenario.rs"]
mod scenario;

mod pg_support;

use pg_support::{TestDb, admin, admin_url, query};
use rover_planner::jobs::store::compact::{self, DICTIONARY_1, LEVEL};
use rover_planner::jobs::store::{Final, JobStore, MIGRATIONS, PgStore, SqliteStore, StoredJob};
use rover_planner::jobs::{JobRequest, ServiceConfig, run_once};
use serde_json::{Value, json};
use std::time::Instant;

/// The size the dictionary is trained to (measured: see `measure`).
const DICTIONARY_BYTES: usize = 64 << 10;

/// A job's result as the service stores it.
fn result_json(body: &Value) -> String {
    let req = JobRequest::from_json(body.to_string().as_bytes())
        .unwrap_or_else(|e| panic!("{body}: {e:?}"));
    let out = run_once(&req, &ServiceConfig::default()).unwrap_or_else(|p| panic!("{body}: {p:?}"));
    serde_json::to_string(&out).unwrap()
}

/// Thesis jobs of the load test's mix (`loadtest/scenario.rs`).
fn thesis_results(n: u64) -> Vec<String> {
    (0..n)
        .map(|i| result_json(&scenario::scenario(i * 7 % scenario::MIX_LEN)))
        .collect()
}

fn cell(row: usize, col: usize) -> Value {
    json!({"row": row, "col": col})
}

/// The jobs the dictionary learns from: each task, each family, a cost model or
/// two, a simulation, on generated terrains of several kinds. Only inputs whose
/// results are the same on every run but for timings (seeded samplers): the
/// generator's output must be reproducible. Hybrid-A* is left out: here its
/// results differ from run to run (the poses, not only timings).
fn training_jobs() -> Vec<Value> {
    let thesis = json!({"generator": "thesis"});
    let fractal = |seed: u64, n: usize| json!({"generator": "fractal", "rows": n, "cols": n, "cell_size": 0.5, "seed": seed, "amplitude_m": 0.5});
    let craters = json!({"generator": "fractal", "rows": 80, "cols": 80, "cell_size": 2.0, "seed": 5,
                         "add": [{"generator": "craters", "count": 3}, {"generator": "rocks"}]});
    let plane = json!({"generator": "plane", "rows": 60, "cols": 60});
    let mut jobs = Vec::new();
    // The thesis terrain, with endpoints and limits outside the load test's mix.
    for (s, g, slope) in [
        ((5, 20), (99, 60), 33.0),
        ((50, 0), (50, 99), 28.0),
        ((90, 10), (15, 85), 36.0),
        ((0, 50), (99, 50), 30.0),
        ((20, 0), (80, 99), 32.0),
        ((99, 20), (0, 70), 35.0),
        ((30, 30), (70, 90), 30.0),
        ((60, 5), (5, 60), 34.0),
        ((0, 10), (95, 80), 31.0),
        ((80, 0), (10, 99), 33.0),
    ] {
        for algorithm in ["astar", "thesis-astar"] {
            jobs.push(
                json!({"terrain": thesis, "start": cell(s.0, s.1), "goal": cell(g.0, g.1),
                             "planner": {"algorithm": algorithm},
                             "constraints": {"max_slope_deg": slope}}),
            );
        }
    }
    jobs.push(
        json!({"terrain": thesis, "start": cell(5, 20), "goal": cell(99, 60),
                     "planner": {"algorithm": "dijkstra"}, "cost": {"normal_weight": 2.0}}),
    );
    for (i, terrain) in [
        fractal(21, 90),
        fractal(22, 120),
        craters.clone(),
        plane.clone(),
    ]
    .iter()
    .enumerate()
    {
        let n = terrain["rows"].as_u64().unwrap() as usize;
        let (s, g) = (cell(5 + i, 6), cell(n - 6, n - 6 - i));
        for algorithm in ["astar", "thesis-astar"] {
            jobs.push(json!({"terrain": terrain, "start": s, "goal": g,
                             "planner": {"algorithm": algorithm}}));
        }
        jobs.push(json!({"terrain": terrain, "start": s, "goal": g,
                         "via": [cell(n / 2, n / 3)], "cost": {"model": "energy-v1"}}));
        jobs.push(json!({"terrain": terrain, "start": s, "goal": g,
                         "cost": {"model": "time-v1"}, "simulate": true}));
        for algorithm in ["rrt", "rrt-star", "theta-rrt"] {
            jobs.push(json!({"terrain": terrain, "start": s, "goal": g,
                             "planner": {"algorithm": algorithm, "seed": 7 + i},
                             "constraints": {"max_slope_deg": 45}}));
        }
        jobs.push(json!({"terrain": terrain, "task": "tour", "start": s,
                         "goals": [cell(n / 2, 4), cell(n - 5, n / 2), cell(n / 3, n - 6)]}));
        jobs.push(
            json!({"terrain": terrain, "task": "reachability", "start": s, "max_cost": 40.0}),
        );
        jobs.push(json!({"terrain": terrain, "task": "matrix", "paths": true,
                         "sources": [s, cell(n / 2, n / 2)], "targets": [g, cell(n / 4, n - 8)]}));
    }
    jobs
}

/// Timings (`plan_ms`, a sampler's `elapsed_ms` and `time_to_first_solution_ms`:
/// every `*_ms` number of a result) differ from run to run; the samples carry a
/// fixed one, so that the generator makes the same dictionary every time.
fn without_timing(json: &str) -> String {
    let mut out = String::with_capacity(json.len());
    let mut rest = json;
    while let Some(i) = rest.find("_ms\":") {
        let (head, tail) = rest.split_at(i + "_ms\":".len());
        out.push_str(head);
        if tail.starts_with(|c: char| c == '-' || c.is_ascii_digit()) {
            out.push_str("1.5");
            rest = &tail[tail.find([',', '}', ']']).unwrap_or(tail.len())..];
        } else {
            rest = tail;
        }
    }
    out.push_str(rest);
    out
}

/// What the dictionary is trained on: the training jobs' results, split
/// (`compact::split_numbers`). Every job must succeed: a failure names itself.
fn training_samples() -> Vec<Vec<u8>> {
    let (mut samples, mut failed) = (Vec::new(), Vec::new());
    for body in training_jobs() {
        let req = JobRequest::from_json(body.to_string().as_bytes()).unwrap();
        match run_once(&req, &ServiceConfig::default()) {
            Ok(out) => {
                let json = without_timing(&serde_json::to_string(&out).unwrap());
                samples.push(compact::split_numbers(&json).expect("serde_json's text splits"));
            }
            Err(p) => failed.push(format!("{body}: {}", p.detail)),
        }
    }
    assert!(failed.is_empty(), "{}", failed.join("\n"));
    samples
}

fn stored_row(id: &str) -> StoredJob {
    StoredJob {
        terrain_id: "t".into(),
        algorithm: "astar".into(),
        ..StoredJob::queued(id, "a", 1)
    }
}

fn finished(id: &str, json: &str) -> Final {
    Final {
        id: id.into(),
        status: "succeeded",
        started_ms: Some(2),
        finished_ms: 3,
        result: Some(json.to_string()),
        error: None,
        raster: None,
        node: Some("n".into()),
        lease: None,
    }
}

/// Stores `results` as finished jobs `r0`, `r1`, ... and reads each back.
fn round_trip(s: &dyn JobStore, results: &[String]) {
    for (i, _) in results.iter().enumerate() {
        s.insert(&stored_row(&format!("r{i}")), None).unwrap();
    }
    let rows: Vec<Final> = results
        .iter()
        .enumerate()
        .map(|(i, j)| finished(&format!("r{i}"), j))
        .collect();
    s.finish_many(&rows).unwrap();
    for (i, json) in results.iter().enumerate() {
        let got = s.get(&format!("r{i}")).unwrap().unwrap().result.unwrap();
        assert!(got == *json, "r{i} reads back other bytes");
    }
}

/// The acceptance: at most a quarter of the JSON, computed from the JSON of real
/// thesis jobs; the JSON reads back byte for byte.
#[test]
fn a_thesis_result_is_stored_in_a_quarter_of_its_json() {
    let results = thesis_results(4);
    for json in &results {
        let stored = compact::compress(json);
        assert!(
            stored.len() * 4 <= json.len(),
            "{} B stored for {} B of JSON",
            stored.len(),
            json.len()
        );
        assert_eq!(compact::decompress(&stored).unwrap(), *json);
    }
    let dir = tempfile::tempdir().unwrap();
    round_trip(&SqliteStore::open(dir.path()).unwrap(), &results);
}

/// The same on PostgreSQL, measured as a DBA would: the column's size on disk
/// (`pg_column_size`, after TOAST) against the JSON's bytes.
#[test]
fn postgres_stores_a_thesis_result_in_a_quarter_of_its_json() {
    let Some(url) = admin_url() else { return };
    let db = TestDb::new(&url);
    let results = thesis_results(2);
    round_trip(&PgStore::connect(&db.url).unwrap(), &results);
    let rows = query(
        &db.url,
        "SELECT id, pg_column_size(result_z), result IS NULL FROM jobs ORDER BY id",
    );
    for (row, json) in rows.iter().zip(&results) {
        let size: usize = row[1].as_deref().unwrap().parse().unwrap();
        assert!(
            size * 4 <= json.len(),
            "{row:?}: {size} B for {} B",
            json.len()
        );
        assert_eq!(row[2].as_deref(), Some("t"), "no text copy");
    }
}

/// A database migrated before compaction: its text results read after the
/// migration, and new results go to the compact column. (The old schema is every
/// migration before 4, whichever there are.)
#[test]
fn postgres_rows_from_before_compaction_still_read() {
    let Some(url) = admin_url() else { return };
    let db = TestDb::new(&url);
    admin(
        &db.url,
        "CREATE TABLE schema_migrations (version BIGINT PRIMARY KEY, name TEXT NOT NULL,
             applied_at TIMESTAMPTZ NOT NULL DEFAULT now())",
    );
    for m in MIGRATIONS.iter().filter(|m| m.version < 4) {
        admin(&db.url, m.sql);
        admin(
            &db.url,
            &format!(
                "INSERT INTO schema_migrations (version, name) VALUES ({}, '{}')",
                m.version, m.name
            ),
        );
    }
    let old_json = "{\"stats\":{\"expanded\":3},\"name\":\"é\"}";
    admin(
        &db.url,
        &format!(
            "INSERT INTO jobs (id, owner, status, priority, created_ms, finished_ms, request, result, terrain_id, algorithm)
             VALUES ('old', 'a', 'succeeded', 1, 1, 2, '{{}}', '{old_json}', 't', 'astar')"
        ),
    );
    let s = PgStore::connect(&db.url).unwrap();
    assert_eq!(
        s.get("old").unwrap().unwrap().result.as_deref(),
        Some(old_json)
    );
    let new_json = thesis_results(1).remove(0);
    s.insert(&stored_row("new"), None).unwrap();
    s.finish_many(&[finished("new", &new_json)]).unwrap();
    assert_eq!(s.get("new").unwrap().unwrap().result, Some(new_json));
    let listed = s.list("a", None, None, 10).unwrap();
    assert_eq!(listed.len(), 2);
    assert_eq!(listed[1].result.as_deref(), Some(old_json));
    // The janitor takes old and new rows alike.
    assert_eq!(s.purge_finished_before(10).unwrap(), 2);
}

/// The dictionary's generator: writes it with `UPDATE_DICTIONARY=1`, else checks
/// that the committed file is what it makes. Ignored by default: it plans some 60
/// jobs and trains zstd (a minute in a debug build), and any change to what
/// results hold changes its output, where the committed dictionary must stay as
/// it is for the rows written with it.
#[test]
#[ignore]
fn generator() {
    let samples = training_samples();
    let dict = zstd::dict::from_samples(&samples, DICTIONARY_BYTES).unwrap();
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/src/jobs/store/dictionaries/results-1.zdict"
    );
    if std::env::var_os("UPDATE_DICTIONARY").is_some() {
        std::fs::write(path, &dict).unwrap();
        println!(
            "wrote {} B to {path} from {} samples",
            dict.len(),
            samples.len()
        );
    } else {
        assert!(
            dict == DICTIONARY_1,
            "the generator makes another dictionary than {path} ({} B, committed {} B)",
            dict.len(),
            DICTIONARY_1.len()
        );
    }
}

fn time_per_call(n: usize, mut f: impl FnMut()) -> f64 {
    f();
    let t0 = Instant::now();
    for _ in 0..n {
        f();
    }
    t0.elapsed().as_secs_f64() / n as f64 * 1e6
}

/// The figures in loadtest/RESULTS.md ("Compact results"): bytes per thesis job
/// plain and with dictionaries of several sizes, levels, and the time per call.
/// `cargo test --release --test compaction -- --ignored measure --nocapture`
#[test]
#[ignore]
fn measure() {
    let thesis = thesis_results(scenario::MIX_LEN);
    let other: Vec<String> = [
        json!({"terrain": {"generator": "fractal", "rows": 100, "cols": 100, "cell_size": 0.5, "seed": 99},
               "start": cell(3, 4), "goal": cell(95, 90)}),
        json!({"terrain": {"generator": "fractal", "rows": 100, "cols": 100, "cell_size": 0.5, "seed": 98},
               "start": cell(3, 4), "goal": cell(95, 90), "planner": {"algorithm": "rrt-star", "seed": 3}}),
        json!({"terrain": {"generator": "thesis"}, "start": cell(20, 3), "goal": cell(70, 96),
               "planner": {"algorithm": "hybrid-astar", "min_turning_radius_m": 1.0}}),
    ]
    .iter()
    .map(result_json)
    .collect();
    let mean = |v: &[usize]| v.iter().sum::<usize>() as f64 / v.len() as f64;
    let json_mean = mean(&thesis.iter().map(String::len).collect::<Vec<_>>());
    println!(
        "thesis mix: {} jobs, {json_mean:.0} B of JSON per job",
        thesis.len()
    );
    for level in [1, 3, 9, 19] {
        let z: Vec<usize> = thesis
            .iter()
            .map(|j| zstd::bulk::compress(j.as_bytes(), level).unwrap().len())
            .collect();
        println!(
            "plain zstd level {level}: {:.0} B ({:.2} of the JSON)",
            mean(&z),
            mean(&z) / json_mean
        );
    }
    let split: Vec<Vec<u8>> = thesis
        .iter()
        .map(|j| compact::split_numbers(j).unwrap())
        .collect();
    let other_split: Vec<Vec<u8>> = other
        .iter()
        .map(|j| compact::split_numbers(j).unwrap())
        .collect();
    let o_json = mean(&other.iter().map(String::len).collect::<Vec<_>>());
    for level in [1, 3, 9, 19] {
        let z: Vec<usize> = split
            .iter()
            .map(|j| zstd::bulk::compress(j, level).unwrap().len())
            .collect();
        let o: Vec<usize> = other_split
            .iter()
            .map(|j| zstd::bulk::compress(j, level).unwrap().len())
            .collect();
        println!(
            "numbers split out, plain zstd level {level}: {:.0} B ({:.3} of the JSON), other jobs {:.3}",
            mean(&z),
            mean(&z) / json_mean,
            mean(&o) / o_json
        );
    }
    let split_samples = training_samples();
    for size in [8 << 10, 16 << 10, 32 << 10, 64 << 10] {
        let dict = zstd::dict::from_samples(&split_samples, size).unwrap();
        for level in [3, 9, 19] {
            let mut c = zstd::bulk::Compressor::with_dictionary(level, &dict).unwrap();
            let z: Vec<usize> = split.iter().map(|j| c.compress(j).unwrap().len()).collect();
            let o: Vec<usize> = other_split
                .iter()
                .map(|j| c.compress(j).unwrap().len())
                .collect();
            println!(
                "numbers split out, dictionary {} B, level {level}: thesis {:.0} B ({:.3}), other jobs {:.3}",
                dict.len(),
                mean(&z),
                mean(&z) / json_mean,
                mean(&o) / o_json
            );
        }
    }
    let stored: Vec<Vec<u8>> = thesis.iter().map(|j| compact::compress(j)).collect();
    let sizes: Vec<usize> = stored.iter().map(Vec::len).collect();
    let mut i = 0;
    let c_us = time_per_call(2000, || {
        std::hint::black_box(compact::compress(&thesis[i % thesis.len()]));
        i += 1;
    });
    let d_us = time_per_call(2000, || {
        std::hint::black_box(compact::decompress(&stored[i % stored.len()]).unwrap());
        i += 1;
    });
    println!(
        "committed (dictionary {} B, level {LEVEL}): {:.0} B per thesis job ({:.3} of {json_mean:.0}), \
         compress {c_us:.1} us, decompress {d_us:.1} us per result",
        DICTIONARY_1.len(),
        mean(&sizes),
        mean(&sizes) / json_mean
    );
    // Where the time goes: the split, the join, and zstd with the dictionary
    // loaded per call (tables sized for the value) or prepared once.
    let parts: Vec<Vec<u8>> = thesis
        .iter()
        .map(|j| compact::split_numbers(j).unwrap())
        .collect();
    let split_us = time_per_call(500, || {
        std::hint::black_box(compact::split_numbers(&thesis[i % thesis.len()]));
        i += 1;
    });
    let mut cctx = zstd::zstd_safe::CCtx::create();
    let mut buf = Vec::with_capacity(64 << 10);
    let per_call_us = time_per_call(500, || {
        buf.clear();
        cctx.compress_using_dict(&mut buf, &parts[i % parts.len()], DICTIONARY_1, LEVEL)
            .unwrap();
        i += 1;
    });
    let per_call_bytes = mean(
        &parts
            .iter()
            .map(|p| {
                buf.clear();
                cctx.compress_using_dict(&mut buf, p, DICTIONARY_1, LEVEL)
                    .unwrap();
                buf.len()
            })
            .collect::<Vec<_>>(),
    );
    let mut dctx = zstd::zstd_safe::DCtx::create();
    let frames: Vec<Vec<u8>> = parts
        .iter()
        .map(|p| {
            let mut out = Vec::with_capacity(64 << 10);
            cctx.compress_using_dict(&mut out, p, DICTIONARY_1, LEVEL)
                .unwrap();
            out
        })
        .collect();
    let unzstd_us = time_per_call(500, || {
        buf.clear();
        dctx.decompress_using_dict(&mut buf, &frames[i % frames.len()], DICTIONARY_1)
            .unwrap();
        i += 1;
    });
    println!(
        "split {split_us:.1} us; zstd with the dictionary loaded per call: compress {per_call_us:.1} us \
         ({per_call_bytes:.0} B), decompress {unzstd_us:.1} us"
    );
    // SQLite as a DBA sees it: the file after a checkpoint, per row.
    for compact_rows in [false, true] {
        let dir = tempfile::tempdir().unwrap();
        let s = SqliteStore::open(dir.path()).unwrap();
        let n = 2000;
        for k in 0..n {
            s.insert(&stored_row(&format!("r{k}")), None).unwrap();
        }
        let rows: Vec<Final> = (0..n)
            .map(|k| finished(&format!("r{k}"), &thesis[k % thesis.len()]))
            .collect();
        if compact_rows {
            s.finish_many(&rows).unwrap();
        } else {
            // As the old binary stored them: the text itself.
            let c = rusqlite::Connection::open(dir.path().join("jobs.sqlite3")).unwrap();
            c.execute_batch("BEGIN").unwrap();
            for r in &rows {
                c.execute(
                    "UPDATE jobs SET status = 'succeeded', result = ?2 WHERE id = ?1",
                    [&r.id, r.result.as_ref().unwrap()],
                )
                .unwrap();
            }
            c.execute_batch("COMMIT").unwrap();
        }
        drop(s);
        let c = rusqlite::Connection::open(dir.path().join("jobs.sqlite3")).unwrap();
        c.execute_batch("PRAGMA wal_checkpoint(TRUNCATE)").unwrap();
        let bytes = std::fs::metadata(dir.path().join("jobs.sqlite3"))
            .unwrap()
            .len();
        println!(
            "sqlite, {} results: {bytes} B for {n} rows, {:.0} B per row",
            if compact_rows { "compact" } else { "text" },
            bytes as f64 / n as f64
        );
    }
    // PostgreSQL: the same rows as text (what the binary before stored in
    // `result`, TOAST's pglz included) and compact, each in a database of its own.
    let Some(url) = admin_url() else { return };
    for compact_rows in [false, true] {
        let db = TestDb::new(&url);
        let s = PgStore::connect(&db.url).unwrap();
        let n = 2000;
        for k in 0..n {
            s.insert(&stored_row(&format!("r{k}")), None).unwrap();
        }
        let rows: Vec<Final> = (0..n)
            .map(|k| finished(&format!("r{k}"), &thesis[k % thesis.len()]))
            .collect();
        if compact_rows {
            for chunk in rows.chunks(256) {
                s.finish_many(chunk).unwrap();
            }
        } else {
            for chunk in rows.chunks(100) {
                let sql: String = chunk
                    .iter()
                    .map(|r| {
                        format!(
                            "UPDATE jobs SET status = 'succeeded', finished_ms = 3, result = '{}' WHERE id = '{}';",
                            r.result.as_ref().unwrap().replace('\'', "''"),
                            r.id
                        )
                    })
                    .collect();
                admin(&db.url, &sql);
            }
        }
        drop(s);
        admin(&db.url, "VACUUM FULL jobs");
        admin(&db.url, "ANALYZE jobs");
        let q = query(
            &db.url,
            "SELECT round(avg(octet_length(result))), round(avg(pg_column_size(result))),
                    round(avg(octet_length(result_z))), round(avg(pg_column_size(result_z))),
                    pg_total_relation_size('jobs') / count(*), pg_total_relation_size('jobs')
             FROM jobs",
        );
        println!(
            "postgres, {} results, {n} rows: octet_length(result) {:?}, pg_column_size(result) {:?}, \
             octet_length(result_z) {:?}, pg_column_size(result_z) {:?}, \
             pg_total_relation_size('jobs') / rows {:?} (total {:?})",
            if compact_rows { "compact" } else { "text" },
            q[0][0],
            q[0][1],
            q[0][2],
            q[0][3],
            q[0][4],
            q[0][5]
        );
    }
}
