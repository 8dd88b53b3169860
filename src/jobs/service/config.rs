//! The service's limits and sizes, with their defaults (`config` reads them from
//! the command line and environment).

use crate::jobs::store::sqlite::DEFAULT_MAX_WAL_BYTES;
use crate::jobs::terrains::DEFAULT_CACHE_BYTES;
use std::path::PathBuf;
use std::time::Duration;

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
    /// Durable state: the job store and stored terrains (`<data_dir>/terrains`,
    /// unless `database_url` keeps both). `None` keeps everything in memory
    /// (tests, `plan`).
    pub data_dir: Option<PathBuf>,
    /// A PostgreSQL URL: jobs and stored terrains live in that database, shared
    /// by every replica given the same URL, instead of SQLite and files under
    /// `data_dir`.
    pub database_url: Option<String>,
    /// This replica's name in job views (`node`) and on the leases it holds;
    /// empty: the host name and the port it listens on.
    pub node_name: String,
    /// How long a claimed job's lease lasts without renewal (PostgreSQL): a job
    /// whose replica died runs again elsewhere this long after its last renewal.
    pub lease: Duration,
    /// Bound on the job store's write-ahead log, bytes (see `store::sqlite::WalKeeper`).
    pub max_wal_bytes: u64,
    /// Uploaded layers one owner may keep on one terrain.
    pub max_layers_per_terrain: usize,
    /// Most runs (planners x seeds) one benchmark job may ask for; more is refused
    /// with 422 `benchmark-too-large` before it is queued.
    pub max_benchmark_runs: u64,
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
            database_url: None,
            node_name: String::new(),
            lease: Duration::from_secs(10),
            max_wal_bytes: DEFAULT_MAX_WAL_BYTES,
            max_layers_per_terrain: 16,
            max_benchmark_runs: DEFAULT_MAX_BENCHMARK_RUNS,
        }
    }
}

/// Default `max_benchmark_runs`: OMPL's benchmarks commonly run tens to a hundred
/// runs per planner; 1,000 leaves room for ten planners at that.
pub const DEFAULT_MAX_BENCHMARK_RUNS: u64 = 1000;

/// Default `max_job_memory`: 2 GiB, room for an A* over the largest default terrain
/// (4096 x 4096 cells need ~420 MB) or a sampling tree of the largest iteration cap.
pub const DEFAULT_MAX_JOB_MEMORY: u64 = 2 << 30;
