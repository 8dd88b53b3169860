//! Driving a path the client supplies (`POST /v1/simulate`): the same rover
//! simulation a planning job runs, on a stored or inline terrain, answered at once.

use super::problem::Problem;
use super::request::DecodeError;
use super::service::Service;
use crate::field::{self, FieldError};
use crate::rover::{self, SimulationResult, SimulationSettings};
use crate::terrain::TerrainSpec;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// Most points a supplied path may have.
pub const MAX_PATH_POINTS: usize = 100_000;

/// A path to drive over a terrain.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct SimulateRequest {
    /// The ground: a stored terrain `{"id"}`, an inline grid, or a generator.
    pub terrain: TerrainSpec,
    /// Points `[x, y]` or `[x, y, z]` in metres (z is ignored: heights come from
    /// the terrain), at least two distinct ones.
    #[schema(value_type = Vec<Vec<f64>>)]
    pub path: Vec<[f64; 3]>,
    /// Rover and controller settings: `true` or absent for the defaults, or an object.
    #[schema(value_type = Option<crate::rover::settings::SimulateField>)]
    pub simulate: SimulationSettings,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Wire {
    terrain: serde_json::Value,
    path: Vec<Vec<f64>>,
    #[serde(default)]
    simulate: Option<serde_json::Value>,
}

impl SimulateRequest {
    /// Decodes a body; every error names its field (`path[3]`, `simulate.dt_s`).
    pub fn from_json(bytes: &[u8]) -> Result<Self, DecodeError> {
        let value: serde_json::Value = field::from_slice(bytes).map_err(DecodeError::Syntax)?;
        let invalid = |e: FieldError| DecodeError::Invalid(vec![e]);
        let w: Wire = field::from_value(value).map_err(invalid)?;
        let terrain =
            TerrainSpec::from_value(w.terrain).map_err(|e| invalid(e.within("terrain")))?;
        if w.path.len() > MAX_PATH_POINTS {
            return Err(invalid(FieldError::new(
                "path",
                format!("has {} points, more than {MAX_PATH_POINTS}", w.path.len()),
            )));
        }
        let mut path = Vec::with_capacity(w.path.len());
        for (i, p) in w.path.iter().enumerate() {
            match p.as_slice() {
                [x, y] => path.push([*x, *y, 0.0]),
                [x, y, z] => path.push([*x, *y, *z]),
                _ => {
                    return Err(invalid(FieldError::new(
                        format!("path[{i}]"),
                        format!("expected [x, y] or [x, y, z] (got {} numbers)", p.len()),
                    )));
                }
            }
        }
        let simulate = match w.simulate {
            None | Some(serde_json::Value::Null) => SimulationSettings::default(),
            Some(v) => {
                SimulationSettings::from_value(v).map_err(|e| invalid(e.within("simulate")))?
            }
        };
        Ok(Self {
            terrain,
            path,
            simulate,
        })
    }
}

impl Service {
    /// Resolves the terrain and drives the path (blocking; bounded by the
    /// simulation's step limit).
    pub fn simulate_path(
        &self,
        owner: &str,
        req: &SimulateRequest,
    ) -> Result<SimulationResult, Problem> {
        let terrain = self.resolve(owner, &req.terrain)?;
        rover::simulate(&terrain, &req.path, &req.simulate).map_err(|e| Problem::invalid(vec![e]))
    }
}
