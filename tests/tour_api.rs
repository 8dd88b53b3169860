//! `task: "tour"` through the API: the order it finds for six goals on rough
//! ground costs what brute force over all 720 orders finds, with the pair costs
//! taken from separate single-path jobs; it ends as asked (open, back at start, at
//! a fixed `end`); and bad tours are refused naming the field.

mod common;

use common::{TestApp, spawn_app};
use serde_json::{Value, json};

fn terrain() -> Value {
    json!({"generator": "fractal", "rows": 48, "cols": 48, "cell_size": 1.0, "seed": 5,
           "amplitude_m": 0.6})
}

async fn plan(app: &TestApp, job: Value) -> (u16, Value) {
    let res = app.post_json("/v1/plan", &job).await;
    (res.status().as_u16(), res.json().await.unwrap())
}

fn cell(r: i64, c: i64) -> Value {
    json!({"row": r, "col": c})
}

fn permutations(items: &mut Vec<usize>, k: usize, out: &mut Vec<Vec<usize>>) {
    if k == items.len() {
        out.push(items.clone());
        return;
    }
    for i in k..items.len() {
        items.swap(k, i);
        permutations(items, k + 1, out);
        items.swap(k, i);
    }
}

#[tokio::test]
async fn a_tour_costs_what_brute_force_over_single_jobs_finds() {
    let app = spawn_app().await;
    let start = cell(2, 2);
    let goals = [
        cell(40, 5),
        cell(10, 30),
        cell(44, 44),
        cell(25, 20),
        cell(5, 45),
        cell(30, 38),
    ];
    let end = cell(46, 24);
    // Stops: 0 = start, 1..=6 goals, 7 = the fixed end. Pair costs from single jobs.
    let stops: Vec<Value> = std::iter::once(start.clone())
        .chain(goals.iter().cloned())
        .chain([end.clone()])
        .collect();
    let n = stops.len();
    let mut cost = vec![vec![0.0; n]; n];
    for a in 0..n {
        for b in 0..n {
            if a != b {
                let (status, out) = plan(
                    &app,
                    json!({"terrain": terrain(), "start": stops[a], "goal": stops[b]}),
                )
                .await;
                assert_eq!(status, 200, "{out}");
                cost[a][b] = out["result"]["path"]["cost"].as_f64().unwrap();
            }
        }
    }
    let mut orders = Vec::new();
    permutations(&mut (1..=6).collect(), 0, &mut orders);
    let priced = |o: &[usize], last: Option<usize>| {
        let mut at = 0;
        let mut sum = 0.0;
        for &g in o {
            sum += cost[at][g];
            at = g;
        }
        sum + last.map_or(0.0, |l| cost[at][l])
    };
    for (ending, last) in [("open", None), ("return", Some(0)), ("fixed", Some(7))] {
        let mut job = json!({"terrain": terrain(), "task": "tour", "start": start, "goals": goals});
        match ending {
            "return" => job["return_to_start"] = json!(true),
            "fixed" => job["end"] = end.clone(),
            _ => {}
        }
        let (status, out) = plan(&app, job).await;
        assert_eq!(status, 200, "{ending}: {out}");
        let tour = &out["result"]["tour"];
        assert_eq!(tour["ending"], ending);
        assert_eq!(tour["exact"], true);
        let order: Vec<usize> = tour["order"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap() as usize + 1)
            .collect();
        let brute = orders
            .iter()
            .map(|o| priced(o, last))
            .fold(f64::INFINITY, f64::min);
        let got = tour["total_cost"].as_f64().unwrap();
        assert!(
            (got - brute).abs() < 1e-6,
            "{ending}: tour {got} vs brute force {brute}"
        );
        assert!(
            (priced(&order, last) - got).abs() < 1e-6,
            "{ending}: order prices to its cost"
        );
        // The path drives that order: its legs, and its cost is the tour's.
        let legs = out["result"]["legs"].as_array().unwrap();
        assert_eq!(legs.len(), 6 + usize::from(last.is_some()), "{ending}");
        assert_eq!(&tour["legs"], &out["result"]["legs"], "{ending}");
        let path_cost = out["result"]["path"]["cost"].as_f64().unwrap();
        assert!(
            (path_cost - got).abs() < 1e-6,
            "{ending}: path {path_cost} vs tour {got}"
        );
    }
}

#[tokio::test]
async fn bad_tours_name_the_field() {
    let app = spawn_app().await;
    let cases = [
        (json!({"terrain": terrain(), "task": "tour"}), "goals"),
        (
            json!({"terrain": terrain(), "task": "tour", "goals": [cell(5, 5)], "via": [cell(6, 6)]}),
            "via",
        ),
        (
            json!({"terrain": terrain(), "task": "tour", "goals": [cell(5, 5)], "return_to_start": true, "end": cell(7, 7)}),
            "end",
        ),
        (
            json!({"terrain": terrain(), "task": "tour", "goals": [cell(5, 5)], "goal": cell(7, 7)}),
            "goal",
        ),
        (
            json!({"terrain": terrain(), "task": "tour", "goals": [cell(5, 5)], "planner": {"algorithm": "rrt-star"}}),
            "planner.algorithm",
        ),
        (
            json!({"terrain": terrain(), "task": "tour", "goals": [cell(5, 5), cell(500, 5)]}),
            "goals[1]",
        ),
        (
            json!({"terrain": terrain(), "goals": [cell(5, 5)]}),
            "goals",
        ),
    ];
    for (job, field) in cases {
        let (status, out) = plan(&app, job).await;
        assert_eq!(status, 422, "{out}");
        assert!(
            out["errors"]
                .as_array()
                .unwrap()
                .iter()
                .any(|e| e["field"] == field),
            "expected {field}: {out}"
        );
    }
}
