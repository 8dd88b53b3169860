//! The service's shared state: [`Service`], the [`Inner`] all its clones share, and
//! the [`Active`] record of each queued or running job.

use super::config::ServiceConfig;
use super::ready::ReadyJob;
use super::tickets::Tickets;
use crate::jobs::job::{JobStatus, Priority};
use crate::jobs::metrics::{Metrics, StatusLabel};
use crate::jobs::queue::FairQueue;
use crate::jobs::store::rows::{Final, JobStore, SharedQueue};
use crate::jobs::terrains::TerrainRegistry;
use crate::plan::Budget;
use crate::terrain::Terrain;
use parking_lot::Mutex;
use std::collections::{HashMap, HashSet};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, mpsc};
use std::time::{Instant, SystemTime, UNIX_EPOCH};
use tokio::sync::Notify;
use uuid::Uuid;

/// A job that is queued or running; finished jobs live only in the store.
pub(super) struct Active {
    pub(super) owner: String,
    pub(super) status: JobStatus,
    pub(super) priority: Priority,
    pub(super) created_ms: i64,
    pub(super) started_ms: Option<i64>,
    pub(super) deadline_ms: Option<i64>,
    pub(super) algorithm: String,
    pub(super) job: Arc<ReadyJob>,
    pub(super) budget: Budget,
    pub(super) done: Arc<Notify>,
}

/// What a replica over a shared store (PostgreSQL) keeps beside the store: jobs
/// are claimed from the store's queue, not from [`Inner::queue`].
pub(super) struct Replica {
    pub(super) queue: Arc<dyn SharedQueue>,
    /// The leases of the jobs running here, by job.
    pub(super) leases: Mutex<HashMap<Uuid, String>>,
    /// Jobs admitted here and made ready, so that a planner thread here that
    /// claims one does not decode and prepare it again (most are claimed here).
    pub(super) prepared: Mutex<lru::LruCache<Uuid, Arc<ReadyJob>>>,
    /// Progress of jobs running on other replicas, as last heard.
    pub(super) remote_progress: Mutex<HashMap<Uuid, (u64, Instant)>>,
    /// Cancel notices for jobs that were not running here when heard.
    pub(super) cancels_heard: Mutex<HashMap<Uuid, Instant>>,
}

/// What all clones of a [`Service`] share.
pub(super) struct Inner {
    pub(super) config: ServiceConfig,
    pub(super) store: Arc<dyn JobStore>,
    pub(super) active: Mutex<HashMap<Uuid, Active>>,
    pub(super) queue: Mutex<FairQueue>,
    pub(super) pool: rayon::ThreadPool,
    /// Jobs queued and not yet taken by a planner thread.
    pub(super) tickets: Arc<Tickets>,
    /// Stored terrains (cached here) over the terrain store, which also keeps
    /// their owners and layers.
    pub(super) terrains: TerrainRegistry,
    /// Recently used inline terrains, by the SHA-256 of their description, so a
    /// stream of jobs on the same generator shares one grid and one set of layers.
    pub(super) inline: Mutex<lru::LruCache<[u8; 32], Arc<Terrain>>>,
    pub(super) idempotency_in_flight: Mutex<HashSet<(String, String)>>,
    pub(super) draining: AtomicBool,
    pub(super) metrics: Metrics,
    /// Final states of run jobs, on their way to the committer thread.
    pub(super) finals: mpsc::Sender<(Uuid, Final)>,
    /// `Some` over a shared store: this process is one replica of several.
    pub(super) replica: Option<Replica>,
}

impl Drop for Inner {
    fn drop(&mut self) {
        self.tickets.close();
    }
}

impl Inner {
    /// Forgets a job whose final state is committed, and wakes its waiters.
    pub(super) fn retire(&self, id: &Uuid, status: &str) {
        self.metrics
            .finished
            .get_or_create(&StatusLabel {
                status: status.into(),
            })
            .inc();
        if let Some(r) = &self.replica {
            r.leases.lock().remove(id);
        }
        if let Some(a) = self.active.lock().remove(id) {
            a.done.notify_waiters();
        }
    }
}

/// Cheap to clone; all clones share one service.
#[derive(Clone)]
pub struct Service {
    pub(super) inner: Arc<Inner>,
}

pub(super) fn now_ms() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_millis() as i64)
}

impl Service {
    pub fn config(&self) -> &ServiceConfig {
        &self.inner.config
    }

    pub fn metrics(&self) -> &Metrics {
        &self.inner.metrics
    }

    /// This replica's name, as job views give it.
    pub fn node_name(&self) -> &str {
        &self.inner.config.node_name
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
}
