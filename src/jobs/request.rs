//! A job request as clients send it, decoded so that every error names its field.

use super::benchmark::{BenchPlanner, RunBudget, Seeds};
use super::job::Priority;
use super::tasks::{Stops, Task, TaskFields};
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
#[schema(example = json!({"terrain": {"generator": "thesis"},
    "start": {"x": 2.0, "y": 2.0}, "goal": {"x": 48.0, "y": 48.0}}))]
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
    /// `path` (default), `reachability`, `matrix`, `tour` or `benchmark`.
    #[serde(default, skip_serializing_if = "is_path")]
    pub task: Task,
    /// `benchmark`: the planner settings to compare, each a path job's `planner`
    /// (less `seed`) with an optional `label`; every entry runs once per seed.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub planners: Vec<BenchPlanner>,
    /// `benchmark`: a list of seeds, or a count `n` for the seeds `0..n`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seeds: Option<Seeds>,
    /// `benchmark`: each run's `max_iterations` and `time_limit_ms` where its
    /// entry gives none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub budget: Option<RunBudget>,
    /// The stops of a `tour`, in any order (1 to 64).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub goals: Vec<Location>,
    /// A `tour` ends back at `start` (default false: at its last goal, or at
    /// `end` when one is given).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub return_to_start: bool,
    /// Where a `tour` ends after its last goal (default: at that goal).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end: Option<Location>,
    /// `reachability`: several sources instead of `start` (each cell's cost is from
    /// the cheapest of them); `matrix`: the rows' sources (1 to 64).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sources: Vec<Location>,
    /// `matrix`: the columns' targets (1 to 64).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub targets: Vec<Location>,
    /// `reachability`: leave cells costing more unreached (in the cost model's
    /// units: `reference-v1` weighted metres, `energy-v1` Wh, `time-v1` s); the
    /// search stops there.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_cost: Option<f64>,
    /// `reachability`: thresholds (cost model units, up to 32) whose regions come as
    /// GeoJSON polygons (`result?format=geojson`) and are counted in the result.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub isochrones: Vec<f64>,
    /// `matrix`: each entry's path as points in `matrix.paths` (default false).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub paths: bool,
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
    planner: Option<PlannerSpec>,
    #[serde(default)]
    planners: Vec<serde_json::Value>,
    #[serde(default)]
    seeds: Option<serde_json::Value>,
    #[serde(default)]
    budget: Option<RunBudget>,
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
    #[serde(default)]
    task: Task,
    #[serde(default)]
    goals: Vec<Location>,
    #[serde(default)]
    return_to_start: bool,
    #[serde(default)]
    end: Option<Location>,
    #[serde(default)]
    sources: Vec<Location>,
    #[serde(default)]
    targets: Vec<Location>,
    #[serde(default)]
    max_cost: Option<f64>,
    #[serde(default)]
    isochrones: Vec<f64>,
    #[serde(default)]
    paths: bool,
}

