//! A `benchmark` job (`POST /v1/benchmarks`, or `task: benchmark`): several
//! planner settings run on one problem over a list of seeds, as OMPL's Benchmark
//! and MATLAB's `plannerBenchmark` do on a desktop. Here: the request's parts as
//! decoded, each run's path request, and the result (a record per run, a summary
//! per entry, and the records as CSV). The runs themselves are
//! `service/benchmark.rs`.

use super::problem::Problem;
use crate::field::FieldError;
use crate::plan::output::PlanOutput;
use crate::plan::request::{Algorithm, CostModel, PlannerSpec};
use crate::rover::SimulationResult;
use crate::stats::Spread;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// Most seeds one benchmark may list or count, whatever the server's
/// `--max-benchmark-runs` (which bounds planners x seeds, and is checked later).
pub const MAX_SEEDS: u64 = 100_000;
/// Longest label of an entry, in characters.
pub const MAX_LABEL_CHARS: usize = 64;

/// One entry of `planners`: the settings a path job's `planner` takes, and a label.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct BenchPlanner {
    /// Names the entry in records, summary, CSV and figure: 1 to 64 characters,
    /// unique within the request (default: the algorithm's name).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
    /// The planner settings, as a path job's `planner` takes them, less `seed`
    /// (each run's comes from `seeds`).
    #[serde(flatten)]
    pub planner: PlannerSpec,
    /// The entry as sent, less `label`: the records' and summaries' `settings`.
    #[serde(skip)]
    pub settings: serde_json::Value,
}

impl BenchPlanner {
    /// The entry's label: its own, or its algorithm's name.
    pub fn name(&self) -> String {
        self.label
            .clone()
            .unwrap_or_else(|| algorithm_name(self.planner.algorithm))
    }

    /// Decodes entry `i` of `planners`, naming errors `planners[i].x`.
    pub fn decode(i: usize, value: serde_json::Value) -> Result<Self, FieldError> {
        let at = format!("planners[{i}]");
        let serde_json::Value::Object(mut obj) = value else {
            return Err(FieldError::new(
                at,
                "must be an object of planner settings (as a path job's `planner`)",
            ));
        };
        let label = match obj.remove("label") {
            None | Some(serde_json::Value::Null) => None,
            Some(serde_json::Value::String(s)) => {
                let n = s.chars().count();
                if n == 0 || n > MAX_LABEL_CHARS || s.chars().any(char::is_control) {
                    return Err(FieldError::new(
                        format!("{at}.label"),
                        format!("must be 1 to {MAX_LABEL_CHARS} printable characters (got {n})"),
                    ));
                }
                Some(s)
            }
            Some(_) => {
                return Err(FieldError::new(format!("{at}.label"), "must be a string"));
            }
        };
        let settings = serde_json::Value::Object(obj);
        let planner: PlannerSpec =
            crate::field::from_value(settings.clone()).map_err(|e| e.within(&at))?;
        if planner.seed.is_some() {
            return Err(FieldError::new(
                format!("{at}.seed"),
                "each run's seed comes from `seeds`; leave it out here",
            ));
        }
        Ok(Self {
            label,
            planner,
            settings,
        })
    }
}

