//! The 8- or 4-connected grid of `reference-v1` as a node type of the one engine,
//! and the grid planners built on it: A*, Dijkstra, weighted A*, the thesis's A*.
//!
//! - [`setup`]: the validated setup; [`space`]: the `SearchSpace`, generic over the
//!   [`objective`] (`reference-v1`, `energy-v1`, `time-v1`); [`run`]: one
//!   search, one- or two-sided; [`reach`]: cost-distance from sources to every
//!   cell; [`matrix`]: optimal paths between sources and targets; [`ordered`]:
//!   goals in their cheapest visiting order; [`explain`]: why there is no path; [`legs`]: a whole
//!   mission (via points, smoothing) into the result body.
//!
//! Memory per cell during a search: one 8 B word of cost and open/closed flag (two
//! for a two-sided search), no parent (paths walk back through the costs: the grid
//! is reversible) and no payload, zero-initialised (only the 4 KiB pages a search
//! writes are ever faulted in or cleared), plus the open list (proportional to the
//! frontier), on top of the terrain's shared heights (8 B) and surface records
//! (`[n_x, n_y, z]`, 24 B); a search reads only the records.

pub mod explain;
pub mod legs;
pub mod matrix;
pub mod objective;
pub mod ordered;
pub mod reach;
pub mod reach_path;
pub mod run;
pub mod setup;
pub mod space;

pub use legs::solve;
pub use run::{GridFailure, GridPlan, TWO_SIDED_AUTO_CELLS, plan, two_sided_wanted};
pub use setup::{Connectivity, GridSetup};
pub use space::GridSpace;
