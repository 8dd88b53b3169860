//! What a job computes (`task`), the fields each task takes, checked without a
//! terrain, and how its locations travel through the planner's request: as its
//! `start`, `via` and `goal`, which every check and resolution already handles, so
//! a blocked source is refused exactly as a blocked start is, and named as sent.

use crate::field::FieldError;
use crate::plan::Location;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// What a job computes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum Task {
    /// One path from `start` through `via` to `goal` (the default).
    #[default]
    Path,
    /// The exact cost-to-come of every cell from `start` (or from the nearest of
    /// `sources`), up to `max_cost`, with `isochrones` at the given thresholds;
    /// the path to any cell is then `GET /v1/jobs/{id}/path`.
    Reachability,
    /// The optimal path's cost, length, energy and time from every one of
    /// `sources` to every one of `targets`.
    Matrix,
    /// The cheapest order to visit `goals` from `start` (exact up to 12 goals,
    /// 2-opt/Or-opt with a lower bound beyond), then back to `start` with
    /// `return_to_start`, or on to `end` when it is given.
    Tour,
    /// Each of `planners` from `start` to `goal` once per seed of `seeds`, every
    /// run as the path job with that entry as its `planner` and that seed; the
    /// result has a record per run and a summary per entry (docs/benchmarks.md).
    Benchmark,
}

impl Task {
    pub fn as_str(self) -> &'static str {
        match self {
            Task::Path => "path",
            Task::Reachability => "reachability",
            Task::Matrix => "matrix",
            Task::Tour => "tour",
            Task::Benchmark => "benchmark",
        }
    }
}

/// Most goals a tour takes.
pub const MAX_TOUR_GOALS: usize = 64;
/// Most sources (reachability, matrix) and most targets (matrix) a job takes.
pub const MAX_SOURCES: usize = 64;
/// Most isochrone thresholds a reachability job takes.
pub const MAX_ISOCHRONES: usize = 32;

/// The task-specific part of a job request, as decoded.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TaskFields {
    pub task: Task,
    pub start: Option<Location>,
    pub goal: Option<Location>,
    pub via: Vec<Location>,
    pub goals: Vec<Location>,
    pub return_to_start: bool,
    pub end: Option<Location>,
    pub sources: Vec<Location>,
    pub targets: Vec<Location>,
    pub max_cost: Option<f64>,
    pub isochrones: Vec<f64>,
    pub paths: bool,
    pub simulate: bool,
    /// Entries in `planners`.
    pub planners: usize,
    /// Whether `seeds` and `budget` were given.
    pub seeds: bool,
    pub budget: bool,
}

/// Where a task's locations go in the planner's request, and back.
#[derive(Debug, Clone, PartialEq)]
pub struct Stops {
    pub start: Option<Location>,
    pub via: Vec<Location>,
    pub goal: Option<Location>,
    /// The request's name for each of `via`, and for `start` and `goal` (`None`:
    /// a copy of another stop, whose errors are already reported under it).
    via_names: Vec<String>,
    start_name: Option<String>,
    goal_name: Option<String>,
}

