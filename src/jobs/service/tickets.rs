//! [`Tickets`]: how a submission wakes exactly one planner thread.

use parking_lot::{Condvar, Mutex};

/// Runs waiting for a planner thread, as a count: each `enqueue` adds one and wakes
/// a thread, which takes one and runs the queue's head. Each planner thread of the
/// rayon pool blocks here for its whole life, rather than going back to rayon
/// between jobs: rayon's idle threads spin and yield before they sleep, which on
/// the 2-core load test at 200 jobs/s cost the planner threads 0.80 ms of CPU a
/// job, against 0.60 ms waiting here.
#[derive(Default)]
pub(super) struct Tickets {
    /// (waiting runs, closed)
    state: Mutex<(usize, bool)>,
    ready: Condvar,
}

impl Tickets {
    pub(super) fn add(&self) {
        self.state.lock().0 += 1;
        self.ready.notify_one();
    }

    /// Blocks for a run; `false` once the service is gone.
    pub(super) fn take(&self) -> bool {
        let mut s = self.state.lock();
        while s.0 == 0 && !s.1 {
            self.ready.wait(&mut s);
        }
        if s.1 {
            return false;
        }
        s.0 -= 1;
        true
    }

    /// Adds a run unless `most` are waiting already. Over a shared store a run is
    /// "claim until the queue is empty", so more wake-ups than planner threads
    /// would only be claims that find nothing.
    pub(super) fn add_upto(&self, most: usize) {
        let mut s = self.state.lock();
        if s.0 < most {
            s.0 += 1;
            drop(s);
            self.ready.notify_one();
        }
    }

    /// Blocks for a run or until `timeout` passes (taking the run if one came);
    /// `false` once the service is gone.
    pub(super) fn take_timeout(&self, timeout: std::time::Duration) -> bool {
        let mut s = self.state.lock();
        if s.0 == 0 && !s.1 {
            let _ = self.ready.wait_for(&mut s, timeout);
        }
        if s.1 {
            return false;
        }
        s.0 = s.0.saturating_sub(1);
        true
    }

    pub(super) fn close(&self) {
        self.state.lock().1 = true;
        self.ready.notify_all();
    }
}
