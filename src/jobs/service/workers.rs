//! The service's threads: starting it (the planner threads on the rayon pool, the
//! committer and the janitor), recovering unfinished jobs, running the queue's
//! head, committing final states, and draining.

use super::config::ServiceConfig;
use super::ready::ReadyJob;
use super::state::{Inner, Replica, Service, now_ms};
use super::tickets::Tickets;
use crate::jobs::job::{JobStatus, Priority};
use crate::jobs::metrics::{AlgorithmLabel, Metrics};
use crate::jobs::problem::Problem;
use crate::jobs::queue::FairQueue;
use crate::jobs::request::JobRequest;
use crate::jobs::store::postgres::PgStore;
use crate::jobs::store::rows::{Final, JobStore, SharedQueue, StoreResult, StoredJob};
use crate::jobs::store::sqlite::SqliteStore;
use crate::jobs::store::terrain_files::FilesTerrainStore;
use crate::jobs::store::terrain_memory::MemoryTerrainStore;
use crate::jobs::store::terrain_rows::TerrainStore;
use crate::jobs::terrains::TerrainRegistry;
use parking_lot::Mutex;
use std::collections::{HashMap, HashSet};
use std::num::NonZeroUsize;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Weak, mpsc};
use std::time::{Duration, Instant};
use uuid::Uuid;

/// Most final states the committer puts in one transaction.
const MAX_COMMIT_BATCH: usize = 256;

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

/// The stores the configuration names: PostgreSQL for `database_url` (its
/// migrations applied first; it is also the queue replicas share, and keeps the
/// terrains), else SQLite and files in the data dir, else memory.
type Opened = (
    Arc<dyn JobStore>,
    Option<Arc<dyn SharedQueue>>,
    Arc<dyn TerrainStore>,
);

fn open_store(config: &ServiceConfig) -> StoreResult<Opened> {
    Ok(match (&config.database_url, &config.data_dir) {
        (Some(url), _) => {
            let pg = Arc::new(PgStore::connect(url)?);
            (pg.clone(), Some(pg.clone()), pg)
        }
        (None, Some(dir)) => (
            Arc::new(SqliteStore::open_with(dir, config.max_wal_bytes)?),
            None,
            Arc::new(FilesTerrainStore::new(
                dir.join("terrains"),
                dir.join("layers"),
            )),
        ),
        (None, None) => (
            Arc::new(SqliteStore::open_in_memory()?),
            None,
            Arc::new(MemoryTerrainStore::new()),
        ),
    })
}

/// The host's name, for the default `--node-name`.
pub fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .or_else(|| std::env::var("HOSTNAME").ok())
        .map(|h| h.trim().to_string())
        .filter(|h| !h.is_empty())
        .unwrap_or_else(|| "localhost".into())
}

