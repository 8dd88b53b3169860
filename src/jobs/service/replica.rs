//! One replica of several over a shared store (PostgreSQL): planner threads claim
//! jobs from the store, a lease thread renews the leases of the jobs running here
//! and publishes their progress, and the notices other replicas send (`LISTEN`)
//! wake idle planner threads, stop cancelled jobs and carry remote progress.

use super::state::{Active, Inner, Service, now_ms};
use super::tickets::Tickets;
use crate::jobs::job::{JobStatus, JobView, Priority};
use crate::jobs::problem::Problem;
use crate::jobs::store::rows::{Final, Notice};
use crate::plan::Budget;
use std::sync::atomic::Ordering;
use std::sync::{Arc, Weak, mpsc};
use std::time::{Duration, Instant};
use tokio::sync::Notify;
use uuid::Uuid;

/// How often the lease thread tells other replicas how far running jobs have got
/// (a client following a job through another replica sees it this fresh).
const PROGRESS_EVERY: Duration = Duration::from_millis(100);

/// How long a cancel notice for a job not running here is kept, in case this
/// replica has just claimed the job (the claim and the notice crossed).
const CANCEL_HEARD_FOR: Duration = Duration::from_secs(2);

/// How long heard progress of a job on another replica is kept without news.
const REMOTE_PROGRESS_TTL: Duration = Duration::from_secs(300);

impl Service {
    /// A planner thread's life over a shared store: claim and run jobs until none
    /// is left, then sleep until a notice (or the local submit) wakes it. The
    /// timeout, half a lease, is for the jobs of a replica that died: nobody
    /// announces that their leases ran out.
    pub(super) fn claim_loop(weak: &Weak<Inner>, tickets: &Tickets) {
        loop {
            let Some(inner) = weak.upgrade() else { return };
            let svc = Service { inner };
            while svc.claim_and_run() {}
            let idle = svc.inner.config.lease / 2;
            drop(svc);
            if !tickets.take_timeout(idle) {
                return;
            }
        }
    }

    /// Claims the next job from the shared queue and runs it here; `false` when
    /// there was none (or the service drains, or the store failed).
    fn claim_and_run(&self) -> bool {
        let Some(r) = &self.inner.replica else {
            return false;
        };
        if self.inner.draining.load(Ordering::SeqCst) {
            return false;
        }
        let config = &self.inner.config;
        let lease_ms = config.lease.as_millis() as i64;
        let claimed = match r.queue.claim(&config.node_name, now_ms(), lease_ms) {
            Ok(Some(c)) => c,
            Ok(None) => return false,
            Err(e) => {
                self.inner.metrics.store_errors.record("claim", &e);
                return false;
            }
        };
        let row = claimed.job;
        let Ok(id) = Uuid::parse_str(&row.id) else {
            return true;
        };
        let prepared = r.prepared.lock().pop(&id);
        let job = match prepared.map_or_else(|| self.ready_from_row(&row).map(Arc::new), Ok) {
            Ok(job) => job,
            Err(p) => {
                let row = Final {
                    id: row.id,
                    status: JobStatus::Failed.as_str(),
                    started_ms: None,
                    finished_ms: now_ms(),
                    result: None,
                    error: serde_json::to_string(&p).ok(),
                    raster: None,
                    node: Some(config.node_name.clone()),
                    lease: Some(claimed.lease),
                };
                let one = self.inner.store.finish_many(std::slice::from_ref(&row));
                self.inner.metrics.store_errors.check("commit", one);
                return true;
            }
        };
        let budget = Budget::default();
        if row.cancel_requested {
            // Cancelled while its first replica ran it, and that one died.
            budget.cancel.cancel();
        }
        r.leases.lock().insert(id, claimed.lease.clone());
        self.inner.active.lock().insert(
            id,
            Active {
                owner: row.owner,
                status: JobStatus::Queued,
                priority: Priority::from_level(row.priority),
                created_ms: row.created_ms,
                started_ms: None,
                deadline_ms: row.deadline_ms,
                algorithm: row.algorithm,
                job,
                budget,
                done: Arc::new(Notify::new()),
            },
        );
        if r.cancels_heard.lock().remove(&id).is_some()
            && let Some(a) = self.inner.active.lock().get(&id)
        {
            a.budget.cancel.cancel();
        }
        self.run_job(id, Some(claimed.lease));
        true
    }

    /// Wakes a planner thread to claim (no more than there are threads).
    pub(super) fn wake_planner(&self) {
        self.inner
            .tickets
            .add_upto(self.inner.pool.current_num_threads());
    }

    /// Starts listening for other replicas' notices and the lease thread.
    pub(super) fn start_replica(&self) -> Result<(), String> {
        let Some(r) = &self.inner.replica else {
            return Ok(());
        };
        // Notices arrive on the store's own thread; they are handled on a thread of
        // the service's, so that the store's thread never holds the service.
        let (tx, notices) = mpsc::channel::<Notice>();
        r.queue
            .listen(Box::new(move |n| {
                let _ = tx.send(n);
            }))
            .map_err(|e| format!("cannot listen for other replicas' notices: {e}"))?;
        let weak = Arc::downgrade(&self.inner);
        std::thread::Builder::new()
            .name("job-notices".into())
            .spawn(move || {
                while let Ok(n) = notices.recv() {
                    let Some(inner) = weak.upgrade() else { return };
                    Service { inner }.on_notice(n);
                }
            })
            .map_err(|e| format!("cannot start the notice thread: {e}"))?;
        let weak = Arc::downgrade(&self.inner);
        std::thread::Builder::new()
            .name("job-lease".into())
            .spawn(move || {
                let mut renewed = Instant::now();
                let mut published: std::collections::HashMap<Uuid, u64> = Default::default();
                loop {
                    std::thread::sleep(PROGRESS_EVERY);
                    let Some(inner) = weak.upgrade() else { return };
                    let svc = Service { inner };
                    svc.publish_progress(&mut published);
                    if renewed.elapsed() >= svc.inner.config.lease / 3 {
                        renewed = Instant::now();
                        svc.renew_leases();
                    }
                }
            })
            .map_err(|e| format!("cannot start the lease thread: {e}"))?;
        Ok(())
    }

