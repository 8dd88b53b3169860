//! Running a benchmark: every entry of `planners` once per seed, one after the
//! other on the job's planner thread. Each run is the path job
//! [`JobRequest::benchmark_run`] makes, validated and run by [`SingleJob`] as
//! that job would be on its own, so a run's record equals the separate job's
//! result bit for bit (all but `plan_ms`, a measured time).
//!
//! Runs are made ready one at a time, when they start: a ready job holds its
//! setup (a keep-out overlay is a byte or more per cell), and a benchmark may
//! have hundreds of runs.

use super::config::ServiceConfig;
use super::run::{Finished, SingleJob};
use crate::field::FieldError;
use crate::jobs::benchmark::{
    BenchmarkResult, BenchmarkStats, PlannerSummary, RunHead, RunRecord, within_entry,
};
use crate::jobs::cost_distance::unit;
use crate::jobs::job::JobOutput;
use crate::jobs::problem::Problem;
use crate::jobs::request::JobRequest;
use crate::plan::Budget;
use crate::plan::zones::UserLayers;
use crate::terrain::Terrain;
use std::sync::Arc;
use std::time::Instant;

/// A benchmark whose entries have each been validated against the terrain.
pub(super) struct BenchmarkJob {
    terrain: Arc<Terrain>,
    layers: UserLayers,
    config: ServiceConfig,
    req: JobRequest,
    seeds: Vec<u64>,
}

impl BenchmarkJob {
    /// Checks the number of runs against `--max-benchmark-runs`, then each entry
    /// as the path job of its first seed would be checked (the seed changes no
    /// check), its errors named `planners[i].x`.
    pub(super) fn new(
        terrain: Arc<Terrain>,
        layers: &UserLayers,
        req: &JobRequest,
        config: &ServiceConfig,
    ) -> Result<Self, Problem> {
        let Some(seeds) = &req.seeds else {
            return Err(Problem::invalid(vec![FieldError::new(
                "seeds",
                "a benchmark needs its seeds",
            )]));
        };
        let runs = req.planners.len() as u64 * seeds.len();
        if runs > config.max_benchmark_runs {
            return Err(too_many_runs(req.planners.len(), seeds.len(), config));
        }
        let seeds = seeds.values();
        let mut errors: Vec<FieldError> = Vec::new();
        for i in 0..req.planners.len() {
            let run = req.benchmark_run(i, seeds[0]);
            match SingleJob::new(terrain.clone(), layers, &run, config) {
                Ok(_) => {}
                Err(p) if p.kind() == "invalid-request" => {
                    for e in within_entry(p, i).errors {
                        if !errors.contains(&e) {
                            errors.push(e);
                        }
                    }
                }
                Err(p) => return Err(within_entry(p, i)),
            }
        }
        if !errors.is_empty() {
            return Err(Problem::invalid(errors));
        }
        Ok(Self {
            terrain,
            layers: layers.clone(),
            config: config.clone(),
            req: req.clone(),
            seeds,
        })
    }

    pub(super) fn terrain(&self) -> &Arc<Terrain> {
        &self.terrain
    }

    /// Runs every entry with every seed under `budget` (each run under its own
    /// limits, as its path job would). A run that fails is a record saying why;
    /// cancellation or the job's `deadline` ends the whole benchmark.
    pub(super) fn run(
        &self,
        budget: &Budget,
        deadline: Option<Instant>,
    ) -> Result<Finished, Problem> {
        let began = Instant::now();
        let total = self.req.planners.len() * self.seeds.len();
        let mut runs = Vec::with_capacity(total);
        let mut summary = Vec::with_capacity(self.req.planners.len());
        for (i, entry) in self.req.planners.iter().enumerate() {
            let first = runs.len();
            for &seed in &self.seeds {
                let done = runs.len();
                if budget.cancel.is_cancelled() {
                    return Err(Problem::cancelled(&format!(
                        "cancelled after {done} of {total} runs"
                    )));
                }
                let past = || deadline.is_some_and(|d| Instant::now() >= d);
                if past() {
                    return Err(deadline_passed(done, total));
                }
                let t0 = Instant::now();
                let run = self.req.benchmark_run(i, seed);
                let outcome =
                    SingleJob::new(self.terrain.clone(), &self.layers, &run, &self.config)
                        .and_then(|job| job.run(budget, deadline));
                let wall_ms = t0.elapsed().as_secs_f64() * 1e3;
                let head = RunHead {
                    label: entry.name(),
                    planner: entry.planner.algorithm,
                    settings: entry.settings.clone(),
                    seed,
                };
                runs.push(match outcome {
                    Ok(Finished {
                        output: JobOutput::Path(r),
                        ..
                    }) => RunRecord::of_result(head, &r.plan, r.simulation.as_ref(), wall_ms),
                    Ok(_) => return Err(Problem::internal("a benchmark run gave no path result")),
                    Err(p) if p.kind() == "cancelled" => {
                        return Err(Problem::cancelled(&format!(
                            "cancelled during run {} of {total}",
                            done + 1
                        )));
                    }
                    Err(p) if p.kind() == "deadline-exceeded" && past() => {
                        return Err(deadline_passed(done, total));
                    }
                    Err(p) => RunRecord::of_problem(head, &p, wall_ms),
                });
            }
            summary.push(PlannerSummary::of(entry, &runs[first..]));
        }
        let model = self.req.cost.model;
        let stats = BenchmarkStats {
            expanded: runs.iter().filter_map(|r| r.expanded).sum(),
            wall_ms: began.elapsed().as_secs_f64() * 1e3,
        };
        let result = BenchmarkResult {
            stats,
            runs,
            summary,
            cost_model: model,
            cost_unit: unit(model).into(),
            quantiles: "linear".into(),
        };
        Ok(Finished {
            output: JobOutput::Benchmark(result),
            raster: None,
        })
    }
}

/// The job's own deadline passed between or during runs.
fn deadline_passed(done: usize, total: usize) -> Problem {
    Problem::deadline_exceeded(format!(
        "the job's deadline passed after {done} of {total} runs (deadline_ms)"
    ))
}

/// More runs than `--max-benchmark-runs`: 422, naming `seeds` and `planners`.
fn too_many_runs(planners: usize, seeds: u64, config: &ServiceConfig) -> Problem {
    let max = config.max_benchmark_runs;
    let detail = format!(
        "{planners} planners x {seeds} seeds = {} runs, over max_benchmark_runs = {max}; give fewer seeds or planners",
        planners as u64 * seeds
    );
    Problem {
        errors: vec![
            FieldError::new("seeds", detail.clone()),
            FieldError::new("planners", detail.clone()),
        ],
        ..Problem::new(
            "benchmark-too-large",
            "The benchmark has more runs than the server allows",
            422,
            detail,
        )
    }
}
