//! The tracked simulation: a fixed-step run of the rover along a path over the
//! terrain, with its metrics, verdict and a downsampled time series.
//!
//! Kinematic state `(x, y, heading, v, kappa)`: `v` is the speed along the ground
//! (what the wheels roll), the horizontal advance is `v cos(pitch)`, the yaw rate
//! `v kappa`. Each step of `dt` holds the controller's commands and the attitude
//! from the start of the step and integrates the state with classical RK4; the
//! steering lag and its rate limit are part of the integrated dynamics. A point
//! turn is a separate mode: the rover stops, the corners swing to the point-turn
//! angles at their rate limit, the body turns on the spot, and the corners swing
//! back before it drives on.
//!
//! The run is a [`state::Sim`] (`state.rs`) stepped by the methods in `steps.rs`
//! and `advance.rs`; the metrics and sample thinning are in `metrics.rs`, the
//! verdict episodes in `verdict.rs`, the serialized result types in `result.rs`.

mod advance;
mod metrics;
mod result;
mod state;
mod steps;
mod verdict;

pub use result::{
    ReasonCode, SampleMode, SimulationMetrics, SimulationResult, SimulationSample,
    SimulationVerdict, VerdictReason,
};

use super::settings::SimulationSettings;
use crate::field::FieldError;
use crate::terrain::Terrain;
use state::Sim;

/// Drives `path` (its x and y; z is re-read from the terrain) over `terrain`.
/// Errors name the offending field: settings fields as in the `simulate` object,
/// path points as `path[i]`.
pub fn run(
    terrain: &Terrain,
    path: &[[f64; 3]],
    settings: &SimulationSettings,
) -> Result<SimulationResult, FieldError> {
    let mut sim = Sim::new(terrain, path, settings)?;
    loop {
        let stance = sim.stand();
        let place = sim.locate();
        sim.judge(&stance, &place);
        let cmd = sim.command(&stance, &place);
        let power = sim.power(&stance, &cmd);
        if let Some(last) = sim.record(&stance, &place, &cmd, power) {
            return Ok(sim.finish(last));
        }
        sim.advance(&stance, &cmd);
    }
}
