//! Running plans as work: requests, the queue, the worker pool and job state.
//! Uses `terrain` and `plan`; knows nothing of HTTP.

pub mod benchmark;
pub mod cost;
pub mod cost_distance;
pub mod job;
pub mod layer_info;
pub mod metrics;
pub mod owner;
pub mod problem;
pub mod queue;
pub mod request;
pub mod service;
pub mod simulate;
pub mod store;
pub mod tasks;
pub mod terrains;
pub mod validate;

pub use job::{JobResult, JobStatus, JobView};
pub use owner::ANONYMOUS;
pub use problem::Problem;
pub use request::{DecodeError, JobRequest};
pub use service::{Service, ServiceConfig, Submitted, run_once, run_once_with};