/// An algorithm's wire name (`rrt-star`).
pub fn algorithm_name(a: Algorithm) -> String {
    serde_json::to_value(a)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

/// `seeds`: a list of seeds, or a count `n` for the seeds `0..n`.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[serde(untagged)]
pub enum Seeds {
    /// The seeds, in run order (repeats allowed).
    List(Vec<u64>),
    /// `n`: the seeds 0, 1, ..., n - 1.
    Count(u64),
}

impl Seeds {
    pub fn decode(value: serde_json::Value) -> Result<Self, FieldError> {
        let takes = "takes a list of seeds (integers >= 0) or a count n for the seeds 0..n";
        let seeds = match value {
            serde_json::Value::Number(_) => Seeds::Count(
                value
                    .as_u64()
                    .ok_or_else(|| FieldError::new("seeds", takes))?,
            ),
            serde_json::Value::Array(items) => {
                let mut list = Vec::with_capacity(items.len());
                for (i, v) in items.iter().enumerate() {
                    list.push(v.as_u64().ok_or_else(|| {
                        FieldError::new(format!("seeds[{i}]"), "must be an integer >= 0")
                    })?);
                }
                Seeds::List(list)
            }
            _ => return Err(FieldError::new("seeds", takes)),
        };
        let n = seeds.len();
        if !(1..=MAX_SEEDS).contains(&n) {
            return Err(FieldError::new(
                "seeds",
                format!("takes 1 to {MAX_SEEDS} seeds (got {n})"),
            ));
        }
        Ok(seeds)
    }

    /// How many seeds (without listing them).
    pub fn len(&self) -> u64 {
        match self {
            Seeds::List(l) => l.len() as u64,
            Seeds::Count(n) => *n,
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The seeds in run order.
    pub fn values(&self) -> Vec<u64> {
        match self {
            Seeds::List(l) => l.clone(),
            Seeds::Count(n) => (0..*n).collect(),
        }
    }
}

/// `budget`: each run's limits where its entry does not set its own.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RunBudget {
    /// Each run's `planner.max_iterations` (expansions; RRT family: samples).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_iterations: Option<u64>,
    /// Each run's `planner.time_limit_ms` (capped by the server's
    /// `--max-plan-time-ms`). A run that a time limit ends is not repeatable bit for
    /// bit; bound sampling planners by `max_iterations` for that.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_limit_ms: Option<u64>,
}

impl RunBudget {
    pub fn errors(&self) -> Vec<FieldError> {
        [
            ("budget.max_iterations", self.max_iterations),
            ("budget.time_limit_ms", self.time_limit_ms),
        ]
        .into_iter()
        .filter(|(_, v)| *v == Some(0))
        .map(|(f, _)| FieldError::new(f, "must be at least 1"))
        .collect()
    }
}

/// Entry `i`'s problem named as the request sent it: `planner.x` is
/// `planners[i].x` (in the errors and the detail).
pub fn within_entry(mut p: Problem, i: usize) -> Problem {
    let to = format!("planners[{i}]");
    for e in &mut p.errors {
        if let Some(rest) = e.field.strip_prefix("planner") {
            e.field = format!("{to}{rest}");
        }
    }
    p.detail = p.detail.replace("planner.", &format!("{to}."));
    p
}

/// A finished `benchmark` job's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct BenchmarkResult {
    /// One record per run, entry by entry, each entry's seeds in order.
    pub runs: Vec<RunRecord>,
    /// One entry per entry of `planners`, in order.
    pub summary: Vec<PlannerSummary>,
    /// What `cost` is in: the request's cost model, and its unit (`m`, `Wh`, `s`).
    pub cost_model: CostModel,
    /// `m` (weighted metres), `Wh` or `s`.
    pub cost_unit: String,
    /// How quartiles and medians are computed: `linear` (Hyndman and Fan's
    /// definition 7, numpy's default).
    pub quantiles: String,
    /// Totals over every run.
    pub stats: BenchmarkStats,
}

/// A benchmark's totals (`stats.expanded` is also the finished job's
/// `progress.expanded`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct BenchmarkStats {
    /// Nodes expanded (RRT family: iterations) by all runs together.
    pub expanded: u64,
    /// Wall time of all runs together, milliseconds.
    pub wall_ms: f64,
}

/// What one run of one entry with one seed gave.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RunRecord {
    /// The entry's label.
    pub label: String,
    /// The algorithm's name.
    pub planner: Algorithm,
    /// The entry's settings as sent (less `label`).
    #[schema(value_type = Object)]
    pub settings: serde_json::Value,
    /// The run's `planner.seed` (grid planners and Hybrid-A* ignore it).
    pub seed: u64,
    /// Whether the run found a path (and, with `simulate`, simulated it).
    pub succeeded: bool,
    /// `succeeded`, or the kind of the problem the run failed with (`no-path`,
    /// `budget-exhausted`, `iteration-limit`, `deadline-exceeded`, ...).
    pub status: String,
    /// Why the run failed (the problem's detail); absent when it succeeded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// `path.cost` (absent when the run failed).
    pub cost: Option<f64>,
    /// `path.length_m`.
    pub length_m: Option<f64>,
    /// `path.energy_wh`.
    pub energy_wh: Option<f64>,
    /// `path.time_s`.
    pub time_s: Option<f64>,
    /// `stats.plan_ms`: the planner's own wall time (absent when it failed).
    pub plan_ms: Option<f64>,
    /// `stats.expanded`: nodes expanded (RRT family: iterations).
    pub expanded: Option<u64>,
    /// RRT family: `sampling.iterations`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub iterations: Option<u64>,
    /// Wall time of the whole run (setup, plan, simulation), milliseconds; given
    /// for failed runs too.
    pub wall_ms: f64,
    /// With `simulate`: what the rover simulation made of the path.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub simulation: Option<RunSimulation>,
}

