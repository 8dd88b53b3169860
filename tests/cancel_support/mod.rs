//! The planners' cancellation check, shared by the grid and hybrid tests: cancel a
//! search once it has published progress, and require it to stop soon after,
//! saying it was cancelled.

use rover_planner::plan::{self, Budget, PlanError, Prepared, StopReason};
use rover_planner::terrain::Terrain;
use std::time::{Duration, Instant};

/// Solves `prepared`, cancelling it from another thread once it is under way; the
/// solve must end `Cancelled` within 100 ms of the cancel.
pub fn assert_stops_soon_after_cancel(t: &Terrain, prepared: &Prepared) {
    let budget = Budget::default();
    let (cancel, progress) = (budget.cancel.clone(), budget.progress.clone());
    let canceller = std::thread::spawn(move || {
        // Wait until the search is under way, then cancel.
        while progress.get() == 0 {
            std::thread::sleep(Duration::from_millis(1));
        }
        let at = Instant::now();
        cancel.cancel();
        at
    });
    let res = plan::solve(t, prepared, 30, &budget);
    let stopped_at = Instant::now();
    let cancelled_at = canceller.join().unwrap();
    match res {
        Err(PlanError::Stopped {
            reason: StopReason::Cancelled,
            ..
        }) => assert!(stopped_at.duration_since(cancelled_at) < Duration::from_millis(100)),
        other => panic!(
            "expected a cancelled search, got {:?}",
            other.map(|o| o.stats)
        ),
    }
}
