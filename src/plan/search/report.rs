//! What a search hands back: how it ended ([`Outcome`]) and its bookkeeping
//! ([`Report`]), which callers read to explain a failure (what was reached, what
//! was expanded) or to take the payloads along the path. One type for the one-sided
//! engine and the two-sided search alike.

use super::budget::StopReason;
use super::store::{Book, CLOSED, NO_PARENT};
use super::words::{CLOSED_BIT, rec_g};

/// How a search ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// A goal state was taken off the queue: `path` runs start to goal.
    Found { path: Vec<u32>, cost: f64 },
    /// The queue ran dry: no goal is reachable.
    Exhausted,
    /// The budget ran out first.
    Stopped(StopReason),
}

/// The outcome plus the search's bookkeeping, for explaining failures.
#[derive(Debug)]
pub struct Report<P> {
    pub outcome: Outcome,
    pub expanded: u64,
    pub(super) book: Book<P>,
}

impl<P: Copy + Default> Report<P> {
    /// Best known cost of a state (`INFINITY` where never reached).
    pub fn g(&self, s: u32) -> f64 {
        match &self.book {
            Book::Dense { rec, start, .. } => match rec[s as usize] {
                0 if s != *start => f64::INFINITY,
                w => rec_g(w),
            },
            Book::Sparse(t) => t.find(s).map_or(f64::INFINITY, |k| t.nodes[k].g),
        }
    }
    /// Payload stored with a reached state's best cost.
    pub fn payload(&self, s: u32) -> Option<P> {
        match &self.book {
            Book::Dense {
                rec,
                payload,
                start,
                ..
            } => (rec[s as usize] != 0 || s == *start).then(|| payload[s as usize]),
            Book::Sparse(t) => t.find(s).map(|k| t.nodes[k].payload),
        }
    }
    /// The state a reached state's best cost came from (`None` for the start, a
    /// state never reached, or a reversible space, which keeps no parents).
    pub fn parent(&self, s: u32) -> Option<u32> {
        let p = match &self.book {
            Book::Dense { rec, parent, .. } => {
                if rec[s as usize] == 0 {
                    return None;
                }
                *parent.get(s as usize)?
            }
            Book::Sparse(t) => t.parent_of(s)?,
        };
        (p != NO_PARENT).then_some(p)
    }
    /// Every state of the dense layout in order, with its cost where it was
    /// expanded (`None` elsewhere) and its payload (meaningful where it was
    /// reached); `None` for the sparse layout. For callers that read every state,
    /// a pass over the arrays instead of a look-up per state.
    pub fn dense_expanded(&self) -> Option<impl Iterator<Item = (Option<f64>, P)> + '_> {
        match &self.book {
            Book::Dense { rec, payload, .. } => Some(
                rec.iter()
                    .zip(payload)
                    .map(|(&w, &p)| ((w & CLOSED_BIT != 0).then(|| rec_g(w)), p)),
            ),
            Book::Sparse(_) => None,
        }
    }
    /// Whether a state was expanded.
    pub fn closed(&self, s: u32) -> bool {
        match &self.book {
            Book::Dense { rec, .. } => rec[s as usize] & CLOSED_BIT != 0,
            Book::Sparse(t) => t.find(s).is_some_and(|k| t.nodes[k].state == CLOSED),
        }
    }
    /// Number of expanded states.
    pub fn closed_count(&self) -> usize {
        match &self.book {
            Book::Dense { rec, .. } => rec.iter().filter(|&&w| w & CLOSED_BIT != 0).count(),
            Book::Sparse(t) => t.nodes.iter().filter(|n| n.state == CLOSED).count(),
        }
    }
    /// Number of states that were given a cost at least once.
    pub fn reached_count(&self) -> usize {
        match &self.book {
            Book::Dense { rec, start, .. } => {
                let seen = rec.iter().filter(|&&w| w != 0).count();
                // The start is reached even while its word still reads 0 (open, cost 0).
                seen + usize::from(rec[*start as usize] == 0)
            }
            Book::Sparse(t) => t.nodes.len(),
        }
    }
    /// The payloads of `Outcome::Found`'s path, in path order (empty otherwise).
    pub fn path_payloads(&self) -> Vec<P> {
        match &self.outcome {
            Outcome::Found { path, .. } => path
                .iter()
                .map(|&s| self.payload(s).unwrap_or_default())
                .collect(),
            _ => Vec::new(),
        }
    }
}
