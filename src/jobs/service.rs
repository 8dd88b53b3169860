//! The job service: admits jobs (validated against their terrain, committed to the
//! durable store before they are acknowledged), queues them fairly, runs them on a
//! rayon pool, and recovers unfinished ones after a restart.

use super::job::{JobPage, JobProgress, JobResult, JobStatus, JobView, Priority};
use super::metrics::{AlgorithmLabel, Metrics, StatusLabel};
use super::problem::Problem;
use super::queue::FairQueue;
use super::request::JobRequest;
use super::store::{Final, Store, StoredJob};
use super::terrain_owners::{Revoked, TerrainOwners};
use super::terrains::{
    DEFAULT_CACHE_BYTES, RegistryConfig, StoreError, TerrainInfo, TerrainRegistry,
};
use crate::field::FieldError;
use crate::plan::grid::GridProblem;
use crate::plan::{self, Budget, PlanError, StopReason};
use crate::rover::{self, SimulationSettings};
use crate::terrain::io::{Format, ImportError, ImportErrorKind, ImportOptions};
use crate::terrain::{Grid, Terrain, TerrainError, TerrainSpec};
use parking_lot::{Condvar, Mutex};
use serde_json::value::RawValue;
use std::collections::{HashMap, HashSet};
use std::num::NonZeroUsize;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Weak, mpsc};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};
use tokio::sync::Notify;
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
    /// Server cap on a job's `deadline_ms`.
    pub max_deadline: Duration,
    /// How long finished jobs are kept.
    pub result_ttl: Duration,
    /// Memory budget of the terrain cache, bytes (heights plus layers).
    pub terrain_cache_bytes: usize,
    /// Largest estimated planning memory of one job, bytes (`plan::memory`); a job
    /// over it is refused with 413 before it is queued.
    pub max_job_memory: u64,
    /// Durable state: the job store and stored terrains (`<data_dir>/terrains`).
    /// `None` keeps everything in memory (tests, `plan`).
    pub data_dir: Option<PathBuf>,
    /// Bound on the job store's write-ahead log, bytes (see `store::WalKeeper`).
    pub max_wal_bytes: u64,
}

impl Default for ServiceConfig {
    fn default() -> Self {
        Self {
            workers: std::thread::available_parallelism().map_or(2, |n| n.get()),
            queue_capacity: 64,
            max_cells: 4096 * 4096,
            max_plan_time: Duration::from_secs(60),
            max_deadline: Duration::from_secs(3600),
            result_ttl: Duration::from_secs(24 * 3600),
            terrain_cache_bytes: DEFAULT_CACHE_BYTES,
            max_job_memory: DEFAULT_MAX_JOB_MEMORY,
            data_dir: None,
            max_wal_bytes: crate::jobs::store::DEFAULT_MAX_WAL_BYTES,
        }
    }
}

/// Default `max_job_memory`: 2 GiB, room for an A* over the largest default terrain
/// (4096 x 4096 cells need ~420 MB) or a sampling tree of the largest iteration cap.
pub const DEFAULT_MAX_JOB_MEMORY: u64 = 2 << 30;

/// A job ready to run: its terrain resolved and its problem validated.
struct Prepared {
    terrain: Arc<Terrain>,
    problem: GridProblem,
    waypoints: usize,
    max_iterations: Option<u64>,
    time_limit: Duration,
    simulate: Option<SimulationSettings>,
}

/// A job that is queued or running; finished jobs live only in the store.
struct Active {
    owner: String,
    status: JobStatus,
    priority: Priority,
    created_ms: i64,
    started_ms: Option<i64>,
    deadline_ms: Option<i64>,
    algorithm: String,
    prepared: Arc<Prepared>,
    budget: Budget,
    done: Arc<Notify>,
}

struct Inner {
    config: ServiceConfig,
    store: Store,
    active: Mutex<HashMap<Uuid, Active>>,
    queue: Mutex<FairQueue>,
    pool: rayon::ThreadPool,
    /// Jobs queued and not yet taken by a planner thread.
    tickets: Arc<Tickets>,
    terrains: TerrainRegistry,
    /// Which keys may use which stored terrains.
    owners: TerrainOwners,
    /// Recently used inline terrains, by their canonical description, so a stream of
    /// jobs on the same generator shares one grid and one set of layers.
    /// Inline terrains by the SHA-256 of their description.
    inline: Mutex<lru::LruCache<[u8; 32], Arc<Terrain>>>,
    idempotency_in_flight: Mutex<HashSet<(String, String)>>,
    draining: AtomicBool,
    metrics: Metrics,
    /// Final states of run jobs, on their way to the committer thread.
    finals: mpsc::Sender<(Uuid, Final)>,
}

/// Most final states the committer puts in one transaction.
const MAX_COMMIT_BATCH: usize = 256;

