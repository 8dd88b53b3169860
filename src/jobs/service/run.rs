//! Running one job: [`SingleJob`] (a request validated against its terrain) and
//! its run step, shared by the service's planner threads and `run_once` (the
//! `plan` command), so both give identical results, and by a benchmark's runs,
//! so each equals its separate job. The one place `jobs` meets the grid
//! planner's validated setup.

use super::config::ServiceConfig;
use super::cost_distance;
use crate::field::FieldError;
use crate::jobs::cost_distance::StoredRaster;
use crate::jobs::job::{JobOutput, JobResult, TourOut};
use crate::jobs::problem::Problem;
use crate::jobs::request::JobRequest;
use crate::jobs::tasks::Task;
use crate::plan::prepare::Prepared;
use crate::plan::tour::End;
use crate::plan::zones::UserLayers;
use crate::plan::{self, Budget};
use crate::rover::{self, SimulationSettings};
use crate::terrain::Terrain;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// One job's work: a path, tour, reachability or matrix.
pub(super) struct SingleJob {
    pub(super) terrain: Arc<Terrain>,
    setup: Prepared,
    waypoints: usize,
    max_iterations: Option<u64>,
    time_limit: Duration,
    simulate: Option<SimulationSettings>,
    /// A tour's ending; its goals' order is found when the job runs.
    tour: Option<End>,
    task: Task,
    max_cost: Option<f64>,
    isochrones: Vec<f64>,
    /// A matrix's sources (the rest of its stops are its targets).
    sources: usize,
    paths: bool,
}

/// What a job run produced: the result, and a reachability job's raster, which is
/// stored beside it.
pub(super) struct Finished {
    pub(super) output: JobOutput,
    pub(super) raster: Option<StoredRaster>,
}

impl SingleJob {
    /// Validates a request against its terrain: the planner's checks, the memory
    /// limit, and the time limit under the server's cap.
    pub(super) fn new(
        terrain: Arc<Terrain>,
        layers: &UserLayers,
        req: &JobRequest,
        config: &ServiceConfig,
    ) -> Result<Self, Problem> {
        let max_plan_time = config.max_plan_time;
        let plan_req = req.plan_request();
        let stops = req.stops();
        let setup =
            plan::prepare::prepare_with(&terrain, &plan_req, layers).map_err(|e| match e {
                plan::PlanError::Invalid(errs) => plan::PlanError::Invalid(
                    errs.into_iter().filter_map(|e| stops.rename(e)).collect(),
                ),
                e => e,
            })?;
        let need = if req.task == Task::Path {
            plan::memory::estimate(terrain.grid.len(), &plan_req)
        } else {
            plan::memory::estimate_cost_distance(terrain.grid.len())
        };
        if need.bytes > config.max_job_memory {
            return Err(memory_problem(&need, config.max_job_memory));
        }
        if req.simulate.is_some() && req.task == Task::Path && setup.start() == setup.goal() {
            return Err(Problem::invalid(vec![FieldError::new(
                "simulate",
                "start and goal are the same cell: there is no path to drive",
            )]));
        }
        let time_limit = req.planner.time_limit_ms.map_or(max_plan_time, |ms| {
            Duration::from_millis(ms).min(max_plan_time)
        });
        Ok(Self {
            terrain,
            setup,
            waypoints: req.waypoints,
            max_iterations: req.planner.max_iterations,
            time_limit,
            simulate: req.simulate.clone(),
            tour: req.tour_end(),
            task: req.task,
            max_cost: req.max_cost,
            isochrones: req.isochrones.clone(),
            sources: req.sources.len(),
            paths: req.paths,
        })
    }

    /// Plans (and simulates, if asked) under `budget`, stopping at the job's time
    /// limit or `deadline`, whichever comes first.
    pub(super) fn run(
        &self,
        budget: &Budget,
        deadline: Option<Instant>,
    ) -> Result<Finished, Problem> {
        let by_limit = Instant::now() + self.time_limit;
        let budget = Budget {
            max_expansions: self.max_iterations,
            deadline: Some(deadline.map_or(by_limit, |d| d.min(by_limit))),
            ..budget.clone()
        };
        let (t, g) = (&*self.terrain, &self.setup);
        let (output, raster) = match (self.task, g) {
            (Task::Reachability, Prepared::Grid(g)) => {
                let (out, raster) =
                    cost_distance::reachability(t, g, self.max_cost, &self.isochrones, &budget)?;
                (JobOutput::Reachability(out), Some(raster))
            }
            (Task::Matrix, Prepared::Grid(g)) => {
                let out = cost_distance::cost_matrix(t, g, self.sources, self.paths, &budget)?;
                (JobOutput::Matrix(out), None)
            }
            _ => (JobOutput::Path(Box::new(self.run_path(&budget)?)), None),
        };
        Ok(Finished { output, raster })
    }

    /// A path or a tour.
    fn run_path(&self, budget: &Budget) -> Result<JobResult, Problem> {
        let budget = budget.clone();
        let (plan, tour) = match (self.tour, &self.setup) {
            (Some(end), Prepared::Grid(g)) => {
                let (ordered, t) =
                    plan::grid::ordered::order_goals(&self.terrain, g, end, &budget)?;
                let setup = Prepared::Grid(ordered);
                let plan = plan::solve(&self.terrain, &setup, self.waypoints, &budget)?;
                let out = TourOut {
                    order: t.order.iter().map(|g| g - 1).collect(),
                    total_cost: t.cost,
                    exact: t.exact,
                    lower_bound: t.lower_bound,
                    legs: plan.legs.clone(),
                    ending: match end {
                        End::Open => "open",
                        End::Return => "return",
                        End::Fixed => "fixed",
                    }
                    .into(),
                };
                (plan, Some(out))
            }
            _ => (
                plan::solve(&self.terrain, &self.setup, self.waypoints, &budget)?,
                None,
            ),
        };
        let simulation = match &self.simulate {
            Some(s) => Some(
                rover::simulate(&self.terrain, &plan.path.points, s)
                    .map_err(|e| Problem::invalid(vec![e.within("simulate")]))?,
            ),
            None => None,
        };
        Ok(JobResult {
            plan,
            simulation,
            crs: self.terrain.grid.crs().cloned(),
            tour,
        })
    }
}

/// A job whose estimated memory is over the limit: 413, naming the input to shrink.
fn memory_problem(need: &plan::memory::MemoryEstimate, limit: u64) -> Problem {
    let mib = |b: u64| b as f64 / (1u64 << 20) as f64;
    let detail = format!(
        "the job needs an estimated {:.1} MiB ({:.1} MiB for the terrain's cells, {:.1} MiB for the iteration cap), over max_job_memory = {:.1} MiB; reduce `{}`",
        mib(need.bytes),
        mib(need.per_cell_bytes),
        mib(need.per_iteration_bytes),
        mib(limit),
        need.driven_by
    );
    Problem {
        errors: vec![FieldError::new(need.driven_by, detail.clone())],
        ..Problem::new(
            "job-too-large",
            "The job needs more memory than the server allows a job",
            413,
            detail,
        )
    }
}
