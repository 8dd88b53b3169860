//! Verdict bookkeeping: the episodes of each reason a run is not feasible, so one
//! long excursion is one reason, with its message written at its peak.

use super::result::{ReasonCode, VerdictReason};

/// Open episodes of each reason, so one long excursion is one reason.
pub(super) struct Reasons {
    pub(super) list: Vec<VerdictReason>,
    open: [Option<(usize, f64)>; 6],
}

const MAX_REASONS_PER_CODE: usize = 20;

impl Reasons {
    pub(super) fn new() -> Self {
        Reasons {
            list: Vec::new(),
            open: [None; 6],
        }
    }

    fn slot(code: ReasonCode) -> usize {
        match code {
            ReasonCode::TiltLimit => 0,
            ReasonCode::TipOver => 1,
            ReasonCode::CrossTrack => 2,
            ReasonCode::NoGround => 3,
            ReasonCode::OffTerrain => 4,
            ReasonCode::GoalNotReached => 5,
        }
    }

    /// Updates an episode: `value` is `Some(magnitude)` while the condition holds.
    /// `describe(peak)` writes the message once the peak is known.
    pub(super) fn track(
        &mut self,
        code: ReasonCode,
        value: Option<f64>,
        at: (f64, f64, f64, f64),
        describe: impl Fn(f64) -> String,
    ) {
        let slot = Self::slot(code);
        match (value, self.open[slot]) {
            (Some(v), None) => {
                let n = self.list.iter().filter(|r| r.code == code).count();
                if n < MAX_REASONS_PER_CODE {
                    self.list.push(VerdictReason {
                        code,
                        message: describe(v),
                        s_m: at.0,
                        x: at.1,
                        y: at.2,
                        t: at.3,
                    });
                    self.open[slot] = Some((self.list.len() - 1, v));
                } else {
                    self.open[slot] = Some((usize::MAX, v));
                }
            }
            (Some(v), Some((i, peak))) if v > peak => {
                if i != usize::MAX {
                    self.list[i].message = describe(v);
                }
                self.open[slot] = Some((i, v));
            }
            (None, Some(_)) => self.open[slot] = None,
            _ => {}
        }
    }
}
