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
}

fn seconds_histogram() -> Histogram {
    Histogram::new(exponential_buckets(0.0005, 2.0, 18))
}

fn expansions_histogram() -> Histogram {
    Histogram::new(exponential_buckets(100.0, 4.0, 12))
}

impl Default for Metrics {
    fn default() -> Self {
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
            registry: Registry::default(),
        };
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
        Self { registry, ..m }
    }
}

impl Metrics {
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