impl Service {
    /// Opens the store (if a data dir is configured) and re-queues the jobs that
    /// were queued or running when the process last stopped.
    pub fn new(mut config: ServiceConfig) -> Result<Self, String> {
        let (store, shared, terrain_store) =
            open_store(&config).map_err(|e| format!("cannot open the job store: {e}"))?;
        if config.node_name.is_empty() {
            config.node_name = host_name();
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(config.workers.max(1))
            .thread_name(|i| format!("planner-{i}"))
            .start_handler(|_| lower_priority())
            .build()
            .map_err(|e| format!("cannot start the planner pool: {e}"))?;
        let terrains = TerrainRegistry::new(config.terrain_cache_bytes, terrain_store);
        let (finals, to_commit) = mpsc::channel();
        let metrics = Metrics::new(store.errors().clone());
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
                inline: Mutex::new(lru::LruCache::new(NonZeroUsize::new(16).expect("16 > 0"))),
                idempotency_in_flight: Mutex::new(HashSet::new()),
                draining: AtomicBool::new(false),
                metrics,
                finals,
                replica: shared.map(|queue| Replica {
                    queue,
                    leases: Mutex::new(HashMap::new()),
                    // Few: each holds its terrain, and one another replica claimed
                    // is only dropped when pushed out.
                    prepared: Mutex::new(lru::LruCache::new(
                        NonZeroUsize::new(64).expect("64 > 0"),
                    )),
                    remote_progress: Mutex::new(HashMap::new()),
                    cancels_heard: Mutex::new(HashMap::new()),
                }),
            }),
        };
        svc.start_committer(to_commit);
        let shared = svc.inner.replica.is_some();
        for _ in 0..svc.inner.pool.current_num_threads() {
            let (weak, tickets) = (Arc::downgrade(&svc.inner), tickets.clone());
            if shared {
                svc.inner
                    .pool
                    .spawn(move || Service::claim_loop(&weak, &tickets));
                continue;
            }
            svc.inner.pool.spawn(move || {
                while tickets.take() {
                    let Some(inner) = weak.upgrade() else { return };
                    Service { inner }.run_next();
                }
            });
        }
        if shared {
            // Leases stand in for recovery: a job of a replica that died runs again
            // once its lease runs out, on whichever replica claims it.
            svc.start_replica()?;
        } else {
            svc.recover();
        }
        svc.start_janitor();
        Ok(svc)
    }

    /// Re-queues unfinished jobs from the store; those that can no longer be made
    /// ready (a terrain that is gone) fail with the reason.
    fn recover(&self) {
        let errors = &self.inner.metrics.store_errors;
        let Some(rows) = errors.check("recover", self.inner.store.unfinished()) else {
            return;
        };
        for row in rows {
            let Ok(id) = Uuid::parse_str(&row.id) else {
                continue;
            };
            match self.ready_from_row(&row) {
                Ok(job) => {
                    let priority = Priority::from_level(row.priority);
                    self.enqueue(id, &row, priority, Arc::new(job), true);
                    errors.check("recover", self.inner.store.finish_reset(&row.id));
                }
                Err(p) => {
                    let error = serde_json::to_string(&p).ok();
                    let failed = self.inner.store.finish(
                        &row.id,
                        "failed",
                        None,
                        now_ms(),
                        None,
                        error.as_deref(),
                    );
                    errors.check("recover", failed);
                }
            }
        }
    }

    /// A stored job made ready to run again (after a restart, or on the replica
    /// that claimed it); an error when it no longer can be (a terrain that is gone).
    pub(super) fn ready_from_row(&self, row: &StoredJob) -> Result<ReadyJob, Problem> {
        let req = JobRequest::from_json(row.request.as_bytes())
            .map_err(|_| Problem::internal("the stored request no longer decodes"))?;
        let terrain = self.resolve(&row.owner, &req.terrain)?;
        let layers = self.user_layers(&row.owner, &terrain, &req.cost)?;
        ReadyJob::new(terrain, &layers, &req, &self.inner.config)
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
                        // One at a time, so one bad row cannot hold back the others
                        // (a row that fails alone is counted; its job stays queued
                        // in the store and runs again after a restart).
                        for r in &rows {
                            let one = inner.store.finish_many(std::slice::from_ref(r));
                            inner.metrics.store_errors.check("commit", one);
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
                    Service { inner }.purge_expired();
                }
            })
            .expect("the janitor thread starts");
    }

    /// The janitor's pass: deletes the finished jobs past the TTL; how many, or
    /// `None` after an error (counted as `purge`).
    fn purge_expired(&self) -> Option<usize> {
        let cutoff = now_ms() - self.inner.config.result_ttl.as_millis() as i64;
        let purged = self.inner.store.purge_finished_before(cutoff);
        self.inner.metrics.store_errors.check("purge", purged)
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
        self.run_job(id, None);
    }

    /// Runs a job that is `queued` in [`Inner::active`] and hands its final state
    /// to the committer; `lease` is the one it was claimed under, if it was.
    pub(super) fn run_job(&self, id: Uuid, lease: Option<String>) {
        let started = now_ms();
        let (job, budget, deadline_ms, created_ms, algorithm) = {
            let mut active = self.inner.active.lock();
            let Some(a) = active.get_mut(&id) else { return };
            if a.status != JobStatus::Queued {
                return;
            }
            a.status = JobStatus::Running;
            a.started_ms = Some(started);
            (
                a.job.clone(),
                a.budget.clone(),
                a.deadline_ms,
                a.created_ms,
                a.algorithm.clone(),
            )
        };
        self.inner.metrics.running.inc();
        let t0 = Instant::now();
        let outcome = match deadline_ms {
            Some(d) if d <= started => Err(Problem::deadline_exceeded(format!(
                "the deadline passed after {} ms in the queue, before the job could start",
                started - created_ms
            ))),
            Some(d) => job.run(
                &budget,
                Some(t0 + Duration::from_millis((d - started) as u64)),
            ),
            None => job.run(&budget, None),
        };
        let label = AlgorithmLabel { algorithm };
        let m = &self.inner.metrics;
        m.run_seconds
            .get_or_create(&label)
            .observe(t0.elapsed().as_secs_f64());
        if let Ok(out) = &outcome {
            m.expansions
                .get_or_create(&label)
                .observe(out.output.expanded() as f64);
        }
        let (status, result, error, raster) = match outcome {
            Ok(out) => (
                JobStatus::Succeeded,
                serde_json::to_string(&out.output).ok(),
                None,
                out.raster,
            ),
            Err(p) => {
                let status = if p.kind() == "cancelled" {
                    JobStatus::Cancelled
                } else {
                    JobStatus::Failed
                };
                (status, None, serde_json::to_string(&p).ok(), None)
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
            raster,
            node: Some(self.inner.config.node_name.clone()),
            lease,
        };
        m.running.dec();
        if let Err(mpsc::SendError((id, row))) = self.inner.finals.send((id, row)) {
            // No committer (it cannot have stopped while the service lives): commit here.
            let one = self.inner.store.finish_many(std::slice::from_ref(&row));
            self.inner.metrics.store_errors.check("commit", one);
            self.inner.retire(&id, row.status);
        }
    }

    /// Commits a final state, then retires the active record and wakes waiters.
    pub(super) fn finish(
        &self,
        id: &Uuid,
        status: JobStatus,
        started: Option<i64>,
        at: i64,
        result: Option<&str>,
        error: Option<&str>,
    ) {
        let done =
            self.inner
                .store
                .finish(&id.to_string(), status.as_str(), started, at, result, error);
        self.inner.metrics.store_errors.check("commit", done);
        self.inner.retire(id, status.as_str());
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The janitor's pass takes finished jobs past the TTL; when the store fails
    /// under it, the failure is counted and exported instead of lost.
    #[test]
    fn the_janitor_purges_and_counts_its_failures() {
        let dir = tempfile::tempdir().unwrap();
        let svc = Service::new(ServiceConfig {
            data_dir: Some(dir.path().to_path_buf()),
            result_ttl: Duration::ZERO,
            workers: 1,
            ..ServiceConfig::default()
        })
        .unwrap();
        let store = &svc.inner.store;
        store
            .insert(
                &StoredJob {
                    terrain_id: "t".into(),
                    algorithm: "astar".into(),
                    ..StoredJob::queued("j", "a", 1)
                },
                None,
            )
            .unwrap();
        store
            .finish("j", "succeeded", Some(2), 3, Some("{}"), None)
            .unwrap();
        assert_eq!(svc.purge_expired(), Some(1));
        assert!(store.get("j").unwrap().is_none());
        let line = "rover_planner_store_errors_total{op=\"purge\"}";
        assert!(svc.inner.metrics.encode().contains(&format!("{line} 0")));
        // Another process takes the table away: the next pass fails.
        rusqlite::Connection::open(dir.path().join("jobs.sqlite3"))
            .unwrap()
            .execute_batch("DROP TABLE jobs")
            .unwrap();
        assert_eq!(svc.purge_expired(), None);
        assert_eq!(svc.inner.metrics.store_errors.count("purge"), 1);
        assert!(svc.inner.metrics.encode().contains(&format!("{line} 1")));
    }
}