impl TaskFields {
    /// The fields given that this task does not read, each named with why.
    pub fn errors(&self) -> Vec<FieldError> {
        let t = self.task;
        const PATH: &[Task] = &[Task::Path, Task::Benchmark];
        let given: [(&str, bool, &[Task]); 14] = [
            ("goal", self.goal.is_some(), PATH),
            ("via", !self.via.is_empty(), PATH),
            ("goals", !self.goals.is_empty(), &[Task::Tour]),
            ("return_to_start", self.return_to_start, &[Task::Tour]),
            ("end", self.end.is_some(), &[Task::Tour]),
            (
                "sources",
                !self.sources.is_empty(),
                &[Task::Reachability, Task::Matrix],
            ),
            ("targets", !self.targets.is_empty(), &[Task::Matrix]),
            ("max_cost", self.max_cost.is_some(), &[Task::Reachability]),
            (
                "isochrones",
                !self.isochrones.is_empty(),
                &[Task::Reachability],
            ),
            ("paths", self.paths, &[Task::Matrix]),
            (
                "simulate",
                self.simulate,
                &[Task::Path, Task::Tour, Task::Benchmark],
            ),
            ("planners", self.planners > 0, &[Task::Benchmark]),
            ("seeds", self.seeds, &[Task::Benchmark]),
            ("budget", self.budget, &[Task::Benchmark]),
        ];
        let mut errs: Vec<FieldError> = given
            .iter()
            .filter(|(_, present, tasks)| *present && !tasks.contains(&t))
            .map(|(field, _, tasks)| {
                let takers: Vec<String> =
                    tasks.iter().map(|k| format!("`{}`", k.as_str())).collect();
                FieldError::new(
                    *field,
                    format!(
                        "a `task: {}` job does not take `{field}` (a {} job does)",
                        t.as_str(),
                        takers.join(" or ")
                    ),
                )
            })
            .collect();
        let count = |field: &str, n: usize, max: usize, errs: &mut Vec<FieldError>| {
            if !(1..=max).contains(&n) {
                errs.push(FieldError::new(
                    field,
                    format!("takes 1 to {max} locations (got {n})"),
                ));
            }
        };
        match t {
            Task::Path => {}
            Task::Benchmark => {
                if self.planners == 0 {
                    errs.push(FieldError::new(
                        "planners",
                        "a benchmark needs at least one entry of planner settings",
                    ));
                }
                if !self.seeds {
                    errs.push(FieldError::new(
                        "seeds",
                        "a benchmark needs its seeds: a list, or a count n for 0..n",
                    ));
                }
            }
            Task::Tour => {
                count("goals", self.goals.len(), MAX_TOUR_GOALS, &mut errs);
                if self.return_to_start && self.end.is_some() {
                    errs.push(FieldError::new(
                        "end",
                        "a tour with return_to_start ends at start; leave end out",
                    ));
                }
            }
            Task::Reachability => {
                if self.start.is_some() && !self.sources.is_empty() {
                    errs.push(FieldError::new(
                        "sources",
                        "give one source as start, or several as sources, not both",
                    ));
                }
                if self.sources.len() > MAX_SOURCES {
                    count("sources", self.sources.len(), MAX_SOURCES, &mut errs);
                }
                if let Some(m) = self.max_cost
                    && !(m.is_finite() && m > 0.0)
                {
                    errs.push(FieldError::new(
                        "max_cost",
                        format!("must be a positive number in the cost model's units (got {m})"),
                    ));
                }
                if self.isochrones.len() > MAX_ISOCHRONES {
                    errs.push(FieldError::new(
                        "isochrones",
                        format!(
                            "takes at most {MAX_ISOCHRONES} thresholds (got {})",
                            self.isochrones.len()
                        ),
                    ));
                }
                for (i, &v) in self.isochrones.iter().enumerate() {
                    if !(v.is_finite() && v > 0.0) {
                        errs.push(FieldError::new(
                            format!("isochrones[{i}]"),
                            format!("must be a positive cost (got {v})"),
                        ));
                    }
                }
            }
            Task::Matrix => {
                if self.start.is_some() {
                    errs.push(FieldError::new(
                        "start",
                        "a matrix runs from its sources; give the start among them",
                    ));
                }
                count("sources", self.sources.len(), MAX_SOURCES, &mut errs);
                count("targets", self.targets.len(), MAX_SOURCES, &mut errs);
            }
        }
        errs
    }