/// Runs waiting for a planner thread, as a count: each `enqueue` adds one and wakes
/// a thread, which takes one and runs the queue's head. Each planner thread of the
/// rayon pool blocks here for its whole life, rather than going back to rayon
/// between jobs: rayon's idle threads spin and yield before they sleep, which on
/// the 2-core load test at 200 jobs/s cost the planner threads 0.80 ms of CPU a
/// job, against 0.60 ms waiting here.
#[derive(Default)]
struct Tickets {
    /// (waiting runs, closed)
    state: Mutex<(usize, bool)>,
    ready: Condvar,
}

impl Tickets {
    fn add(&self) {
        self.state.lock().0 += 1;
        self.ready.notify_one();
    }

    /// Blocks for a run; `false` once the service is gone.
    fn take(&self) -> bool {
        let mut s = self.state.lock();
        while s.0 == 0 && !s.1 {
            self.ready.wait(&mut s);
        }
        if s.1 {
            return false;
        }
        s.0 -= 1;
        true
    }

    fn close(&self) {
        self.state.lock().1 = true;
        self.ready.notify_all();
    }
}

impl Drop for Inner {
    fn drop(&mut self) {
        self.tickets.close();
    }
}

impl Inner {
    /// Forgets a job whose final state is committed, and wakes its waiters.
    fn retire(&self, id: &Uuid, status: &str) {
        self.metrics
            .finished
            .get_or_create(&StatusLabel {
                status: status.into(),
            })
            .inc();
        if let Some(a) = self.active.lock().remove(id) {
            a.done.notify_waiters();
        }
    }
}

/// Cheap to clone; all clones share one service.
#[derive(Clone)]
pub struct Service {
    inner: Arc<Inner>,
}

/// The owner of jobs submitted without authentication.
pub const ANONYMOUS: &str = "anonymous";

fn now_ms() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_millis() as i64)
}

fn rfc3339(ms: i64) -> String {
    let t = UNIX_EPOCH + Duration::from_millis(ms.max(0) as u64);
    humantime::format_rfc3339_millis(t).to_string()
}

