//! What every job store keeps and does: the rows, the error, and the [`JobStore`]
//! trait that the SQLite and PostgreSQL stores implement (and
//! `tests/store_conformance.rs` checks the same way on both).

use crate::jobs::cost_distance::StoredRaster;
use crate::jobs::metrics::StoreErrors;

/// One row of the `jobs` table.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredJob {
    pub id: String,
    pub owner: String,
    pub status: String,
    pub priority: i64,
    /// Milliseconds since the Unix epoch.
    pub created_ms: i64,
    pub started_ms: Option<i64>,
    pub finished_ms: Option<i64>,
    /// Absolute deadline, ms since the epoch.
    pub deadline_ms: Option<i64>,
    pub request: String,
    pub result: Option<String>,
    pub error: Option<String>,
    pub terrain_id: String,
    pub algorithm: String,
    /// The node (`--node-name`) that ran the job, or runs it now.
    pub node: Option<String>,
    /// Expansions its runner last reported while it runs on another replica
    /// (PostgreSQL only; `None` otherwise).
    pub progress: Option<i64>,
    /// A `DELETE` asked the replica running it to stop (PostgreSQL only).
    pub cancel_requested: bool,
}

impl StoredJob {
    /// A job just submitted: queued at normal priority, never started, with an
    /// empty request; the submitter sets what it knows beside (`..StoredJob::queued`).
    pub fn queued(id: impl Into<String>, owner: impl Into<String>, created_ms: i64) -> Self {
        Self {
            id: id.into(),
            owner: owner.into(),
            status: "queued".into(),
            priority: 1,
            created_ms,
            started_ms: None,
            finished_ms: None,
            deadline_ms: None,
            request: "{}".into(),
            result: None,
            error: None,
            terrain_id: String::new(),
            algorithm: String::new(),
            node: None,
            progress: None,
            cancel_requested: false,
        }
    }
}

/// A job's final state, as [`JobStore::finish_many`] commits it.
#[derive(Debug, Clone, PartialEq)]
pub struct Final {
    pub id: String,
    pub status: &'static str,
    pub started_ms: Option<i64>,
    pub finished_ms: i64,
    pub result: Option<String>,
    pub error: Option<String>,
    /// A reachability job's raster, committed with its result.
    pub raster: Option<StoredRaster>,
    /// The node that ran it (`None` when it never ran).
    pub node: Option<String>,
    /// The lease it ran under, for a job claimed from a [`SharedQueue`]: the final
    /// state is written only while the row still holds this lease, so a replica
    /// that lost it (and whose job another replica took over) cannot overwrite
    /// the other's result.
    pub lease: Option<String>,
}

/// A job a replica took from a [`SharedQueue`], with the lease it now holds.
#[derive(Debug, Clone, PartialEq)]
pub struct Claimed {
    pub job: StoredJob,
    pub lease: String,
}

/// A lease still held after a renewal, and whether a `DELETE` asked for a stop.
#[derive(Debug, Clone, PartialEq)]
pub struct Held {
    pub lease: String,
    pub cancel_requested: bool,
}

/// What a replica hears from the others (PostgreSQL `LISTEN`).
#[derive(Debug, Clone, PartialEq)]
pub enum Notice {
    /// A job was queued (or requeued): an idle planner thread should claim.
    Queued,
    /// Stop job `id` if it runs here.
    Cancel(String),
    /// Job `id`, running on another replica, has expanded this many nodes.
    Progress(String, u64),
    /// The connection that listens was lost and is back: notices may have been
    /// missed in between.
    Reconnected,
}

/// Receives [`Notice`]s, on the store's own thread: it must return quickly.
pub type NoticeHandler = Box<dyn Fn(Notice) + Send + Sync>;

/// The queue that several replicas share (PostgreSQL): jobs are claimed from the
/// store itself, by priority and owner turns, under a lease the runner renews.
/// The SQLite store has none: one process keeps its queue in memory
/// (`jobs::queue::FairQueue`).
pub trait SharedQueue: Send + Sync {
    /// Takes the next job, queued or whose lease ran out (its replica died), for
    /// `node`: highest priority first, within it the owner served longest ago,
    /// then the oldest. Jobs other replicas are claiming at the same moment are
    /// skipped, not waited for. `None` when there is nothing to run.
    fn claim(&self, node: &str, started_ms: i64, lease_ms: i64) -> StoreResult<Option<Claimed>>;

