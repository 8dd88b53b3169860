//! The service's shared state: [`Service`], the [`Inner`] all its clones share, and
//! the [`Active`] record of each queued or running job.

use super::config::ServiceConfig;
use super::run::ReadyJob;
use super::tickets::Tickets;
use crate::jobs::job::{JobStatus, Priority};
use crate::jobs::metrics::{Metrics, StatusLabel};
use crate::jobs::queue::FairQueue;
use crate::jobs::store::{Final, Store};
use crate::jobs::terrain_owners::TerrainOwners;
use crate::jobs::terrains::TerrainRegistry;
use crate::plan::Budget;
use crate::terrain::Terrain;
use parking_lot::Mutex;
use std::collections::{HashMap, HashSet};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, mpsc};
use std::time::{SystemTime, UNIX_EPOCH};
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

/// What all clones of a [`Service`] share.
pub(super) struct Inner {
    pub(super) config: ServiceConfig,
    pub(super) store: Store,
    pub(super) active: Mutex<HashMap<Uuid, Active>>,
    pub(super) queue: Mutex<FairQueue>,
    pub(super) pool: rayon::ThreadPool,
    /// Jobs queued and not yet taken by a planner thread.
    pub(super) tickets: Arc<Tickets>,
    pub(super) terrains: TerrainRegistry,
    /// Which keys may use which stored terrains.
    pub(super) owners: TerrainOwners,
    /// Layers owners uploaded for their terrains.
    pub(super) layers: crate::jobs::layer_store::LayerStore,
    /// Recently used inline terrains, by the SHA-256 of their description, so a
    /// stream of jobs on the same generator shares one grid and one set of layers.
    pub(super) inline: Mutex<lru::LruCache<[u8; 32], Arc<Terrain>>>,
    pub(super) idempotency_in_flight: Mutex<HashSet<(String, String)>>,
    pub(super) draining: AtomicBool,
    pub(super) metrics: Metrics,
    /// Final states of run jobs, on their way to the committer thread.
    pub(super) finals: mpsc::Sender<(Uuid, Final)>,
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
