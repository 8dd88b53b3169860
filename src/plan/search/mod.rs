//! One best-first search engine. Node types plug in through [`SearchSpace`]: the
//! grid of `reference-v1` and the SE(2) bins of Hybrid-A* (`plan::hybrid`). States
//! are dense indices, so the engine keeps its bookkeeping in flat arrays (a word of
//! cost and open/closed flag, and a parent unless the space is reversible) sized
//! once per search: nothing is hashed or allocated per expansion. A
//! space whose searches touch only a sliver of its states (SE(2): cells x heading
//! bins) opts into the sparse layout instead, an open-addressing table over the
//! reached states only, see [`SearchSpace::SPARSE`].
//!
//! The files, each using only those before it: `space` (what a node type
//! implements), `budget` (limits and cancellation), `words` (the dense layout's
//! cost words), `store` (per-state bookkeeping, dense or sparse), `report` (what a
//! search hands back), `queue` (open lists), `settle` (the bucket list of a raster-wide Dijkstra), `engine` ([`best_first`]),
//! `rings` and `parallel` (that Dijkstra with each bucket settled on several
//! threads) and
//! `bidir` (the same A* from both ends). This file only names their public items here, so
//! `plan::search::X` is the one path callers use.

pub mod bidir;
mod budget;
mod engine;
pub mod parallel;
pub mod queue;
mod report;
mod rings;
pub mod settle;
mod space;
mod store;
mod words;

pub use budget::{Budget, CancelToken, Progress, StopReason};
pub use engine::{Settings, best_first};
pub use parallel::{default_threads, settle_all};
pub use report::{Outcome, Report};
pub(crate) use space::{EveryMove, mask8, prefetch};
pub use space::{SearchSpace, Visit};
