//! The job service: validates and admits jobs, queues them (bounded), runs them on
//! a rayon pool and keeps their state. Results live in memory for now.

use super::job::{JobProgress, JobResult, JobStatus, JobView};
use super::problem::Problem;
use super::request::JobRequest;
use super::terrains::{TerrainInfo, TerrainRegistry};
use crate::field::FieldError;
use crate::plan::grid::GridProblem;
use crate::plan::{self, Budget, PlanError, StopReason};
use crate::rover::{self, SimulationSettings};
use crate::terrain::{Terrain, TerrainError, TerrainSpec};
use parking_lot::Mutex;
use std::collections::{HashMap, VecDeque};
use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime};
use uuid::Uuid;

/// Limits and sizes of the service (see `config` for where they come from).
#[derive(Debug, Clone)]
pub struct ServiceConfig {
    /// Worker threads in the planning pool.
    pub workers: usize,
    /// Jobs that may wait in the queue (running ones not counted).
    pub queue_capacity: usize,
    /// Largest terrain, in cells.
    pub max_cells: usize,
    /// Server cap on a job's planning time.
    pub max_plan_time: Duration,
}

impl Default for ServiceConfig {
    fn default() -> Self {
        Self {
            workers: std::thread::available_parallelism().map_or(2, |n| n.get()),
            queue_capacity: 64,
            max_cells: 4096 * 4096,
            max_plan_time: Duration::from_secs(60),
        }
    }
}

/// A job ready to run: its terrain resolved and its problem validated at admission.
struct Prepared {
    terrain: Arc<Terrain>,
    problem: GridProblem,
    waypoints: usize,
    max_iterations: Option<u64>,
    time_limit: Duration,
    simulate: Option<SimulationSettings>,
}

struct Record {
    status: JobStatus,
    created_at: SystemTime,
    started_at: Option<SystemTime>,
    finished_at: Option<SystemTime>,
    prepared: Arc<Prepared>,
    budget: Budget,
    result: Option<Arc<JobResult>>,
    error: Option<Problem>,
}

struct Inner {
    config: ServiceConfig,
    jobs: Mutex<HashMap<Uuid, Record>>,
    queue: Mutex<VecDeque<Uuid>>,
    pool: rayon::ThreadPool,
    terrains: TerrainRegistry,
}

/// Cheap to clone; all clones share one service.
#[derive(Clone)]
pub struct Service {
    inner: Arc<Inner>,
}

fn rfc3339(t: SystemTime) -> String {
    humantime::format_rfc3339_millis(t).to_string()
}

/// Resolves a terrain description and validates the request against it. Shared by
/// the service and the `plan` command, so both give identical results.
fn prepare(
    terrain: Arc<Terrain>,
    req: &JobRequest,
    max_plan_time: Duration,
) -> Result<Prepared, Problem> {
    let plan_req = req.plan_request();
    let problem = plan::prepare(&terrain, &plan_req).map_err(plan_problem)?;
    if req.simulate.is_some() && problem.start == problem.goal {
        return Err(Problem::invalid(vec![FieldError::new(
            "simulate",
            "start and goal are the same cell: there is no path to drive",
        )]));
    }
    let time_limit = req.planner.time_limit_ms.map_or(max_plan_time, |ms| {
        Duration::from_millis(ms).min(max_plan_time)
    });
    Ok(Prepared {
        terrain,
        problem,
        waypoints: req.waypoints,
        max_iterations: req.planner.max_iterations,
        time_limit,
        simulate: req.simulate.clone(),
    })
}

fn terrain_problem(e: TerrainError) -> Problem {
    match e {
        TerrainError::Invalid(f) => Problem::invalid(vec![f.within("terrain")]),
        TerrainError::Stored(id) => Problem::not_found("terrain", &id),
    }
}

