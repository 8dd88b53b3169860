//! What a vehicle makes of a path: the six-wheel rover model, its kinematics, the
//! path-tracking controllers and a tracked simulation over the terrain that reports
//! whether, and at what cost, a real vehicle could follow the path.
//!
//! Knows `terrain` (heights under the wheels) and nothing of jobs or HTTP. The one
//! entry point is [`simulate`]; a request's `simulate` object decodes with
//! [`SimulationSettings::from_value`].

pub mod contact;
pub mod control;
pub mod kinematics;
pub mod model;
pub mod settings;
pub mod simulate;

pub use model::{RoverParams, RoverPreset, RoverSpec};
pub use settings::{ControllerAlgorithm, ControllerSettings, SimulationSettings, SpeedPid};
pub use simulate::{
    ReasonCode, SampleMode, SimulationMetrics, SimulationResult, SimulationSample,
    SimulationVerdict, VerdictReason,
};

use crate::field::FieldError;
use crate::terrain::Terrain;

/// Drives `path` (points `[x, y, z]` in metres; z is ignored and re-read from the
/// terrain under the wheels) with the rover and controller of `settings`.
///
/// Deterministic: the same inputs give bit-identical results. Fails only on
/// invalid settings or a path with fewer than two distinct points, a non-finite
/// point or a point off the terrain; the error names the field (settings fields
/// relative to the `simulate` object, path points as `path[i]`). A path the rover
/// cannot follow is not an error: the result's verdict says why and where.
pub fn simulate(
    terrain: &Terrain,
    path: &[[f64; 3]],
    settings: &SimulationSettings,
) -> Result<SimulationResult, FieldError> {
    simulate::run(terrain, path, settings)
}