/// The simulation metrics a record keeps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RunSimulation {
    /// The rover reached the goal.
    pub reached_goal: bool,
    /// The verdict: no limit broken.
    pub feasible: bool,
    /// Simulated driving time, s.
    pub duration_s: f64,
    /// Simulated energy, Wh.
    pub energy_wh: f64,
}

impl RunRecord {
    /// The record of a run that planned `p` (and simulated it as `sim`).
    pub fn of_result(
        head: RunHead,
        p: &PlanOutput,
        sim: Option<&SimulationResult>,
        wall_ms: f64,
    ) -> Self {
        Self {
            succeeded: true,
            status: "succeeded".into(),
            reason: None,
            cost: Some(p.path.cost),
            length_m: Some(p.path.length_m),
            energy_wh: Some(p.path.energy_wh),
            time_s: Some(p.path.time_s),
            plan_ms: Some(p.stats.plan_ms),
            expanded: Some(p.stats.expanded),
            iterations: p.sampling.as_ref().map(|s| s.iterations),
            wall_ms,
            simulation: sim.map(|s| RunSimulation {
                reached_goal: s.metrics.reached_goal,
                feasible: s.verdict.feasible,
                duration_s: s.metrics.duration_s,
                energy_wh: s.metrics.energy_wh,
            }),
            ..head.record()
        }
    }

    /// The record of a run that failed with `p`.
    pub fn of_problem(head: RunHead, p: &Problem, wall_ms: f64) -> Self {
        Self {
            status: p.kind().to_string(),
            reason: Some(p.detail.clone()),
            wall_ms,
            ..head.record()
        }
    }
}

/// Who ran: the entry and the seed.
pub struct RunHead {
    pub label: String,
    pub planner: Algorithm,
    pub settings: serde_json::Value,
    pub seed: u64,
}

impl RunHead {
    fn record(self) -> RunRecord {
        RunRecord {
            label: self.label,
            planner: self.planner,
            settings: self.settings,
            seed: self.seed,
            succeeded: false,
            status: String::new(),
            reason: None,
            cost: None,
            length_m: None,
            energy_wh: None,
            time_s: None,
            plan_ms: None,
            expanded: None,
            iterations: None,
            wall_ms: 0.0,
            simulation: None,
        }
    }
}

/// One entry's runs summarised; the spreads are over its successful runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct PlannerSummary {
    /// The entry's label.
    pub label: String,
    /// The algorithm's name.
    pub planner: Algorithm,
    /// The entry's settings as sent (less `label`).
    #[schema(value_type = Object)]
    pub settings: serde_json::Value,
    /// Runs of this entry (one per seed).
    pub runs: usize,
    /// Runs that succeeded.
    pub successes: usize,
    /// `successes / runs`.
    pub success_rate: f64,
    /// `cost.median` (absent without a successful run).
    pub median_cost: Option<f64>,
    /// `cost.q1`.
    pub q1_cost: Option<f64>,
    /// `cost.q3`.
    pub q3_cost: Option<f64>,
    /// `plan_ms.median`.
    pub median_plan_ms: Option<f64>,
    /// Path cost over the successful runs.
    pub cost: Option<Spread>,
    /// Path length (2-D), m.
    pub length_m: Option<Spread>,
    /// Path energy, Wh.
    pub energy_wh: Option<Spread>,
    /// Path driving time, s.
    pub time_s: Option<Spread>,
    /// Planning time, ms.
    pub plan_ms: Option<Spread>,
}