/// Maps a planning failure to its problem.
pub fn plan_problem(e: PlanError) -> Problem {
    match e {
        PlanError::Invalid(errs) => Problem::invalid(errs),
        PlanError::NoPath { detail, .. } => Problem::new("no-path", "No path exists", 422, detail),
        PlanError::Stopped { reason, expanded } => match reason {
            StopReason::Cancelled => Problem::new(
                "cancelled",
                "The job was cancelled",
                409,
                format!("cancelled after {expanded} expansions"),
            ),
            StopReason::Deadline => Problem::new(
                "deadline-exceeded",
                "The planning time limit was reached",
                422,
                format!(
                    "stopped at the time limit after {expanded} expansions (planner.time_limit_ms or the server cap)"
                ),
            ),
            StopReason::ExpansionLimit => Problem::new(
                "iteration-limit",
                "The expansion limit was reached",
                422,
                format!("stopped after {expanded} expansions (planner.max_iterations)"),
            ),
        },
    }
}

fn run_prepared(p: &Prepared, budget: &Budget) -> Result<JobResult, Problem> {
    let budget = Budget {
        max_expansions: p.max_iterations,
        deadline: Some(Instant::now() + p.time_limit),
        ..budget.clone()
    };
    let plan = plan::solve(&p.terrain, &p.problem, p.waypoints, &budget).map_err(plan_problem)?;
    let simulation = match &p.simulate {
        Some(s) => Some(
            rover::simulate(&p.terrain, &plan.path.points, s)
                .map_err(|e| Problem::invalid(vec![e.within("simulate")]))?,
        ),
        None => None,
    };
    Ok(JobResult { plan, simulation })
}

/// Runs one request to completion without a server (`rover-planner plan`). Stored
/// terrains are not reachable from here.
pub fn run_once(req: &JobRequest, config: &ServiceConfig) -> Result<JobResult, Problem> {
    let grid = req.terrain.build(config.max_cells).map_err(|e| match e {
        TerrainError::Stored(id) => Problem::invalid(vec![FieldError::new(
            "terrain.id",
            format!("stored terrain {id} needs a running server; give the terrain inline"),
        )]),
        e => terrain_problem(e),
    })?;
    let p = prepare(Arc::new(Terrain::new(grid)), req, config.max_plan_time)?;
    run_prepared(&p, &Budget::default())
}

impl Service {
    pub fn new(config: ServiceConfig) -> Self {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(config.workers.max(1))
            .thread_name(|i| format!("planner-{i}"))
            .build()
            .expect("the planner thread pool starts");
        Self {
            inner: Arc::new(Inner {
                config,
                jobs: Mutex::new(HashMap::new()),
                queue: Mutex::new(VecDeque::new()),
                pool,
                terrains: TerrainRegistry::default(),
            }),
        }
    }

    pub fn config(&self) -> &ServiceConfig {
        &self.inner.config
    }

    /// Stores a terrain description (blocking: generators and layers take time).
    pub fn add_terrain(&self, spec: &TerrainSpec) -> Result<(TerrainInfo, bool), Problem> {
        let grid = spec
            .build(self.inner.config.max_cells)
            .map_err(terrain_problem)?;
        let (t, created) = self.inner.terrains.insert(grid);
        Ok((TerrainInfo::of(&t), created))
    }

    pub fn terrain(&self, id: &str) -> Option<TerrainInfo> {
        self.inner.terrains.get(id).map(|t| TerrainInfo::of(&t))
    }

    pub(crate) fn resolve(&self, spec: &TerrainSpec) -> Result<Arc<Terrain>, Problem> {
        match spec {
            TerrainSpec::Stored(r) => self
                .inner
                .terrains
                .get(&r.id)
                .ok_or_else(|| Problem::not_found("terrain", &r.id)),
            inline => {
                let grid = inline
                    .build(self.inner.config.max_cells)
                    .map_err(terrain_problem)?;
                Ok(Arc::new(Terrain::new(grid)))
            }
        }
    }