    /// Extends `leases` (job id, lease) by `lease_ms` and records each one's
    /// progress; returns those still held. A lease missing from the answer was
    /// lost: its job runs elsewhere now, and this replica should stop it.
    fn renew(&self, leases: &[(String, String, i64)], lease_ms: i64) -> StoreResult<Vec<Held>>;

    /// Cancels `id` if it is still queued; `false` when it is not (it runs, or
    /// has finished).
    fn cancel_queued(&self, id: &str, finished_ms: i64, error: &str) -> StoreResult<bool>;

    /// Asks the replica running `id` to stop it; `false` when it is not running.
    fn request_cancel(&self, id: &str) -> StoreResult<bool>;

    /// Tells the other replicas how far running jobs (id, expanded) have got.
    fn publish_progress(&self, progress: &[(String, u64)]) -> StoreResult<()>;

    /// Jobs waiting to be claimed, over all replicas.
    fn queued(&self) -> StoreResult<i64>;

    /// Calls `handler` with every notice from now on, until the store is dropped
    /// (reconnecting after a lost connection).
    fn listen(&self, handler: NoticeHandler) -> StoreResult<()>;
}

/// Why a store operation failed; the service turns it into a 500 naming it.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    #[error("sqlite: {0}")]
    Sqlite(#[from] rusqlite::Error),
    #[error("postgres: {0}")]
    Postgres(#[from] tokio_postgres::Error),
    /// No connection could be had from the pool (the database is down or full).
    #[error("postgres pool: {0}")]
    Pool(String),
    /// A row that breaks a rule of the schema (e.g. an idempotency key used twice).
    #[error("{0}")]
    Invalid(String),
    /// A stored result that does not read back (a damaged row).
    #[error(transparent)]
    Compact(#[from] super::compact::CompactError),
}

pub type StoreResult<T> = Result<T, StoreError>;

/// Every operation the job service asks of its store. Object-safe: the service
/// holds an `Arc<dyn JobStore>` (a generic would carry the store's type through
/// `Service` into every API handler; one dynamic call per store round trip costs
/// nothing beside the round trip). Called from blocking threads (planner threads,
/// the committer, `spawn_blocking`) and briefly from async handlers, so each
/// method blocks until done and must not need the caller's async runtime.
pub trait JobStore: Send + Sync {
    /// Inserts a queued job, with its idempotency key and body hash; an error when
    /// the owner already used the key.
    fn insert(&self, job: &StoredJob, idempotency: Option<(&str, &str)>) -> StoreResult<()>;

    /// Removes a job that was never acknowledged.
    fn delete(&self, id: &str) -> StoreResult<()>;

    /// Puts an interrupted (`running`) job back to `queued`: it runs again from the
    /// start.
    fn finish_reset(&self, id: &str) -> StoreResult<()>;

    /// Commits a job's final state, with its start time where it started (else the
    /// one stored is kept).
    fn finish(
        &self,
        id: &str,
        status: &str,
        started_ms: Option<i64>,
        finished_ms: i64,
        result: Option<&str>,
        error: Option<&str>,
    ) -> StoreResult<()>;

    /// Commits many final states (and their rasters) in one transaction.
    fn finish_many(&self, rows: &[Final]) -> StoreResult<()>;

    /// A reachability job's raster (`None` for other jobs, or once purged).
    fn raster(&self, id: &str) -> StoreResult<Option<StoredRaster>>;

    fn get(&self, id: &str) -> StoreResult<Option<StoredJob>>;

    /// An owner's jobs, oldest first, after the `(created_ms, id)` cursor.
    fn list(
        &self,
        owner: &str,
        status: Option<&str>,
        after: Option<(i64, String)>,
        limit: usize,
    ) -> StoreResult<Vec<StoredJob>>;

    /// Jobs that are `queued` or `running`, oldest first.
    fn unfinished(&self) -> StoreResult<Vec<StoredJob>>;

    /// The job an owner submitted under an idempotency key, with its body hash.
    fn find_idempotent(&self, owner: &str, key: &str) -> StoreResult<Option<(String, String)>>;

    /// Deletes finished jobs (and their rasters) older than the cut-off; returns
    /// how many jobs.
    fn purge_finished_before(&self, cutoff_ms: i64) -> StoreResult<usize>;

    /// Counts by status (for metrics).
    fn count_by_status(&self) -> StoreResult<Vec<(String, i64)>>;

    /// Where this store's background errors are counted, and the service counts
    /// the store errors it cannot answer with a response (exported by `/metrics`).
    fn errors(&self) -> &StoreErrors;
}
