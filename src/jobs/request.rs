//! A job request as clients send it, decoded so that every error names its field.

use super::job::Priority;
use crate::field::{self, FieldError};
use crate::plan::{Constraints, CostSpec, Location, PlanRequest, PlannerSpec};
use crate::rover::SimulationSettings;
use crate::terrain::TerrainSpec;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

fn default_waypoints() -> usize {
    30
}

/// A planning job (`POST /v1/jobs`, `POST /v1/plan`, `rover-planner plan`).
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct JobRequest {
    /// The ground: a stored terrain `{"id"}`, an inline grid, or a generator.
    pub terrain: TerrainSpec,
    /// Start cell or point (default: cell (0, 0)).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub start: Option<Location>,
    /// Goal cell or point (default: the last cell, (rows-1, cols-1)).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub goal: Option<Location>,
    /// Cells or points to pass through, in order; each leg is planned optimally and
    /// reported in `legs`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub via: Vec<Location>,
    /// Algorithm and its parameters (default: `astar` with its defaults).
    #[serde(default)]
    pub planner: PlannerSpec,
    /// Vehicle limits the path must respect (default: 30 deg slope, no step limit).
    #[serde(default)]
    pub constraints: Constraints,
    /// Move cost model (default: `reference-v1` with `normal_weight` 1).
    #[serde(default)]
    pub cost: CostSpec,
    /// Number of waypoints in the resampled table (default 30).
    #[serde(default = "default_waypoints")]
    pub waypoints: usize,
    /// Drive the path with the rover simulation: `true` (defaults) or a settings
    /// object; absent or `false` for none.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<crate::rover::settings::SimulateField>)]
    pub simulate: Option<SimulationSettings>,
    /// Queue priority (default `normal`).
    #[serde(default)]
    pub priority: Priority,
    /// The job must be finished this many milliseconds after it was accepted, or it
    /// fails with `deadline-exceeded` (capped by the server's `--max-deadline-ms`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub deadline_ms: Option<u64>,
}

/// The wire form: terrain decoded in a second step so its errors say `terrain.x`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Wire {
    terrain: serde_json::Value,
    #[serde(default)]
    start: Option<Location>,
    #[serde(default)]
    goal: Option<Location>,
    #[serde(default)]
    via: Vec<Location>,
    #[serde(default)]
    planner: PlannerSpec,
    #[serde(default)]
    constraints: Constraints,
    #[serde(default)]
    cost: CostSpec,
    #[serde(default = "default_waypoints")]
    waypoints: usize,
    #[serde(default)]
    simulate: serde_json::Value,
    #[serde(default)]
    priority: Priority,
    #[serde(default)]
    deadline_ms: Option<u64>,
}

/// Why a body could not become a [`JobRequest`].
#[derive(Debug, Clone, PartialEq)]
pub enum DecodeError {
    /// Not JSON at all (or truncated).
    Syntax(FieldError),
    /// JSON of the wrong shape or values.
    Invalid(Vec<FieldError>),
}

impl JobRequest {
    pub fn from_json(bytes: &[u8]) -> Result<Self, DecodeError> {
        // Syntax first, so a truncated body is a 400 and not a complaint about a field.
        let value: serde_json::Value = field::from_slice(bytes).map_err(DecodeError::Syntax)?;
        let w: Wire = field::from_value(value).map_err(|e| DecodeError::Invalid(vec![e]))?;
        let terrain = TerrainSpec::from_value(w.terrain)
            .map_err(|e| DecodeError::Invalid(vec![e.within("terrain")]))?;
        let simulate = SimulationSettings::from_request_value(w.simulate)
            .map_err(|e| DecodeError::Invalid(vec![e.within("simulate")]))?;
        let req = JobRequest {
            terrain,
            start: w.start,
            goal: w.goal,
            via: w.via,
            planner: w.planner,
            constraints: w.constraints,
            cost: w.cost,
            waypoints: w.waypoints,
            simulate,
            priority: w.priority,
            deadline_ms: w.deadline_ms,
        };
        if let Err(e) = super::cost::resolve(&req.cost) {
            return Err(DecodeError::Invalid(vec![e]));
        }
        let mut errs = crate::plan::validate_params(&req.plan_request());
        if req.deadline_ms == Some(0) {
            errs.push(FieldError::new("deadline_ms", "must be at least 1"));
        }
        if errs.is_empty() {
            Ok(req)
        } else {
            Err(DecodeError::Invalid(errs))
        }
    }

    /// The planner's view of the request.
    pub fn plan_request(&self) -> PlanRequest {
        let mut planner = self.planner.clone();
        // Hybrid-A* checks the rover's body: the preset's unless the request says.
        if planner.algorithm == crate::plan::Algorithm::HybridAstar && planner.footprint.is_none() {
            planner.footprint = Some(super::cost::footprint(&self.cost));
        }
        PlanRequest {
            start: self.start.clone(),
            goal: self.goal.clone(),
            via: self.via.clone(),
            planner,
            constraints: self.constraints.clone(),
            cost: self.cost.clone(),
            waypoints: self.waypoints,
            // An unknown preset was refused by `from_json`; a request built in code
            // with one plans on the default preset's figures.
            cost_parameters: super::cost::resolve(&self.cost).unwrap_or_default(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_fields() {
        let e = JobRequest::from_json(
            br#"{"terrain":{"generator":"thesis"},"planner":{"connectivity":6}}"#,
        )
        .unwrap_err();
        let DecodeError::Invalid(errs) = e else {
            panic!("{e:?}")
        };
        assert_eq!(errs[0].field, "planner.connectivity");
        let e =
            JobRequest::from_json(br#"{"terrain":{"generator":"thesis","rows":"a"}}"#).unwrap_err();
        let DecodeError::Invalid(errs) = e else {
            panic!("{e:?}")
        };
        assert_eq!(errs[0].field, "terrain.rows");
        let e =
            JobRequest::from_json(br#"{"terrain":{"generator":"thesis"},"bogus":1}"#).unwrap_err();
        assert!(matches!(e, DecodeError::Invalid(_)));
        assert!(matches!(
            JobRequest::from_json(br#"{"terrain":"#),
            Err(DecodeError::Syntax(_))
        ));
        let ok = JobRequest::from_json(br#"{"terrain":{"generator":"thesis"}}"#).unwrap();
        assert_eq!(ok.waypoints, 30);
        assert_eq!(ok.simulate, None);
    }

    #[test]
    fn simulate_is_a_flag_or_settings_with_named_errors() {
        let on = JobRequest::from_json(br#"{"terrain":{"generator":"thesis"},"simulate":true}"#)
            .unwrap();
        assert_eq!(on.simulate, Some(SimulationSettings::default()));
        let off = JobRequest::from_json(br#"{"terrain":{"generator":"thesis"},"simulate":false}"#)
            .unwrap();
        assert_eq!(off.simulate, None);
        let e = JobRequest::from_json(
            br#"{"terrain":{"generator":"thesis"},"simulate":{"rover":{"mass_kg":-1}}}"#,
        )
        .unwrap_err();
        let DecodeError::Invalid(errs) = e else {
            panic!("{e:?}")
        };
        assert_eq!(errs[0].field, "simulate.rover.mass_kg");
    }
}
