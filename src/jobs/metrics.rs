//! Service metrics in the Prometheus text format.

use prometheus_client::encoding::EncodeLabelSet;
use prometheus_client::metrics::counter::Counter;
use prometheus_client::metrics::family::Family;
use prometheus_client::metrics::gauge::Gauge;
use prometheus_client::metrics::histogram::{Histogram, exponential_buckets};
use prometheus_client::registry::Registry;

#[derive(Clone, Debug, Hash, PartialEq, Eq, EncodeLabelSet)]
pub struct AlgorithmLabel {
    pub algorithm: String,
}

#[derive(Clone, Debug, Hash, PartialEq, Eq, EncodeLabelSet)]
pub struct ReasonLabel {
    pub reason: String,
}

#[derive(Clone, Debug, Hash, PartialEq, Eq, EncodeLabelSet)]
pub struct StatusLabel {
    pub status: String,
}

/// Which store operation failed.
#[derive(Clone, Debug, Hash, PartialEq, Eq, EncodeLabelSet)]
pub struct OpLabel {
    pub op: &'static str,
}

/// Store errors that nothing is there to answer: a background thread's (the
/// SQLite checkpoints, the TTL janitor) or a cleanup's. Each is counted under its
/// operation and logged at warn, so a failing disk or database shows in
/// `/metrics` instead of only in the log. The store owns one (its own threads
/// count into it) and [`Metrics`] exports it.
#[derive(Clone, Debug, Default)]
pub struct StoreErrors(Family<OpLabel, Counter>);

impl StoreErrors {
    /// Every operation counted, exported at 0 before the first error.
    pub const OPS: &[&str] = &[
        "checkpoint",
        "fsync",
        "purge",
        "commit",
        "recover",
        "delete",
        "progress",
        "cancel",
        "claim",
        "lease",
        "read",
    ];

    /// Counts one failure of `op` (one of [`Self::OPS`]) and logs it.
    pub fn record(&self, op: &'static str, error: &dyn std::fmt::Display) {
        debug_assert!(Self::OPS.contains(&op), "{op}");
        self.0.get_or_create(&OpLabel { op }).inc();
        tracing::warn!(op, error = %error, "job store error");
    }

    /// `r`'s value; an error is recorded under `op` (see [`Self::record`]).
    pub fn check<T, E: std::fmt::Display>(&self, op: &'static str, r: Result<T, E>) -> Option<T> {
        r.inspect_err(|e| self.record(op, e)).ok()
    }

    /// Failures of `op` so far.
    pub fn count(&self, op: &'static str) -> u64 {
        self.0.get_or_create(&OpLabel { op }).get()
    }
}

type HistFamily = Family<AlgorithmLabel, Histogram, fn() -> Histogram>;

pub struct Metrics {
    registry: Registry,
    pub submitted: Counter,
    pub rejected: Family<ReasonLabel, Counter>,
    pub finished: Family<StatusLabel, Counter>,
    pub queue_depth: Gauge,
    pub running: Gauge,
    pub run_seconds: HistFamily,
    pub latency_seconds: HistFamily,
    pub expansions: HistFamily,
    pub store_errors: StoreErrors,
}

fn seconds_histogram() -> Histogram {
    Histogram::new(exponential_buckets(0.0005, 2.0, 18))
}

fn expansions_histogram() -> Histogram {
    Histogram::new(exponential_buckets(100.0, 4.0, 12))
}

impl Default for Metrics {
    fn default() -> Self {
        Self::new(StoreErrors::default())
    }
}

impl Metrics {
    /// The service's metrics, exporting `store_errors` (the store's own).
    pub fn new(store_errors: StoreErrors) -> Self {
        let mut registry = Registry::with_prefix("rover_planner");
        let m = Self {
            submitted: Counter::default(),
            rejected: Family::default(),
            finished: Family::default(),
            queue_depth: Gauge::default(),
            running: Gauge::default(),
            run_seconds: Family::new_with_constructor(seconds_histogram as fn() -> Histogram),
            latency_seconds: Family::new_with_constructor(seconds_histogram as fn() -> Histogram),
            expansions: Family::new_with_constructor(expansions_histogram as fn() -> Histogram),
            store_errors,
            registry: Registry::default(),
        };
        for &op in StoreErrors::OPS {
            m.store_errors.count(op);
        }
        registry.register("jobs_submitted", "Jobs accepted (202)", m.submitted.clone());
        registry.register(
            "jobs_rejected",
            "Submissions refused, by reason",
            m.rejected.clone(),
        );
        registry.register(
            "jobs_finished",
            "Jobs that reached a final state, by state",
            m.finished.clone(),
        );
        registry.register(
            "queue_depth",
            "Jobs waiting in the queue",
            m.queue_depth.clone(),
        );
        registry.register("jobs_running", "Jobs running now", m.running.clone());
        registry.register(
            "job_run_seconds",
            "Planning time per job, by algorithm",
            m.run_seconds.clone(),
        );
        registry.register(
            "job_latency_seconds",
            "Submit-to-done time per job, by algorithm",
            m.latency_seconds.clone(),
        );
        registry.register(
            "search_expansions",
            "Nodes expanded per job, by algorithm",
            m.expansions.clone(),
        );
        registry.register(
            "store_errors",
            "Job store errors no request was there to answer, by operation",
            m.store_errors.0.clone(),
        );
        Self { registry, ..m }
    }

    pub fn reject(&self, reason: &str) {
        self.rejected
            .get_or_create(&ReasonLabel {
                reason: reason.into(),
            })
            .inc();
    }

    pub fn encode(&self) -> String {
        let mut out = String::new();
        prometheus_client::encoding::text::encode(&mut out, &self.registry)
            .expect("metrics encode to a String");
        out
    }
}
