//! The job service: validates and admits jobs, queues them (bounded), runs them on
//! a rayon pool and keeps their state. Results live in memory for now.

use super::job::{JobProgress, JobStatus, JobView};
use super::problem::Problem;
use super::request::JobRequest;
use super::terrains::{
    DEFAULT_CACHE_BYTES, RegistryConfig, StoreError, TerrainInfo, TerrainRegistry,
};
use crate::field::FieldError;
use crate::plan::grid::GridProblem;
use crate::plan::{self, Budget, PlanError, PlanOutput, StopReason};
use crate::terrain::io::{Format, ImportError, ImportErrorKind, ImportOptions};
use crate::terrain::{Terrain, TerrainError, TerrainSpec};
use parking_lot::Mutex;
use std::collections::{HashMap, VecDeque};
use std::path::PathBuf;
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
    /// Memory budget of the terrain cache, bytes (heights plus layers).
    pub terrain_cache_bytes: usize,
    /// Durable state; stored terrains persist under `<data_dir>/terrains`. `None`
    /// keeps terrains in memory only.
    pub data_dir: Option<PathBuf>,
}

impl Default for ServiceConfig {
    fn default() -> Self {
        Self {
            workers: std::thread::available_parallelism().map_or(2, |n| n.get()),
            queue_capacity: 64,
            max_cells: 4096 * 4096,
            max_plan_time: Duration::from_secs(60),
            terrain_cache_bytes: DEFAULT_CACHE_BYTES,
            data_dir: None,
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
}

struct Record {
    status: JobStatus,
    created_at: SystemTime,
    started_at: Option<SystemTime>,
    finished_at: Option<SystemTime>,
    prepared: Arc<Prepared>,
    budget: Budget,
    result: Option<Arc<PlanOutput>>,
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
    let time_limit = req.planner.time_limit_ms.map_or(max_plan_time, |ms| {
        Duration::from_millis(ms).min(max_plan_time)
    });
    Ok(Prepared {
        terrain,
        problem,
        waypoints: req.waypoints,
        max_iterations: req.planner.max_iterations,
        time_limit,
    })
}

/// Maps an import failure to its problem: 400 damaged, 415 a variant not read,
/// 422 unusable values, 413 over the cell limit; each names the field.
pub fn import_problem(e: ImportError) -> Problem {
    let ImportError { kind, error } = e;
    match kind {
        ImportErrorKind::Malformed => Problem::malformed(error),
        ImportErrorKind::Invalid => Problem::invalid(vec![error]),
        ImportErrorKind::Unsupported => Problem {
            errors: vec![error.clone()],
            ..Problem::new(
                "unsupported-terrain-format",
                "The terrain file uses a variant this service does not read",
                415,
                error.to_string(),
            )
        },
        ImportErrorKind::TooLarge => Problem {
            errors: vec![error.clone()],
            ..Problem::new(
                "payload-too-large",
                "The terrain is larger than the configured limits",
                413,
                error.to_string(),
            )
        },
    }
}

/// A storage failure: logged in full, reported without server paths.
fn store_problem(e: StoreError) -> Problem {
    tracing::error!(error = %e, "terrain storage failed");
    Problem::internal("terrain storage failed (the server log has the details)")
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

fn run_prepared(p: &Prepared, budget: &Budget) -> Result<PlanOutput, Problem> {
    let budget = Budget {
        max_expansions: p.max_iterations,
        deadline: Some(Instant::now() + p.time_limit),
        ..budget.clone()
    };
    plan::solve(&p.terrain, &p.problem, p.waypoints, &budget).map_err(plan_problem)
}

/// Runs one request to completion without a server (`rover-planner plan`). Stored
/// terrains are not reachable from here.
pub fn run_once(req: &JobRequest, config: &ServiceConfig) -> Result<PlanOutput, Problem> {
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
                jobs: Mutex::new(HashMap::new()),
                queue: Mutex::new(VecDeque::new()),
                pool,
                terrains: TerrainRegistry::new(RegistryConfig {
                    cache_bytes: config.terrain_cache_bytes,
                    dir: config.data_dir.as_ref().map(|d| d.join("terrains")),
                }),
                config,
            }),
        }
    }

    pub fn config(&self) -> &ServiceConfig {
        &self.inner.config
    }

    /// Stores a terrain description (blocking: generators and layers take time).
    /// Errors name fields relative to the description itself, which is the whole
    /// body of `POST /v1/terrains`.
    pub fn add_terrain(&self, spec: &TerrainSpec) -> Result<(TerrainInfo, bool), Problem> {
        let grid = spec
            .build(self.inner.config.max_cells)
            .map_err(|e| match e {
                TerrainError::Invalid(f) => Problem::invalid(vec![f]),
                TerrainError::Stored(id) => Problem::invalid(vec![FieldError::new(
                    "id",
                    format!("{id}: a terrain upload is a grid or a generator, not a reference"),
                )]),
            })?;
        let (_, info, created) = self.inner.terrains.insert(grid).map_err(store_problem)?;
        Ok(((*info).clone(), created))
    }

    /// Stores an uploaded terrain file (blocking): decodes it, refusing anything over
    /// `max_cells` from its header, then stores it as [`Service::add_terrain`] does.
    pub fn add_terrain_file(
        &self,
        format: Format,
        bytes: &[u8],
        options: &ImportOptions,
    ) -> Result<(TerrainInfo, bool), Problem> {
        let grid = crate::terrain::io::import(format, bytes, options, self.inner.config.max_cells)
            .map_err(import_problem)?;
        let (_, info, created) = self.inner.terrains.insert(grid).map_err(store_problem)?;
        Ok(((*info).clone(), created))
    }

    /// A stored terrain's description (blocking: it may be loaded from disk).
    pub fn terrain_info(&self, id: &str) -> Result<TerrainInfo, Problem> {
        match self.inner.terrains.info(id).map_err(store_problem)? {
            Some(info) => Ok((*info).clone()),
            None => Err(Problem::not_found("terrain", id)),
        }
    }

    /// As [`Service::terrain_info`], `None` for an unknown or unreadable terrain.
    pub fn terrain(&self, id: &str) -> Option<TerrainInfo> {
        self.terrain_info(id).ok()
    }

    /// A stored terrain with its layers (blocking: it may be loaded from disk).
    pub fn stored_terrain(&self, id: &str) -> Result<Arc<Terrain>, Problem> {
        self.inner
            .terrains
            .get(id)
            .map_err(store_problem)?
            .ok_or_else(|| Problem::not_found("terrain", id))
    }

    /// Forgets a stored terrain (404 if unknown); running jobs keep their copy.
    pub fn delete_terrain(&self, id: &str) -> Result<(), Problem> {
        if self.inner.terrains.delete(id).map_err(store_problem)? {
            Ok(())
        } else {
            Err(Problem::not_found("terrain", id))
        }
    }

    fn resolve(&self, spec: &TerrainSpec) -> Result<Arc<Terrain>, Problem> {
        match spec {
            TerrainSpec::Stored(r) => self.stored_terrain(&r.id),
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
                    .map_or_else(|| rec.budget.progress.get(), |r| r.stats.expanded),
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
