//! How to cross the ground: validated setups, the search engine and its node
//! types, and the trajectory products. Knows terrain; knows nothing of jobs or HTTP.
//!
//! A request ([`request`]) is checked without a terrain ([`validate`]), then against
//! one ([`prepare`]), which hands back the chosen family's setup ([`Prepared`]);
//! [`solve`] runs it on its family ([`grid`], [`sampling`], [`hybrid`]), all of which
//! share the terrain's cost and validity ([`cost`]) and build their result the same
//! way ([`output`]). Failures are [`error::PlanError`].

pub mod check;
pub mod cost;
pub mod error;
pub mod grid;
pub mod hybrid;
pub mod memory;
pub mod objective;
pub mod output;
pub mod prepare;
pub mod request;
pub mod sampling;
pub mod search;
pub mod smooth;
pub mod solve;
pub mod tour;
pub mod trajectory;
pub mod validate;
pub mod zones;

pub use error::{BlockedBy, NoPathReport, PlanError};
pub use output::{Endpoint, Leg, PathOut, PlanOutput, PlanStats};
pub use prepare::{Prepared, prepare};
pub use request::{
    Algorithm, Constraints, CostModel, CostSpec, EnergySpec, Extension, Family, Footprint, Frame,
    GoalHeading, HeuristicKind, LayerWeight, Location, PlanRequest, PlannerSpec, Rewiring,
    Smoothing, TimeSpec, Zone,
};
pub use search::{Budget, CancelToken, Progress, StopReason};
pub use solve::solve;
pub use validate::{MAX_VIA, MAX_WAYPOINTS, validate_params};