    /// The planner's stops for this task; a tour's order is decided when it runs.
    pub fn stops(&self) -> Stops {
        let origin = || Some(Location::cell(0, 0));
        let named = |prefix: &str, n: usize, from: usize| -> Vec<String> {
            (from..from + n).map(|i| format!("{prefix}[{i}]")).collect()
        };
        match self.task {
            Task::Path | Task::Benchmark => Stops {
                start: self.start.clone(),
                via: self.via.clone(),
                goal: self.goal.clone(),
                via_names: named("via", self.via.len(), 0),
                start_name: Some("start".into()),
                goal_name: Some("goal".into()),
            },
            Task::Tour => {
                let start = self.start.clone().or_else(origin);
                let (goal, goal_name) = match (&self.end, self.return_to_start) {
                    (Some(e), false) => (Some(e.clone()), Some("end".into())),
                    _ => (start.clone(), None),
                };
                Stops {
                    start: self.start.clone(),
                    via: self.goals.clone(),
                    goal,
                    via_names: named("goals", self.goals.len(), 0),
                    start_name: Some("start".into()),
                    goal_name,
                }
            }
            Task::Reachability => {
                let (start, rest, start_name) = match self.sources.split_first() {
                    Some((s, rest)) => (Some(s.clone()), rest.to_vec(), "sources[0]"),
                    None => (self.start.clone().or_else(origin), Vec::new(), "start"),
                };
                Stops {
                    goal: start.clone(),
                    start,
                    via_names: named("sources", rest.len(), 1),
                    via: rest,
                    start_name: Some(start_name.into()),
                    goal_name: None,
                }
            }
            Task::Matrix => {
                let start = self.sources.first().cloned().or_else(origin);
                let mut via: Vec<Location> = self.sources.iter().skip(1).cloned().collect();
                via.extend(self.targets.iter().cloned());
                let mut via_names = named("sources", self.sources.len().saturating_sub(1), 1);
                via_names.extend(named("targets", self.targets.len(), 0));
                Stops {
                    goal: start.clone(),
                    start,
                    via,
                    via_names,
                    start_name: Some("sources[0]".into()),
                    goal_name: None,
                }
            }
        }
    }
}

impl Stops {
    /// An error the planner named by its own `start`, `via[i]` or `goal`, named as
    /// the request sent it; `None` where it repeats one named already.
    pub fn rename(&self, mut e: FieldError) -> Option<FieldError> {
        let (head, rest) = split_head(&e.field);
        let to = match head {
            "start" => self.start_name.clone()?,
            "goal" => self.goal_name.clone()?,
            h if h.starts_with("via[") => {
                let i: usize = h[4..h.len() - 1].parse().ok()?;
                self.via_names.get(i)?.clone()
            }
            _ => return Some(e),
        };
        if to != head {
            e.message = e.message.replace(head, &to);
            e.field = format!("{to}{rest}");
        }
        Some(e)
    }
}

/// `via[2].row` -> (`via[2]`, `.row`).
fn split_head(field: &str) -> (&str, &str) {
    let end = field
        .find(']')
        .map(|i| i + 1)
        .or_else(|| field.find('.'))
        .unwrap_or(field.len());
    field.split_at(end)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matrix_stops_name_sources_and_targets_as_sent() {
        let f = TaskFields {
            task: Task::Matrix,
            sources: vec![Location::cell(0, 0), Location::cell(1, 1)],
            targets: vec![Location::cell(2, 2)],
            ..TaskFields::default()
        };
        let s = f.stops();
        assert_eq!(s.via.len(), 2);
        let e = s.rename(FieldError::new("via[1].row", "via[1] is off the grid"));
        let e = e.unwrap();
        assert_eq!(e.field, "targets[0].row");
        assert_eq!(e.message, "targets[0] is off the grid");
        assert_eq!(
            s.rename(FieldError::new("via[0]", "x")).unwrap().field,
            "sources[1]"
        );
        assert_eq!(
            s.rename(FieldError::new("start", "x")).unwrap().field,
            "sources[0]"
        );
        assert!(s.rename(FieldError::new("goal", "x")).is_none());
        assert_eq!(
            s.rename(FieldError::new("planner.x", "x")).unwrap().field,
            "planner.x"
        );
    }

    #[test]
    fn fields_a_task_does_not_read_are_named() {
        let f = TaskFields {
            task: Task::Reachability,
            goal: Some(Location::cell(1, 1)),
            targets: vec![Location::cell(1, 1)],
            isochrones: vec![1.0, -2.0],
            ..TaskFields::default()
        };
        let fields: Vec<String> = f.errors().into_iter().map(|e| e.field).collect();
        assert_eq!(fields, ["goal", "targets", "isochrones[1]"]);
    }
}