fn algorithm_name(req: &JobRequest) -> String {
    serde_json::to_value(req.planner.algorithm)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

/// Validates a request against its terrain. Shared by the service and the `plan`
/// command, so both give identical results.
fn prepare(
    terrain: Arc<Terrain>,
    req: &JobRequest,
    config: &ServiceConfig,
) -> Result<Prepared, Problem> {
    let max_plan_time = config.max_plan_time;
    let plan_req = req.plan_request();
    let problem = plan::prepare(&terrain, &plan_req).map_err(plan_problem)?;
    let need = plan::memory::estimate(terrain.grid.len(), &plan_req);
    if need.bytes > config.max_job_memory {
        return Err(memory_problem(&need, config.max_job_memory));
    }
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

/// The SHA-256 of a terrain description's JSON, streamed into the hasher so that a
/// large inline grid or file is not copied into a key string first.
fn spec_digest(spec: &TerrainSpec) -> [u8; 32] {
    use sha2::Digest;
    struct Hashing(sha2::Sha256);
    impl std::io::Write for Hashing {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            self.0.update(buf);
            Ok(buf.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }
    let mut h = Hashing(sha2::Sha256::new());
    // Serialising plain data into an infallible writer cannot fail.
    let _ = serde_json::to_writer(&mut h, spec);
    h.0.finalize().into()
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

/// A failure to record terrain access: logged in full, reported without paths.
fn owners_problem(e: std::io::Error) -> Problem {
    tracing::error!(error = %e, "terrain owners storage failed");
    Problem::internal("terrain storage failed (the server log has the details)")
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

fn cancelled(detail: &str) -> Problem {
    Problem::new("cancelled", "The job was cancelled", 409, detail)
}

fn deadline_problem(detail: String) -> Problem {
    Problem::new(
        "deadline-exceeded",
        "The job's deadline passed",
        422,
        detail,
    )
}

/// Maps a planning failure to its problem.
pub fn plan_problem(e: PlanError) -> Problem {
    match e {
        PlanError::Invalid(errs) => Problem::invalid(errs),
        PlanError::NoPath { detail, report, .. } => Problem {
            no_path: report,
            ..Problem::new("no-path", "No path exists", 422, detail)
        },
        PlanError::Stopped { reason, expanded } => match reason {
            StopReason::Cancelled => cancelled(&format!("cancelled after {expanded} expansions")),
            StopReason::Deadline => deadline_problem(format!(
                "stopped at the time limit after {expanded} expansions (planner.time_limit_ms, deadline_ms or the server cap)"
            )),
            StopReason::ExpansionLimit => Problem::new(
                "iteration-limit",
                "The expansion limit was reached",
                422,
                format!("stopped after {expanded} expansions (planner.max_iterations)"),
            ),
        },
    }
}

fn run_prepared(
    p: &Prepared,
    budget: &Budget,
    deadline: Option<Instant>,
) -> Result<JobResult, Problem> {
    let by_limit = Instant::now() + p.time_limit;
    let budget = Budget {
        max_expansions: p.max_iterations,
        deadline: Some(deadline.map_or(by_limit, |d| d.min(by_limit))),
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

/// Niceness of the planner threads: above the async threads that answer requests,
/// so on a busy machine a submission or a poll is not queued behind a plan.
/// Planning still gets every cycle the requests leave.
const PLANNER_NICE: i32 = 10;

/// Gives the calling thread [`PLANNER_NICE`] (Linux's niceness is per thread); a
/// no-op elsewhere, or where the system refuses.
fn lower_priority() {
    #[cfg(target_os = "linux")]
    // SAFETY: plain system calls on the calling thread's own id, no memory passed.
    unsafe {
        let tid = libc::syscall(libc::SYS_gettid) as libc::id_t;
        libc::setpriority(libc::PRIO_PROCESS, tid, PLANNER_NICE);
    }
}

/// Runs one request to completion without a server (`rover-planner plan`). Stored
/// terrains are not reachable from here.
pub fn run_once(req: &JobRequest, config: &ServiceConfig) -> Result<JobResult, Problem> {
    run_once_with(req, config, &Budget::default())
}

/// [`run_once`] under a caller's budget: its progress counter shows how far the
/// search is, and its cancel token stops it.
pub fn run_once_with(
    req: &JobRequest,
    config: &ServiceConfig,
    budget: &Budget,
) -> Result<JobResult, Problem> {
    let grid = req.terrain.build(config.max_cells).map_err(|e| match e {
        TerrainError::Stored(id) => Problem::invalid(vec![FieldError::new(
            "terrain.id",
            format!("stored terrain {id} needs a running server; give the terrain inline"),
        )]),
        e => terrain_problem(e),
    })?;
    let p = prepare(Arc::new(Terrain::new(grid)), req, config)?;
    run_prepared(&p, budget, None)
}

/// How a submission was answered.
pub struct Submitted {
    pub view: JobView,
    /// An earlier submission with the same idempotency key and body.
    pub replayed: bool,
}

impl Service {
    /// Opens the store (if a data dir is configured) and re-queues the jobs that
    /// were queued or running when the process last stopped.
    pub fn new(config: ServiceConfig) -> Result<Self, String> {
        let store = match &config.data_dir {
            Some(dir) => Store::open_with(dir, config.max_wal_bytes),
            None => Store::open_in_memory(),
        }
        .map_err(|e| format!("cannot open the job store: {e}"))?;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(config.workers.max(1))
            .thread_name(|i| format!("planner-{i}"))
            .start_handler(|_| lower_priority())
            .build()
            .map_err(|e| format!("cannot start the planner pool: {e}"))?;
        let terrains = TerrainRegistry::new(RegistryConfig {
            cache_bytes: config.terrain_cache_bytes,
            dir: config.data_dir.as_ref().map(|d| d.join("terrains")),
        });
        let owners = TerrainOwners::new(config.data_dir.as_ref().map(|d| d.join("terrains")));
        let (finals, to_commit) = mpsc::channel();
        let tickets = Arc::new(Tickets::default());
        let svc = Self {
            inner: Arc::new(Inner {
                queue: Mutex::new(FairQueue::new(config.queue_capacity)),
                config,
                store,
                active: Mutex::new(HashMap::new()),
                pool,
                tickets: tickets.clone(),
                terrains,
                owners,
                inline: Mutex::new(lru::LruCache::new(NonZeroUsize::new(16).expect("16 > 0"))),
                idempotency_in_flight: Mutex::new(HashSet::new()),
                draining: AtomicBool::new(false),
                metrics: Metrics::default(),
                finals,
            }),
        };
        svc.start_committer(to_commit);
        for _ in 0..svc.inner.pool.current_num_threads() {
            let (weak, tickets) = (Arc::downgrade(&svc.inner), tickets.clone());
            svc.inner.pool.spawn(move || {
                while tickets.take() {
                    let Some(inner) = weak.upgrade() else { return };
                    Service { inner }.run_next();
                }
            });
        }
        svc.recover();
        svc.start_janitor();
        Ok(svc)
    }

    pub fn config(&self) -> &ServiceConfig {
        &self.inner.config
    }

    pub fn metrics(&self) -> &Metrics {
        &self.inner.metrics
    }

    /// Re-queues unfinished jobs from the store; those that can no longer be
    /// prepared (a terrain that is gone) fail with the reason.
    fn recover(&self) {
        let Ok(rows) = self.inner.store.unfinished() else {
            return;
        };
        for row in rows {
            let Ok(id) = Uuid::parse_str(&row.id) else {
                continue;
            };
            let prepared = JobRequest::from_json(row.request.as_bytes())
                .map_err(|_| Problem::internal("the stored request no longer decodes"))
                .and_then(|req| {
                    let terrain = self.resolve(&row.owner, &req.terrain)?;
                    prepare(terrain, &req, &self.inner.config)
                });
            match prepared {
                Ok(p) => {
                    let priority = Priority::from_level(row.priority);
                    self.enqueue(id, &row, priority, Arc::new(p), true);
                    let _ = self.inner.store.finish_reset(&row.id);
                }
                Err(p) => {
                    let error = serde_json::to_string(&p).ok();
                    let _ = self.inner.store.finish(
                        &row.id,
                        "failed",
                        None,
                        now_ms(),
                        None,
                        error.as_deref(),
                    );
                }
            }
        }
    }

    /// Commits the final states of run jobs, as many as have arrived in one
    /// transaction, then retires them from memory. A planner thread hands its
    /// result over and takes the next job; under load the results of many jobs
    /// share a commit. A job reads `running` until its result is durable, so no
    /// client sees a result the store could still lose, and a crash before the
    /// commit leaves it queued in the store, to run again.
    fn start_committer(&self, to_commit: mpsc::Receiver<(Uuid, Final)>) {
        let weak: Weak<Inner> = Arc::downgrade(&self.inner);
        std::thread::Builder::new()
            .name("job-commit".into())
            .spawn(move || {
                let (mut ids, mut rows) = (Vec::new(), Vec::new());
                // Ends when the service, and with it the sender, is gone.
                while let Ok(first) = to_commit.recv() {
                    let mut next = Some(first);
                    while let Some((id, row)) = next {
                        ids.push(id);
                        rows.push(row);
                        next = if rows.len() < MAX_COMMIT_BATCH {
                            to_commit.try_recv().ok()
                        } else {
                            None
                        };
                    }
                    let Some(inner) = weak.upgrade() else { return };
                    if inner.store.finish_many(&rows).is_err() {
                        // One at a time, so one bad row cannot hold back the others.
                        for r in &rows {
                            let _ = inner.store.finish_many(std::slice::from_ref(r));
                        }
                    }
                    for (id, row) in ids.drain(..).zip(rows.drain(..)) {
                        inner.retire(&id, row.status);
                    }
                }
            })
            .expect("the committer thread starts");
    }

    /// Deletes finished jobs past their TTL, once a minute, while the service lives.
    fn start_janitor(&self) {
        let weak: Weak<Inner> = Arc::downgrade(&self.inner);
        std::thread::Builder::new()
            .name("job-janitor".into())
            .spawn(move || {
                loop {
                    for _ in 0..60 {
                        std::thread::sleep(Duration::from_secs(1));
                        if weak.strong_count() == 0 {
                            return;
                        }
                    }
                    let Some(inner) = weak.upgrade() else { return };
                    let cutoff = now_ms() - inner.config.result_ttl.as_millis() as i64;
                    let _ = inner.store.purge_finished_before(cutoff);
                }
            })
            .expect("the janitor thread starts");
    }

    /// Stores a terrain description for `owner` (blocking: generators and layers take
    /// time); `true` when this owner did not have it before. Errors name fields
    /// relative to the description itself, which is the whole body of
    /// `POST /v1/terrains`.
    pub fn add_terrain(
        &self,
        owner: &str,
        spec: &TerrainSpec,
    ) -> Result<(TerrainInfo, bool), Problem> {
        let grid = spec
            .build(self.inner.config.max_cells)
            .map_err(|e| match e {
                TerrainError::Invalid(f) => Problem::invalid(vec![f]),
                TerrainError::Stored(id) => Problem::invalid(vec![FieldError::new(
                    "id",
                    format!("{id}: a terrain upload is a grid or a generator, not a reference"),
                )]),
            })?;
        self.store_terrain(owner, grid)
    }

    /// Stores an uploaded terrain file for `owner` (blocking): decodes it, refusing
    /// anything over `max_cells` from its header, then stores it as
    /// [`Service::add_terrain`] does.
    pub fn add_terrain_file(
        &self,
        owner: &str,
        format: Format,
        bytes: &[u8],
        options: &ImportOptions,
    ) -> Result<(TerrainInfo, bool), Problem> {
        let grid = crate::terrain::import(format, bytes, options, self.inner.config.max_cells)
            .map_err(import_problem)?;
        self.store_terrain(owner, grid)
    }

    fn store_terrain(&self, owner: &str, grid: Grid) -> Result<(TerrainInfo, bool), Problem> {
        let (_, info, created) = self.inner.terrains.insert(grid).map_err(store_problem)?;
        let granted = self
            .inner
            .owners
            .grant(&info.id, owner, created)
            .map_err(owners_problem)?;
        Ok(((*info).clone(), granted))
    }

    /// A stored terrain's description (blocking: it may be loaded from disk); 404
    /// unless `owner` uploaded it.
    pub fn terrain_info(&self, owner: &str, id: &str) -> Result<TerrainInfo, Problem> {
        if !self.inner.owners.owns(id, owner) {
            return Err(Problem::not_found("terrain", id));
        }
        match self.inner.terrains.info(id).map_err(store_problem)? {
            Some(info) => Ok((*info).clone()),
            None => Err(Problem::not_found("terrain", id)),
        }
    }

    /// A stored terrain with its layers (blocking: it may be loaded from disk); 404
    /// unless `owner` uploaded it.
    pub fn stored_terrain(&self, owner: &str, id: &str) -> Result<Arc<Terrain>, Problem> {
        if !self.inner.owners.owns(id, owner) {
            return Err(Problem::not_found("terrain", id));
        }
        self.inner
            .terrains
            .get(id)
            .map_err(store_problem)?
            .ok_or_else(|| Problem::not_found("terrain", id))
    }

    /// Takes `owner`'s access to a stored terrain away (404 if it had none); the data
    /// goes with the last owner. Running jobs keep their copy.
    pub fn delete_terrain(&self, owner: &str, id: &str) -> Result<(), Problem> {
        let revoked = self
            .inner
            .owners
            .revoke(id, owner)
            .map_err(owners_problem)?;
        match revoked {
            Revoked::NotOwner => Err(Problem::not_found("terrain", id)),
            Revoked::Shared => Ok(()),
            Revoked::Last => {
                self.inner.terrains.delete(id).map_err(store_problem)?;
                Ok(())
            }
        }
    }

    /// A terrain `owner` may draw: a stored one it uploaded, or one recently used
    /// inline (whose content id only a holder of the content can know).
    pub fn terrain_for(&self, owner: &str, id: &str) -> Result<Arc<Terrain>, Problem> {
        if self.inner.owners.owns(id, owner) {
            return self.stored_terrain(owner, id);
        }
        self.inline_terrain(id)
            .ok_or_else(|| Problem::not_found("terrain", id))
    }

    fn inline_terrain(&self, id: &str) -> Option<Arc<Terrain>> {
        self.inner
            .inline
            .lock()
            .iter()
            .find(|(_, t)| t.id == id)
            .map(|(_, t)| t.clone())
    }

    /// A terrain's grid and layers by id: stored ones, then recently used inline
    /// ones (so a job's map can be drawn while its inline terrain is still cached).
    pub fn terrain_grid(&self, id: &str) -> Option<Arc<Terrain>> {
        self.inner
            .terrains
            .get(id)
            .ok()
            .flatten()
            .or_else(|| self.inline_terrain(id))
    }

    /// The terrain [`Service::resolve`] would return, if it is in memory and needs
    /// nothing built or loaded: an inline description already cached. (A stored
    /// terrain may need a load from the data dir, so it gives `None`.)
    pub fn terrain_in_memory(&self, spec: &TerrainSpec) -> Option<Arc<Terrain>> {
        match spec {
            TerrainSpec::Stored(_) => None,
            inline => self.inner.inline.lock().get(&spec_digest(inline)).cloned(),
        }
    }

    /// The terrain of a request by `owner`: a stored one it may use, or an inline one.
    pub(crate) fn resolve(&self, owner: &str, spec: &TerrainSpec) -> Result<Arc<Terrain>, Problem> {
        match spec {
            TerrainSpec::Stored(r) => self.stored_terrain(owner, &r.id),
            inline => {
                let key = spec_digest(inline);
                if let Some(t) = self.inner.inline.lock().get(&key) {
                    return Ok(t.clone());
                }
                let grid = inline
                    .build(self.inner.config.max_cells)
                    .map_err(terrain_problem)?;
                let t = Arc::new(Terrain::new(grid));
                // Only small grids are worth keeping; big inline uploads belong in /v1/terrains.
                if t.grid.len() <= 1 << 20 {
                    self.inner.inline.lock().put(key, t.clone());
                }
                Ok(t)
            }
        }
    }

    fn enqueue(
        &self,
        id: Uuid,
        row: &StoredJob,
        priority: Priority,
        prepared: Arc<Prepared>,
        force: bool,
    ) -> bool {
        let mut queue = self.inner.queue.lock();
        if !queue.push(&row.owner, priority.level(), id, force) {
            return false;
        }
        self.inner.active.lock().insert(
            id,
            Active {
                owner: row.owner.clone(),
                status: JobStatus::Queued,
                priority,
                created_ms: row.created_ms,
                started_ms: None,
                deadline_ms: row.deadline_ms,
                algorithm: row.algorithm.clone(),
                prepared,
                budget: Budget::default(),
                done: Arc::new(Notify::new()),
            },
        );
        self.inner.metrics.queue_depth.set(queue.len() as i64);
        drop(queue);
        self.inner.tickets.add();
        true
    }

    /// Validates a request against its terrain, commits it and queues it (blocking).
    /// 422 for a request that cannot run, 429 when the queue is full, 503 while
    /// draining; with an idempotency key, a repeat returns the first job (409 while
    /// the first is still being admitted, 422 when the body differs).
    pub fn submit(
        &self,
        owner: &str,
        req: &JobRequest,
        body: &[u8],
        idempotency_key: Option<&str>,
    ) -> Result<Submitted, Problem> {
        self.submit_on(owner, req, body, idempotency_key, None)
    }

    /// [`Service::submit`] with the request's terrain already resolved by the caller
    /// (from [`Service::terrain_in_memory`]), so it is not looked up twice.
    pub fn submit_on(
        &self,
        owner: &str,
        req: &JobRequest,
        body: &[u8],
        idempotency_key: Option<&str>,
        terrain: Option<Arc<Terrain>>,
    ) -> Result<Submitted, Problem> {
        let m = &self.inner.metrics;
        if self.inner.draining.load(Ordering::SeqCst) {
            m.reject("draining");
            return Err(Problem {
                retry_after_s: Some(5),
                ..Problem::new(
                    "draining",
                    "The service is shutting down",
                    503,
                    "not taking new jobs while draining; retry on another replica or after restart",
                )
            });
        }
        let guard = match idempotency_key {
            Some(key) => Some(self.idempotencyguard(owner, key, body)?),
            None => None,
        };
        if let Some(Some(existing)) = guard.as_ref().map(|g| g.existing) {
            let view = self
                .get(owner, &existing)
                .ok_or_else(|| Problem::internal("idempotent job vanished"))?;
            return Ok(Submitted {
                view,
                replayed: true,
            });
        }
        let terrain = match terrain {
            Some(t) => t,
            None => self
                .resolve(owner, &req.terrain)
                .inspect_err(|_| m.reject("invalid"))?,
        };
        let prepared = Arc::new(
            prepare(terrain, req, &self.inner.config).inspect_err(|_| m.reject("invalid"))?,
        );
        if self.inner.queue.lock().is_full() {
            m.reject("queue_full");
            return Err(Problem::queue_full(self.inner.config.queue_capacity, 1));
        }
        let id = Uuid::new_v4();
        let created_ms = now_ms();
        let deadline_ms = req.deadline_ms.map(|d| {
            created_ms
                + Duration::from_millis(d)
                    .min(self.inner.config.max_deadline)
                    .as_millis() as i64
        });
        let row = StoredJob {
            id: id.to_string(),
            owner: owner.to_string(),
            status: "queued".into(),
            priority: req.priority.level() as i64,
            created_ms,
            started_ms: None,
            finished_ms: None,
            deadline_ms,
            request: String::from_utf8_lossy(body).into_owned(),
            result: None,
            error: None,
            terrain_id: prepared.terrain.id.clone(),
            algorithm: algorithm_name(req),
        };
        let idem =
            idempotency_key.map(|k| (k, guard.as_ref().map(|g| g.hash.as_str()).unwrap_or("")));
        self.inner
            .store
            .insert(&row, idem)
            .map_err(|e| Problem::internal(format!("cannot store the job: {e}")))?;
        if !self.enqueue(id, &row, req.priority, prepared, false) {
            // Lost the race for the last slot: the job was never acknowledged.
            let _ = self.inner.store.delete(&row.id);
            m.reject("queue_full");
            return Err(Problem::queue_full(self.inner.config.queue_capacity, 1));
        }
        m.submitted.inc();
        let view = self
            .get(owner, &id)
            .ok_or_else(|| Problem::internal("job vanished"))?;
        Ok(Submitted {
            view,
            replayed: false,
        })
    }

    fn idempotencyguard(&self, owner: &str, key: &str, body: &[u8]) -> Result<IdemGuard, Problem> {
        use sha2::{Digest, Sha256};
        let hash = hex::encode(Sha256::digest(body));
        let slot = (owner.to_string(), key.to_string());
        if !self.inner.idempotency_in_flight.lock().insert(slot.clone()) {
            return Err(Problem::new(
                "idempotency-conflict",
                "A request with this Idempotency-Key is in progress",
                409,
                format!("Idempotency-Key {key:?} is being processed; retry shortly"),
            ));
        }
        let mut guard = IdemGuard {
            svc: self.clone(),
            slot,
            hash,
            existing: None,
        };
        match self.inner.store.find_idempotent(owner, key) {
            Ok(Some((id, h))) if h == guard.hash => {
                let id = Uuid::parse_str(&id).map_err(|_| Problem::internal("bad stored id"))?;
                guard.existing = Some(id);
                Ok(guard)
            }
            Ok(Some(_)) => Err(Problem::invalid(vec![FieldError::new(
                "Idempotency-Key",
                format!("{key:?} was already used with a different request body"),
            )])),
            Ok(None) => Ok(guard),
            Err(e) => Err(Problem::internal(format!("idempotency lookup failed: {e}"))),
        }
    }

    /// Takes the job at the head of the queue and runs it.
    fn run_next(&self) {
        if self.inner.draining.load(Ordering::SeqCst) {
            return; // Left queued in the store; the next start runs it.
        }
        let Some(id) = ({
            let mut q = self.inner.queue.lock();
            let id = q.pop();
            self.inner.metrics.queue_depth.set(q.len() as i64);
            id
        }) else {
            return;
        };
        let started = now_ms();
        let (prepared, budget, deadline_ms, created_ms, algorithm) = {
            let mut active = self.inner.active.lock();
            let Some(a) = active.get_mut(&id) else { return };
            if a.status != JobStatus::Queued {
                return;
            }
            a.status = JobStatus::Running;
            a.started_ms = Some(started);
            (
                a.prepared.clone(),
                a.budget.clone(),
                a.deadline_ms,
                a.created_ms,
                a.algorithm.clone(),
            )
        };
        self.inner.metrics.running.inc();
        let t0 = Instant::now();
        let outcome = match deadline_ms {
            Some(d) if d <= started => Err(deadline_problem(format!(
                "the deadline passed after {} ms in the queue, before the job could start",
                started - created_ms
            ))),
            Some(d) => run_prepared(
                &prepared,
                &budget,
                Some(t0 + Duration::from_millis((d - started) as u64)),
            ),
            None => run_prepared(&prepared, &budget, None),
        };
        let label = AlgorithmLabel { algorithm };
        let m = &self.inner.metrics;
        m.run_seconds
            .get_or_create(&label)
            .observe(t0.elapsed().as_secs_f64());
        if let Ok(out) = &outcome {
            m.expansions
                .get_or_create(&label)
                .observe(out.plan.stats.expanded as f64);
        }
        let (status, result, error) = match outcome {
            Ok(out) => (JobStatus::Succeeded, serde_json::to_string(&out).ok(), None),
            Err(p) => {
                let status = if p.kind() == "cancelled" {
                    JobStatus::Cancelled
                } else {
                    JobStatus::Failed
                };
                (status, None, serde_json::to_string(&p).ok())
            }
        };
        let finished = now_ms();
        m.latency_seconds
            .get_or_create(&label)
            .observe((finished - created_ms).max(0) as f64 / 1e3);
        let row = Final {
            id: id.to_string(),
            status: status.as_str(),
            started_ms: Some(started),
            finished_ms: finished,
            result,
            error,
        };
        m.running.dec();
        if let Err(mpsc::SendError((id, row))) = self.inner.finals.send((id, row)) {
            // No committer (it cannot have stopped while the service lives): commit here.
            let (result, error) = (row.result.as_deref(), row.error.as_deref());
            self.finish(&id, status, Some(started), finished, result, error);
        }
    }

    /// Commits a final state, then retires the active record and wakes waiters.
    fn finish(
        &self,
        id: &Uuid,
        status: JobStatus,
        started: Option<i64>,
        at: i64,
        result: Option<&str>,
        error: Option<&str>,
    ) {
        let _ =
            self.inner
                .store
                .finish(&id.to_string(), status.as_str(), started, at, result, error);
        self.inner.retire(id, status.as_str());
    }

    fn view_of_row(row: StoredJob, with_result: bool) -> JobView {
        let status = JobStatus::parse(&row.status).unwrap_or(JobStatus::Failed);
        let result = if with_result {
            row.result.and_then(|r| RawValue::from_string(r).ok())
        } else {
            None
        };
        let error = row
            .error
            .and_then(|e| serde_json::from_str::<Problem>(&e).ok());
        // Only `stats.expanded` is wanted: a typed skim skips the rest of the result
        // without building a tree of it (this runs on every poll of a finished job).
        #[derive(serde::Deserialize)]
        struct Expanded {
            expanded: u64,
        }
        #[derive(serde::Deserialize)]
        struct Skim {
            stats: Option<Expanded>,
        }
        let expanded = result
            .as_ref()
            .and_then(|r| serde_json::from_str::<Skim>(r.get()).ok())
            .and_then(|v| v.stats)
            .map_or(0, |s| s.expanded);
        JobView {
            id: row.id,
            status,
            priority: Priority::from_level(row.priority),
            algorithm: row.algorithm,
            created_at: rfc3339(row.created_ms),
            started_at: row.started_ms.map(rfc3339),
            finished_at: row.finished_ms.map(rfc3339),
            deadline_at: row.deadline_ms.map(rfc3339),
            progress: JobProgress { expanded },
            terrain_id: row.terrain_id,
            result,
            error,
        }
    }

    fn view_of_active(id: &Uuid, a: &Active) -> JobView {
        JobView {
            id: id.to_string(),
            status: a.status,
            priority: a.priority,
            algorithm: a.algorithm.clone(),
            created_at: rfc3339(a.created_ms),
            started_at: a.started_ms.map(rfc3339),
            finished_at: None,
            deadline_at: a.deadline_ms.map(rfc3339),
            progress: JobProgress {
                expanded: a.budget.progress.get(),
            },
            terrain_id: a.prepared.terrain.id.clone(),
            result: None,
            error: None,
        }
    }

    /// A job as its owner sees it; another owner's job does not exist for them.
    pub fn get(&self, owner: &str, id: &Uuid) -> Option<JobView> {
        if let Some(a) = self.inner.active.lock().get(id) {
            return (a.owner == owner).then(|| Self::view_of_active(id, a));
        }
        let row = self.inner.store.get(&id.to_string()).ok().flatten()?;
        (row.owner == owner).then(|| Self::view_of_row(row, true))
    }

    /// Waits until a job is finished or `wait` passes; returns its view either way.
    pub async fn wait(&self, owner: &str, id: &Uuid, wait: Duration) -> Option<JobView> {
        let done = self.inner.active.lock().get(id).map(|a| a.done.clone());
        if let Some(done) = done {
            let notified = done.notified();
            tokio::pin!(notified);
            notified.as_mut().enable();
            // Re-check after registering, so a finish in between is not missed.
            if self.inner.active.lock().contains_key(id) {
                let _ = tokio::time::timeout(wait, notified).await;
            }
        }
        self.get(owner, id)
    }

    /// An owner's jobs, oldest first, optionally by status; `page_token` continues.
    pub fn list(
        &self,
        owner: &str,
        status: Option<JobStatus>,
        limit: usize,
        page_token: Option<&str>,
    ) -> Result<JobPage, Problem> {
        let after = match page_token {
            None => None,
            Some(t) => {
                let (ms, id) = t
                    .split_once('_')
                    .and_then(|(ms, id)| Some((ms.parse::<i64>().ok()?, id.to_string())))
                    .ok_or_else(|| {
                        Problem::invalid(vec![FieldError::new(
                            "page_token",
                            "not a token this server issued",
                        )])
                    })?;
                Some((ms, id))
            }
        };
        let rows = self
            .inner
            .store
            .list(owner, status.map(JobStatus::as_str), after, limit + 1)
            .map_err(|e| Problem::internal(format!("cannot list jobs: {e}")))?;
        let more = rows.len() > limit;
        let rows: Vec<StoredJob> = rows.into_iter().take(limit).collect();
        let next_page_token = more.then(|| {
            let last = rows.last().expect("a full page has a last row");
            format!("{}_{}", last.created_ms, last.id)
        });
        let active = self.inner.active.lock();
        let jobs = rows
            .into_iter()
            .map(|row| {
                match Uuid::parse_str(&row.id)
                    .ok()
                    .and_then(|id| active.get(&id).map(|a| (id, a)))
                {
                    Some((id, a)) => Self::view_of_active(&id, a),
                    None => Self::view_of_row(row, false),
                }
            })
            .collect();
        Ok(JobPage {
            jobs,
            next_page_token,
        })
    }

    /// Cancels a queued job at once, or asks a running one to stop (it stops within
    /// one poll of its search, 1024 expansions); a finished job is left as it is.
    pub fn cancel(&self, owner: &str, id: &Uuid) -> Option<JobView> {
        let queued_cancel = {
            let mut queue = self.inner.queue.lock();
            let active = self.inner.active.lock();
            match active.get(id) {
                Some(a) if a.owner != owner => return None,
                Some(a) if a.status == JobStatus::Queued => queue.remove(id),
                Some(a) => {
                    a.budget.cancel.cancel();
                    false
                }
                None => false,
            }
        };
        if queued_cancel {
            let p = serde_json::to_string(&cancelled("cancelled before it started")).ok();
            self.finish(id, JobStatus::Cancelled, None, now_ms(), None, p.as_deref());
        }
        self.get(owner, id)
    }

    /// Jobs waiting to run.
    pub fn queue_depth(&self) -> usize {
        self.inner.queue.lock().len()
    }

    /// Jobs running now.
    pub fn running(&self) -> usize {
        self.inner
            .active
            .lock()
            .values()
            .filter(|a| a.status == JobStatus::Running)
            .count()
    }

    pub fn is_draining(&self) -> bool {
        self.inner.draining.load(Ordering::SeqCst)
    }

    /// Stops taking and starting jobs, then waits up to `timeout` for running ones.
    /// Queued jobs stay queued in the store and run after the next start.
    pub fn drain(&self, timeout: Duration) -> bool {
        self.inner.draining.store(true, Ordering::SeqCst);
        let end = Instant::now() + timeout;
        while Instant::now() < end {
            if self.running() == 0 {
                return true;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        self.running() == 0
    }
}

/// Holds an idempotency key as "in progress" until the submission returns.
struct IdemGuard {
    svc: Service,
    slot: (String, String),
    hash: String,
    existing: Option<Uuid>,
}

impl Drop for IdemGuard {
    fn drop(&mut self) {
        self.svc
            .inner
            .idempotency_in_flight
            .lock()
            .remove(&self.slot);
    }
}
