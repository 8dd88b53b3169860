//! A search's limits and hooks: the expansion limit, the deadline, the cancel flag
//! and the published progress, and why a search stopped. The engine, the two-sided
//! search and the sampling planners all poll the same [`Budget`].

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering as AtomicOrdering};
use std::time::Instant;

/// Shared flag that stops a search (and anything else that polls it) early.
#[derive(Debug, Clone, Default)]
pub struct CancelToken(Arc<AtomicBool>);

impl CancelToken {
    pub fn new() -> Self {
        Self::default()
    }
    pub fn cancel(&self) {
        self.0.store(true, AtomicOrdering::Relaxed);
    }
    pub fn is_cancelled(&self) -> bool {
        self.0.load(AtomicOrdering::Relaxed)
    }
}

/// Expansion count that a search publishes while it runs, for progress reports.
#[derive(Debug, Clone, Default)]
pub struct Progress(Arc<AtomicU64>);

impl Progress {
    pub fn get(&self) -> u64 {
        self.0.load(AtomicOrdering::Relaxed)
    }
    pub(crate) fn set(&self, n: u64) {
        self.0.store(n, AtomicOrdering::Relaxed);
    }
}

/// Limits and hooks for one search.
#[derive(Debug, Clone, Default)]
pub struct Budget {
    /// Stop after this many expansions.
    pub max_expansions: Option<u64>,
    /// Stop at this instant.
    pub deadline: Option<Instant>,
    pub cancel: CancelToken,
    pub progress: Progress,
}

impl Budget {
    /// Why the search must stop now, by cancellation or deadline (the expansion
    /// limit is each search's own count); `None` to go on.
    pub fn interruption(&self) -> Option<StopReason> {
        if self.cancel.is_cancelled() {
            Some(StopReason::Cancelled)
        } else if self.deadline.is_some_and(|d| Instant::now() >= d) {
            Some(StopReason::Deadline)
        } else {
            None
        }
    }
}

/// How often (in expansions) the budget and progress are looked at.
pub(super) const POLL_EVERY: u64 = 1024;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    Cancelled,
    Deadline,
    ExpansionLimit,
}
