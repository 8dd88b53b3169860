//! Admitting jobs: submission (validated, committed, then queued), the
//! idempotency-key guard, and cancellation.

use super::ready::ReadyJob;
use super::state::{Active, Service, now_ms};
use crate::field::FieldError;
use crate::jobs::job::{JobStatus, JobView, Priority};
use crate::jobs::problem::Problem;
use crate::jobs::request::JobRequest;
use crate::jobs::store::rows::StoredJob;
use crate::plan::Budget;
use crate::terrain::Terrain;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::Duration;
use tokio::sync::Notify;
use uuid::Uuid;

/// How a submission was answered.
pub struct Submitted {
    pub view: JobView,
    /// An earlier submission with the same idempotency key and body.
    pub replayed: bool,
}

/// The algorithm's wire name, kept on the job for its view and metrics: the
/// request's, `dijkstra` for the cost-distance tasks, which run it whatever
/// the request names, or `benchmark` for a benchmark, which runs several.
fn algorithm_name(req: &JobRequest) -> String {
    use crate::jobs::tasks::Task;
    let algorithm = match req.task {
        Task::Reachability | Task::Matrix => crate::plan::Algorithm::Dijkstra,
        Task::Path | Task::Tour => req.planner.algorithm,
        Task::Benchmark => return "benchmark".into(),
    };
    crate::jobs::benchmark::algorithm_name(algorithm)
}

impl Service {
    /// Queues a committed job and wakes a planner thread; `false` when the queue is
    /// full (`force` admits it anyway: a recovered job was acknowledged before).
    pub(super) fn enqueue(
        &self,
        id: Uuid,
        row: &StoredJob,
        priority: Priority,
        job: Arc<ReadyJob>,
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
                job,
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
        let layers = self.user_layers(owner, &terrain, &req.cost)?;
        let job = Arc::new(
            ReadyJob::new(terrain, &layers, req, &self.inner.config)
                .inspect_err(|_| m.reject("invalid"))?,
        );
        if self.queue_is_full()? {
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
            priority: req.priority.level() as i64,
            deadline_ms,
            request: String::from_utf8_lossy(body).into_owned(),
            terrain_id: job.terrain().id.clone(),
            algorithm: algorithm_name(req),
            ..StoredJob::queued(id.to_string(), owner.to_string(), created_ms)
        };
        let idem =
            idempotency_key.map(|k| (k, guard.as_ref().map(|g| g.hash.as_str()).unwrap_or("")));
        self.inner
            .store
            .insert(&row, idem)
            .map_err(|e| Problem::internal(format!("cannot store the job: {e}")))?;
        if let Some(r) = &self.inner.replica {
            // Committed is queued: whichever replica claims it first runs it; a
            // planner thread here is woken (the others by the insert's notice).
            r.prepared.lock().put(id, job);
            self.wake_planner();
        } else if !self.enqueue(id, &row, req.priority, job, false) {
            // Lost the race for the last slot: the job was never acknowledged.
            let deleted = self.inner.store.delete(&row.id);
            m.store_errors.check("delete", deleted);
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

    /// Whether the queue holds `--queue-capacity` jobs: this process's queue, or
    /// over a shared store the jobs all replicas have waiting.
    fn queue_is_full(&self) -> Result<bool, Problem> {
        match &self.inner.replica {
            None => Ok(self.inner.queue.lock().is_full()),
            Some(r) => {
                let queued = r
                    .queue
                    .queued()
                    .map_err(|e| Problem::internal(format!("cannot count queued jobs: {e}")))?;
                self.inner.metrics.queue_depth.set(queued);
                Ok(queued >= self.inner.config.queue_capacity as i64)
            }
        }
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

    /// Cancels a queued job at once, or asks a running one to stop (it stops within
    /// one poll of its search, 1024 expansions); a finished job is left as it is.
    pub fn cancel(&self, owner: &str, id: &Uuid) -> Option<JobView> {
        if self.inner.replica.is_some() {
            return self.cancel_shared(owner, id);
        }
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
            let p = serde_json::to_string(&Problem::cancelled("cancelled before it started")).ok();
            self.finish(id, JobStatus::Cancelled, None, now_ms(), None, p.as_deref());
        }
        self.get(owner, id)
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
