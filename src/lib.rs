//! rover-planner: terrain-aware path planning for wheeled rovers, as a job service.
//!
//! Layers, innermost first: [`terrain`] (what the ground is), [`plan`] (how to cross
//! it), [`rover`] (what a vehicle makes of it), [`jobs`] (running plans as work),
//! [`api`] (exposing jobs over HTTP). Each layer uses only those before it.

pub mod api;
pub mod cli;
pub mod config;
pub mod field;
pub mod fuzzing;
pub mod hugepages;
pub mod jobs;
pub mod plan;
pub mod render;
pub mod rover;
pub mod stats;
pub mod terrain;