    /// Validates a request against its terrain and queues it (blocking). Fails with
    /// 422 for a request that cannot run and 429 when the queue is full.
    pub fn submit(&self, req: &JobRequest) -> Result<JobView, Problem> {
        let terrain = self.resolve(&req.terrain)?;
        let prepared = Arc::new(prepare(terrain, req, self.inner.config.max_plan_time)?);
        let id = Uuid::new_v4();
        {
            let mut queue = self.inner.queue.lock();
            if queue.len() >= self.inner.config.queue_capacity {
                return Err(Problem::queue_full(self.inner.config.queue_capacity, 1));
            }
            self.inner.jobs.lock().insert(
                id,
                Record {
                    status: JobStatus::Queued,
                    created_at: SystemTime::now(),
                    started_at: None,
                    finished_at: None,
                    prepared,
                    budget: Budget::default(),
                    result: None,
                    error: None,
                },
            );
            queue.push_back(id);
        }
        let inner = self.inner.clone();
        self.inner
            .pool
            .spawn_fifo(move || Service { inner }.run_next());
        Ok(self.get(&id).expect("the job was just stored"))
    }

    /// Takes the job at the head of the queue and runs it.
    fn run_next(&self) {
        let Some(id) = self.inner.queue.lock().pop_front() else {
            return;
        };
        let (prepared, budget) = {
            let mut jobs = self.inner.jobs.lock();
            let Some(rec) = jobs.get_mut(&id) else { return };
            if rec.status != JobStatus::Queued {
                return;
            }
            rec.status = JobStatus::Running;
            rec.started_at = Some(SystemTime::now());
            (rec.prepared.clone(), rec.budget.clone())
        };
        let outcome = run_prepared(&prepared, &budget);
        let mut jobs = self.inner.jobs.lock();
        let Some(rec) = jobs.get_mut(&id) else { return };
        rec.finished_at = Some(SystemTime::now());
        match outcome {
            Ok(out) => {
                rec.status = JobStatus::Succeeded;
                rec.result = Some(Arc::new(out));
            }
            Err(p) => {
                rec.status = if p.kind() == "cancelled" {
                    JobStatus::Cancelled
                } else {
                    JobStatus::Failed
                };
                rec.error = Some(p);
            }
        }
    }

    pub fn get(&self, id: &Uuid) -> Option<JobView> {
        let jobs = self.inner.jobs.lock();
        let rec = jobs.get(id)?;
        Some(JobView {
            id: id.to_string(),
            status: rec.status,
            created_at: rfc3339(rec.created_at),
            started_at: rec.started_at.map(rfc3339),
            finished_at: rec.finished_at.map(rfc3339),
            progress: JobProgress {
                expanded: rec
                    .result
                    .as_ref()
                    .map_or_else(|| rec.budget.progress.get(), |r| r.plan.stats.expanded),
            },
            terrain_id: rec.prepared.terrain.id.clone(),
            result: rec.result.as_deref().cloned(),
            error: rec.error.clone(),
        })
    }

    /// Cancels a queued job at once, or asks a running one to stop; a finished job
    /// is left as it is.
    pub fn cancel(&self, id: &Uuid) -> Option<JobView> {
        {
            // Lock order everywhere: queue, then jobs.
            let mut queue = self.inner.queue.lock();
            let mut jobs = self.inner.jobs.lock();
            let rec = jobs.get_mut(id)?;
            match rec.status {
                JobStatus::Queued => {
                    rec.status = JobStatus::Cancelled;
                    rec.finished_at = Some(SystemTime::now());
                    rec.error = Some(Problem::new(
                        "cancelled",
                        "The job was cancelled",
                        409,
                        "cancelled before it started",
                    ));
                    queue.retain(|q| q != id);
                }
                JobStatus::Running => rec.budget.cancel.cancel(),
                _ => {}
            }
        }
        self.get(id)
    }

    /// Jobs waiting to run.
    pub fn queue_depth(&self) -> usize {
        self.inner.queue.lock().len()
    }
}
