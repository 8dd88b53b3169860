//! A job's states and the view of it that clients read.

use super::problem::Problem;
use crate::plan::PlanOutput;
use crate::rover::SimulationResult;
use serde::{Deserialize, Serialize};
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
}

/// A job as `GET /v1/jobs/{id}` shows it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct JobView {
    pub id: String,
    pub status: JobStatus,
    /// RFC 3339 timestamps.
    pub created_at: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub started_at: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub finished_at: Option<String>,
    pub progress: JobProgress,
    /// The terrain the job runs on.
    pub terrain_id: String,
    /// Present when `status` is `succeeded`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub result: Option<JobResult>,
    /// Present when `status` is `failed` or `cancelled`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<Problem>,
}
