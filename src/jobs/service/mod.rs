//! The job service: admits jobs (validated against their terrain, committed to the
//! durable store before they are acknowledged), queues them fairly, runs them on a
//! rayon pool, and recovers unfinished ones after a restart.
//!
//! `state` holds the shared types; each other file adds one concern's methods to
//! [`Service`]: `submit` and `views` (admitting and showing jobs), `terrain`
//! (terrain access), `run` (a job's run step), `workers` (the threads).

mod benchmark;
mod config;
mod cost_distance;
mod layers;
mod rasters;
mod ready;
mod replica;
mod run;
mod state;
mod submit;
mod terrain;
mod tickets;
mod views;
mod workers;

pub use config::{DEFAULT_MAX_BENCHMARK_RUNS, DEFAULT_MAX_JOB_MEMORY, ServiceConfig};
pub use layers::{LayerOptions, RESERVED_LAYER_NAMES, check_layer_name};
pub use ready::{run_once, run_once_with};
pub use state::Service;
pub use submit::Submitted;
pub use workers::host_name;
