//! Checking a path the client has (`POST /v1/validate`) against a terrain, limits,
//! zones and layers: yesterday's route against today's hazard map, answered at once.

use super::problem::Problem;
use super::request::DecodeError;
use super::service::Service;
use super::simulate::MAX_PATH_POINTS;
use crate::field::{self, FieldError};
use crate::plan::check::{self, CheckReport};
use crate::plan::prepare::location_point;
use crate::plan::{Constraints, CostSpec, Location, PlanRequest};
use crate::terrain::TerrainSpec;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// A path to check.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct ValidateRequest {
    /// The ground: a stored terrain `{"id"}`, an inline grid, or a generator.
    pub terrain: TerrainSpec,
    /// At least two points: `[x, y]` (terrain frame), or objects `{"x","y"}`,
    /// `{"lon","lat"}` (a terrain with a CRS) or `{"row","col"}` (a cell centre).
    #[schema(value_type = Vec<Object>)]
    pub path: Vec<Location>,
    /// Limits (`max_slope_deg`, `max_step_m`, `max_pitch_deg`, `max_roll_deg`),
    /// `keep_out` and `clearance_m`, as a job takes them.
    pub constraints: Constraints,
    /// `zones` and `layers`, as a job takes them (other fields are ignored).
    pub cost: CostSpec,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Wire {
    terrain: serde_json::Value,
    path: Vec<serde_json::Value>,
    #[serde(default)]
    constraints: Constraints,
    #[serde(default)]
    cost: CostSpec,
}

impl ValidateRequest {
    /// Decodes a body; every error names its field.
    pub fn from_json(bytes: &[u8]) -> Result<Self, DecodeError> {
        let value: serde_json::Value = field::from_slice(bytes).map_err(DecodeError::Syntax)?;
        let invalid = |e: FieldError| DecodeError::Invalid(vec![e]);
        let w: Wire = field::from_value(value).map_err(invalid)?;
        let terrain =
            TerrainSpec::from_value(w.terrain).map_err(|e| invalid(e.within("terrain")))?;
        if !(2..=MAX_PATH_POINTS).contains(&w.path.len()) {
            return Err(invalid(FieldError::new(
                "path",
                format!("needs 2 to {MAX_PATH_POINTS} points (got {})", w.path.len()),
            )));
        }
        let mut path = Vec::with_capacity(w.path.len());
        for (i, p) in w.path.into_iter().enumerate() {
            let at = format!("path[{i}]");
            let loc = match &p {
                serde_json::Value::Array(a) => match a
                    .iter()
                    .map(|v| v.as_f64())
                    .collect::<Option<Vec<f64>>>()
                {
                    Some(n) if (2..=3).contains(&n.len()) => Location {
                        x: Some(n[0]),
                        y: Some(n[1]),
                        ..Location::default()
                    },
                    _ => return Err(invalid(FieldError::new(at, "expected [x, y] or [x, y, z]"))),
                },
                _ => field::from_value(p).map_err(|e| invalid(e.within(&at)))?,
            };
            path.push(loc);
        }
        Ok(Self {
            terrain,
            path,
            constraints: w.constraints,
            cost: w.cost,
        })
    }
}

impl Service {
    /// Resolves the terrain and checks the path (blocking; bounded by
    /// [`check::MAX_SAMPLES`]).
    pub fn validate_path(
        &self,
        owner: &str,
        req: &ValidateRequest,
    ) -> Result<CheckReport, Problem> {
        let terrain = self.resolve(owner, &req.terrain)?;
        let points = req
            .path
            .iter()
            .enumerate()
            .map(|(i, l)| location_point(&terrain, l, &format!("path[{i}]")))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| Problem::invalid(vec![e]))?;
        let plan_req = PlanRequest {
            constraints: req.constraints.clone(),
            cost: req.cost.clone(),
            ..PlanRequest::default()
        };
        let layers = self.user_layers(owner, &terrain, &req.cost)?;
        check::check(&terrain, &plan_req, &layers, &points).map_err(Problem::invalid)
    }
}