    fn on_notice(&self, n: Notice) {
        let Some(r) = &self.inner.replica else { return };
        match n {
            Notice::Queued => self.wake_planner(),
            Notice::Reconnected => {
                // Wake-ups may have been missed while the connection was down.
                for _ in 0..self.inner.pool.current_num_threads() {
                    self.wake_planner();
                }
            }
            Notice::Cancel(id) => {
                let Ok(id) = Uuid::parse_str(&id) else { return };
                match self.inner.active.lock().get(&id) {
                    Some(a) => a.budget.cancel.cancel(),
                    // Perhaps claimed here a moment ago and not yet in `active`:
                    // `claim_and_run` looks here once it has put it there.
                    None => {
                        let mut heard = r.cancels_heard.lock();
                        heard.retain(|_, at| at.elapsed() < CANCEL_HEARD_FOR);
                        heard.insert(id, Instant::now());
                    }
                }
            }
            Notice::Progress(id, n) => {
                let Ok(id) = Uuid::parse_str(&id) else { return };
                if !self.inner.active.lock().contains_key(&id) {
                    r.remote_progress.lock().insert(id, (n, Instant::now()));
                }
            }
        }
    }

    /// Sends the progress of the jobs running here that moved since last time.
    fn publish_progress(&self, published: &mut std::collections::HashMap<Uuid, u64>) {
        let Some(r) = &self.inner.replica else { return };
        let now: Vec<(Uuid, u64)> = self
            .inner
            .active
            .lock()
            .iter()
            .filter(|(_, a)| a.status == JobStatus::Running)
            .map(|(id, a)| (*id, a.budget.progress.get()))
            .collect();
        let moved: Vec<(String, u64)> = now
            .iter()
            .filter(|(id, n)| published.get(id) != Some(n))
            .map(|(id, n)| (id.to_string(), *n))
            .collect();
        *published = now.into_iter().collect();
        if !moved.is_empty() {
            let sent = r.queue.publish_progress(&moved);
            self.inner.metrics.store_errors.check("progress", sent);
        }
        if let Some(stale) = Instant::now().checked_sub(REMOTE_PROGRESS_TTL) {
            r.remote_progress.lock().retain(|_, p| p.1 >= stale);
        }
    }

    /// Renews the leases of the jobs running here; a job whose lease was lost (this
    /// replica was cut off for longer than a lease, and another took the job) or
    /// whose cancellation was asked for elsewhere is stopped.
    fn renew_leases(&self) {
        let Some(r) = &self.inner.replica else { return };
        let leases: Vec<(Uuid, String)> = r
            .leases
            .lock()
            .iter()
            .map(|(id, l)| (*id, l.clone()))
            .collect();
        if leases.is_empty() {
            return;
        }
        let with_progress: Vec<(String, String, i64)> = {
            let active = self.inner.active.lock();
            leases
                .iter()
                .map(|(id, l)| {
                    let p = active.get(id).map_or(0, |a| a.budget.progress.get());
                    (id.to_string(), l.clone(), p as i64)
                })
                .collect()
        };
        let lease_ms = self.inner.config.lease.as_millis() as i64;
        let renewed = r.queue.renew(&with_progress, lease_ms);
        let Some(held) = self.inner.metrics.store_errors.check("lease", renewed) else {
            return; // The store is unreachable: try again next time.
        };
        let active = self.inner.active.lock();
        for (id, lease) in &leases {
            let h = held.iter().find(|h| &h.lease == lease);
            if h.is_none_or(|h| h.cancel_requested)
                && let Some(a) = active.get(id)
            {
                a.budget.cancel.cancel();
            }
        }
    }

    /// Cancellation over a shared store: a job running here stops through its
    /// token; a queued one is cancelled in the store; one running on another
    /// replica is told to stop (`NOTIFY`), within one poll of its search.
    pub(super) fn cancel_shared(&self, owner: &str, id: &Uuid) -> Option<JobView> {
        let r = self.inner.replica.as_ref()?;
        if let Some(a) = self.inner.active.lock().get(id) {
            if a.owner != owner {
                return None;
            }
            a.budget.cancel.cancel();
        } else {
            let row = self.inner.store.get(&id.to_string());
            let row = self
                .inner
                .metrics
                .store_errors
                .check("read", row)
                .flatten()?;
            if row.owner != owner {
                return None;
            }
            let queued = row.status == JobStatus::Queued.as_str();
            let cancelled = queued && {
                let p = Problem::cancelled("cancelled before it started");
                let error = serde_json::to_string(&p).unwrap_or_default();
                r.queue
                    .cancel_queued(&row.id, now_ms(), &error)
                    .unwrap_or(false)
            };
            if cancelled {
                self.inner.retire(id, JobStatus::Cancelled.as_str());
            } else if queued || row.status == JobStatus::Running.as_str() {
                // Running (or claimed a moment ago) on some replica.
                let asked = r.queue.request_cancel(&row.id);
                self.inner.metrics.store_errors.check("cancel", asked);
            }
        }
        self.get(owner, id)
    }
}