fn is_path(t: &Task) -> bool {
    *t == Task::Path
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
        let mut errs = Vec::new();
        let planners: Vec<BenchPlanner> = (w.planners.into_iter().enumerate())
            .filter_map(|(i, v)| BenchPlanner::decode(i, v).map_err(|e| errs.push(e)).ok())
            .collect();
        let seeds = match w.seeds.map(Seeds::decode) {
            Some(Err(e)) => {
                errs.push(e);
                None
            }
            Some(Ok(s)) => Some(s),
            None => None,
        };
        if !errs.is_empty() {
            return Err(DecodeError::Invalid(errs));
        }
        if w.planner.is_some() && w.task == Task::Benchmark {
            errs.push(FieldError::new(
                "planner",
                "a benchmark takes its planner settings as a list, `planners`",
            ));
        }
        let req = JobRequest {
            terrain,
            start: w.start,
            goal: w.goal,
            via: w.via,
            planner: w.planner.unwrap_or_default(),
            planners,
            seeds,
            budget: w.budget,
            constraints: w.constraints,
            cost: w.cost,
            waypoints: w.waypoints,
            simulate,
            priority: w.priority,
            deadline_ms: w.deadline_ms,
            task: w.task,
            goals: w.goals,
            return_to_start: w.return_to_start,
            end: w.end,
            sources: w.sources,
            targets: w.targets,
            max_cost: w.max_cost,
            isochrones: w.isochrones,
            paths: w.paths,
        };
        if let Err(e) = super::cost::resolve(&req.cost) {
            return Err(DecodeError::Invalid(vec![e]));
        }
        let stops = req.stops();
        errs.extend(req.task_fields().errors());
        if req.task == Task::Benchmark {
            errs.extend(req.benchmark_errors());
        } else {
            errs.extend(
                crate::plan::validate_params(&req.plan_request())
                    .into_iter()
                    .filter_map(|e| stops.rename(e)),
            );
        }
        if !matches!(req.task, Task::Path | Task::Benchmark)
            && req.planner.algorithm.family() != crate::plan::request::Family::Grid
        {
            errs.push(FieldError::new(
                "planner.algorithm",
                format!(
                    "a `task: {}` job runs on exact grid costs: use astar, dijkstra or thesis-astar",
                    req.task.as_str()
                ),
            ));
        }
        if req.deadline_ms == Some(0) {
            errs.push(FieldError::new("deadline_ms", "must be at least 1"));
        }
        if errs.is_empty() {
            Ok(req)
        } else {
            Err(DecodeError::Invalid(errs))
        }
    }

    /// The checks of a benchmark's entries that need no terrain: each as the path
    /// job it runs as, its planner's errors named `planners[i].x`; the shared
    /// fields' errors once.
    fn benchmark_errors(&self) -> Vec<FieldError> {
        let mut errs = self
            .budget
            .as_ref()
            .map(RunBudget::errors)
            .unwrap_or_default();
        let seed = self
            .seeds
            .as_ref()
            .and_then(|s| s.values().first().copied());
        let stops = self.stops();
        let mut labels = std::collections::HashMap::new();
        for (i, entry) in self.planners.iter().enumerate() {
            if let Some(first) = labels.insert(entry.name(), i) {
                errs.push(FieldError::new(
                    format!("planners[{i}].label"),
                    format!(
                        "{:?} is planners[{first}]'s label too; give each entry a label of its own",
                        entry.name()
                    ),
                ));
            }
            let run = self.benchmark_run(i, seed.unwrap_or(0));
            for e in crate::plan::validate_params(&run.plan_request()) {
                let Some(mut e) = stops.rename(e) else {
                    continue;
                };
                if let Some(rest) = e.field.strip_prefix("planner") {
                    e.field = format!("planners[{i}]{rest}");
                } else if errs.contains(&e) {
                    continue;
                }
                errs.push(e);
            }
        }
        errs
    }

    /// Run `entry` with `seed` of a benchmark, as the path job it equals: the
    /// request with the entry as its `planner`, the seed, and `budget` where the
    /// entry sets no limit of its own.
    pub fn benchmark_run(&self, entry: usize, seed: u64) -> JobRequest {
        let mut planner = self.planners[entry].planner.clone();
        planner.seed = Some(seed);
        if let Some(b) = &self.budget {
            planner.max_iterations = planner.max_iterations.or(b.max_iterations);
            planner.time_limit_ms = planner.time_limit_ms.or(b.time_limit_ms);
        }
        JobRequest {
            planner,
            task: Task::Path,
            planners: Vec::new(),
            seeds: None,
            budget: None,
            ..self.clone()
        }
    }

    /// How a tour ends, `None` for other tasks.
    pub fn tour_end(&self) -> Option<crate::plan::tour::End> {
        use crate::plan::tour::End;
        let end = match (self.return_to_start, &self.end) {
            (true, _) => End::Return,
            (false, Some(_)) => End::Fixed,
            (false, None) => End::Open,
        };
        (self.task == Task::Tour).then_some(end)
    }

    /// The task-specific fields, for the checks and the stops in `tasks`.
    pub fn task_fields(&self) -> TaskFields {
        TaskFields {
            task: self.task,
            start: self.start.clone(),
            goal: self.goal.clone(),
            via: self.via.clone(),
            goals: self.goals.clone(),
            return_to_start: self.return_to_start,
            end: self.end.clone(),
            sources: self.sources.clone(),
            targets: self.targets.clone(),
            max_cost: self.max_cost,
            isochrones: self.isochrones.clone(),
            paths: self.paths,
            simulate: self.simulate.is_some(),
            planners: self.planners.len(),
            seeds: self.seeds.is_some(),
            budget: self.budget.is_some(),
        }
    }

    /// Where the task's locations travel in the planner's request, and how its
    /// errors are named back.
    pub fn stops(&self) -> Stops {
        self.task_fields().stops()
    }

    /// The planner's view of the request: the task's locations as its stops
    /// ([`Stops`]; a tour's order is decided when the job runs).
    pub fn plan_request(&self) -> PlanRequest {
        let stops = self.stops();
        let mut planner = self.planner.clone();
        // Hybrid-A* checks the rover's body: the preset's unless the request says.
        if planner.algorithm == crate::plan::Algorithm::HybridAstar && planner.footprint.is_none() {
            planner.footprint = Some(super::cost::footprint(&self.cost));
        }
        PlanRequest {
            start: stops.start,
            goal: stops.goal,
            via: stops.via,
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
