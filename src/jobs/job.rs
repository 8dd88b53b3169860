//! A job's states and the view of it that clients read.

use super::problem::Problem;
use crate::plan::PlanOutput;
use crate::rover::SimulationResult;
use serde::{Deserialize, Serialize};
use serde_json::value::RawValue;
use utoipa::ToSchema;

/// Lifecycle: `queued` -> `running` -> `succeeded` | `failed` | `cancelled`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum JobStatus {
    Queued,
    Running,
    Succeeded,
    Failed,
    Cancelled,
}

impl JobStatus {
    pub fn is_final(self) -> bool {
        matches!(
            self,
            JobStatus::Succeeded | JobStatus::Failed | JobStatus::Cancelled
        )
    }
}

/// Progress of a running search.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct JobProgress {
    /// Nodes expanded so far.
    pub expanded: u64,
}

/// A finished job's result: the plan, and the rover simulation when it was asked for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct JobResult {
    #[serde(flatten)]
    pub plan: PlanOutput,
    /// Present when the request set `simulate`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub simulation: Option<SimulationResult>,
    /// The terrain's CRS (present when it has one), kept with the result so the
    /// GeoJSON, GPX and KML forms place the path even after the terrain is gone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub crs: Option<crate::terrain::crs::Crs>,
    /// A `tour`'s order (its path visits the goals in it; `legs` has each leg).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tour: Option<TourOut>,
}

/// The visiting order a `tour` found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct TourOut {
    /// Indices into the request's `goals` (from 0), in visiting order.
    pub order: Vec<usize>,
    /// Total cost under the job's model (the sum of the legs' exact costs).
    pub total_cost: f64,
    /// Whether the order is proven optimal (Held-Karp, up to 12 goals).
    pub exact: bool,
    /// A lower bound on the optimal total (`total_cost` itself when exact), so the
    /// gap of a heuristic order is known.
    pub lower_bound: f64,
    /// `open` (at the last goal), `return` (back at start) or `fixed` (at `end`).
    pub ending: String,
    /// The legs in visiting order (as the path result's `legs`).
    pub legs: Vec<crate::plan::output::Leg>,
}

/// What a finished job produced, by its `task`: a path (`path`, `tour`), a
/// cost-distance raster's summary (`reachability`), a cost matrix (`matrix`) or
/// a record per run and a summary per planner (`benchmark`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(untagged)]
pub enum JobOutput {
    Reachability(super::cost_distance::ReachabilityResult),
    Matrix(super::cost_distance::MatrixResult),
    Benchmark(super::benchmark::BenchmarkResult),
    Path(Box<JobResult>),
}

impl JobOutput {
    /// A path or tour job's result (`None` for the other tasks).
    pub fn into_path(self) -> Option<JobResult> {
        match self {
            JobOutput::Path(p) => Some(*p),
            _ => None,
        }
    }

    /// Nodes the job's searches expanded.
    pub fn expanded(&self) -> u64 {
        match self {
            JobOutput::Reachability(r) => r.stats.expanded,
            JobOutput::Matrix(m) => m.stats.expanded,
            JobOutput::Benchmark(b) => b.expanded(),
            JobOutput::Path(p) => p.plan.stats.expanded,
        }
    }
}

/// A job as `GET /v1/jobs/{id}` shows it.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct JobView {
    /// Job id (a UUID).
    pub id: String,
    /// Where the job is in its lifecycle.
    pub status: JobStatus,
    /// `low`, `normal` or `high`.
    pub priority: Priority,
    /// The algorithm the job runs.
    pub algorithm: String,
    /// When the job was accepted (RFC 3339, UTC, milliseconds).
    pub created_at: String,
    /// When a worker started the job (RFC 3339); absent while it is queued.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub started_at: Option<String>,
    /// When the job reached a final status (RFC 3339); absent until then.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub finished_at: Option<String>,
    /// Progress of the search: nodes expanded so far; once finished, the result's
    /// total (0 when there is no result).
    pub progress: JobProgress,
    /// The terrain the job runs on.
    pub terrain_id: String,
    /// The replica (`--node-name`) that runs or ran the job; absent while it is
    /// queued.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub node: Option<String>,
    /// When the job must be finished (RFC 3339), if it has a deadline.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub deadline_at: Option<String>,
    /// Present when `status` is `succeeded` (stored as written, returned verbatim).
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<JobOutput>)]
    pub result: Option<Box<RawValue>>,
    /// Present when `status` is `failed` or `cancelled`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<Problem>,
    /// `true` once a `DELETE` asked a running job to stop, until it has (it then
    /// reads `cancelled`, or `succeeded` when it finished first); absent otherwise.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub cancel_requested: bool,
}

/// Queue priority: higher runs first; owners take turns within a priority.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum Priority {
    Low,
    #[default]
    Normal,
    High,
}

impl Priority {
    pub fn level(self) -> usize {
        match self {
            Priority::Low => 0,
            Priority::Normal => 1,
            Priority::High => 2,
        }
    }
    pub fn from_level(l: i64) -> Self {
        match l {
            0 => Priority::Low,
            2 => Priority::High,
            _ => Priority::Normal,
        }
    }
}

impl JobStatus {
    pub fn as_str(self) -> &'static str {
        match self {
            JobStatus::Queued => "queued",
            JobStatus::Running => "running",
            JobStatus::Succeeded => "succeeded",
            JobStatus::Failed => "failed",
            JobStatus::Cancelled => "cancelled",
        }
    }
    pub fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "queued" => JobStatus::Queued,
            "running" => JobStatus::Running,
            "succeeded" => JobStatus::Succeeded,
            "failed" => JobStatus::Failed,
            "cancelled" => JobStatus::Cancelled,
            _ => return None,
        })
    }
}

/// One page of `GET /v1/jobs`.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct JobPage {
    /// Jobs oldest first, without their results (read each job for those).
    pub jobs: Vec<JobView>,
    /// Pass as `page_token` for the next page; absent on the last page.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub next_page_token: Option<String>,
}