impl PlannerSummary {
    /// The summary of one entry's records.
    pub fn of(entry: &BenchPlanner, records: &[RunRecord]) -> Self {
        let ok: Vec<&RunRecord> = records.iter().filter(|r| r.succeeded).collect();
        let spread = |f: fn(&RunRecord) -> Option<f64>| Spread::of(ok.iter().filter_map(|r| f(r)));
        let cost = spread(|r| r.cost);
        let plan_ms = spread(|r| r.plan_ms);
        Self {
            label: entry.name(),
            planner: entry.planner.algorithm,
            settings: entry.settings.clone(),
            runs: records.len(),
            successes: ok.len(),
            success_rate: if records.is_empty() {
                0.0
            } else {
                ok.len() as f64 / records.len() as f64
            },
            median_cost: cost.map(|s| s.median),
            q1_cost: cost.map(|s| s.q1),
            q3_cost: cost.map(|s| s.q3),
            median_plan_ms: plan_ms.map(|s| s.median),
            cost,
            length_m: spread(|r| r.length_m),
            energy_wh: spread(|r| r.energy_wh),
            time_s: spread(|r| r.time_s),
            plan_ms,
        }
    }
}

/// The CSV's columns, in order.
pub const CSV_COLUMNS: [&str; 18] = [
    "label",
    "planner",
    "seed",
    "succeeded",
    "status",
    "cost",
    "length_m",
    "energy_wh",
    "time_s",
    "plan_ms",
    "expanded",
    "iterations",
    "wall_ms",
    "sim_reached_goal",
    "sim_feasible",
    "sim_duration_s",
    "sim_energy_wh",
    "reason",
];

impl BenchmarkResult {
    /// Nodes expanded by all runs together.
    pub fn expanded(&self) -> u64 {
        self.stats.expanded
    }

    /// The records as CSV (RFC 4180, a header line first): numbers in Rust's
    /// shortest form that reads back to the same `f64`, empty where absent.
    pub fn csv(&self) -> String {
        let mut w = csv::Writer::from_writer(Vec::new());
        let num = |v: Option<f64>| v.map(|x| x.to_string()).unwrap_or_default();
        let int = |v: Option<u64>| v.map(|x| x.to_string()).unwrap_or_default();
        let flag = |v: Option<bool>| v.map(|x| x.to_string()).unwrap_or_default();
        // Writing to memory cannot fail.
        let _ = w.write_record(CSV_COLUMNS);
        for r in &self.runs {
            let s = r.simulation.as_ref();
            let _ = w.write_record([
                r.label.clone(),
                algorithm_name(r.planner),
                r.seed.to_string(),
                r.succeeded.to_string(),
                r.status.clone(),
                num(r.cost),
                num(r.length_m),
                num(r.energy_wh),
                num(r.time_s),
                num(r.plan_ms),
                int(r.expanded),
                int(r.iterations),
                r.wall_ms.to_string(),
                flag(s.map(|s| s.reached_goal)),
                flag(s.map(|s| s.feasible)),
                num(s.map(|s| s.duration_s)),
                num(s.map(|s| s.energy_wh)),
                r.reason.clone().unwrap_or_default(),
            ]);
        }
        let bytes = w.into_inner().unwrap_or_default();
        String::from_utf8(bytes).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entries_and_seeds_name_their_errors() {
        let e = BenchPlanner::decode(2, serde_json::json!({"algorithm": "bogus"})).unwrap_err();
        assert_eq!(e.field, "planners[2].algorithm");
        let e = BenchPlanner::decode(0, serde_json::json!({"seed": 3})).unwrap_err();
        assert_eq!(e.field, "planners[0].seed");
        let e = BenchPlanner::decode(1, serde_json::json!({"label": ""})).unwrap_err();
        assert_eq!(e.field, "planners[1].label");
        let ok = BenchPlanner::decode(0, serde_json::json!({"algorithm": "rrt-star"})).unwrap();
        assert_eq!(ok.name(), "rrt-star");
        assert_eq!(ok.settings, serde_json::json!({"algorithm": "rrt-star"}));
        assert_eq!(
            Seeds::decode(serde_json::json!(3)).unwrap().values(),
            [0, 1, 2]
        );
        assert_eq!(
            Seeds::decode(serde_json::json!([1, -1])).unwrap_err().field,
            "seeds[1]"
        );
        assert_eq!(
            Seeds::decode(serde_json::json!(0)).unwrap_err().field,
            "seeds"
        );
        assert_eq!(
            Seeds::decode(serde_json::json!(MAX_SEEDS + 1))
                .unwrap_err()
                .field,
            "seeds"
        );
    }
}
