//! Problem details (RFC 9457): the one error shape of the service, also stored as a
//! failed job's `error`. `api` turns it into an `application/problem+json` response.

use super::store::terrain_rows::TerrainStoreError;
use crate::field::FieldError;
use crate::plan::error::{NoPathReport, PlanError};
use crate::plan::search::StopReason;
use crate::terrain::TerrainError;
use crate::terrain::io::{ImportError, ImportErrorKind};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// An RFC 9457 problem. `type` is a relative URI whose last segment names the kind
/// (`/problems/no-path`, `/problems/invalid-request`, ...).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Problem {
    /// Relative URI naming the kind of problem, e.g. `/problems/no-path`.
    #[serde(rename = "type")]
    pub type_: String,
    /// Short, human-readable summary of the kind of problem.
    pub title: String,
    /// HTTP status this problem maps to.
    pub status: u16,
    /// Human-readable explanation of this occurrence.
    pub detail: String,
    /// Every invalid field, when the problem is about the request's content.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub errors: Vec<FieldError>,
    /// Seconds after which a retry may succeed (429, 503).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub retry_after_s: Option<u32>,
    /// For `no-path`: what the search saw at the edge of the reachable region.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub no_path: Option<Box<NoPathReport>>,
}

impl Problem {
    pub fn new(kind: &str, title: &str, status: u16, detail: impl Into<String>) -> Self {
        Self {
            type_: format!("/problems/{kind}"),
            title: title.into(),
            status,
            detail: detail.into(),
            errors: Vec::new(),
            retry_after_s: None,
            no_path: None,
        }
    }

    /// The request's content is wrong: 422 naming every bad field.
    pub fn invalid(errors: Vec<FieldError>) -> Self {
        let detail = errors
            .iter()
            .map(ToString::to_string)
            .collect::<Vec<_>>()
            .join("; ");
        Self {
            errors,
            ..Self::new("invalid-request", "The request is invalid", 422, detail)
        }
    }

    /// The body is not well-formed JSON: 400.
    pub fn malformed(error: FieldError) -> Self {
        Self::about_field(
            "malformed-request",
            "The request body is malformed",
            400,
            error,
        )
    }

    /// A problem with one field, whose message is the detail.
    fn about_field(kind: &str, title: &str, status: u16, error: FieldError) -> Self {
        Self {
            errors: vec![error.clone()],
            ..Self::new(kind, title, status, error.to_string())
        }
    }

    pub fn not_found(what: &str, id: &str) -> Self {
        Self::new(
            "not-found",
            "Not found",
            404,
            format!("no {what} with id {id}"),
        )
    }

    pub fn queue_full(capacity: usize, retry_after_s: u32) -> Self {
        Self {
            retry_after_s: Some(retry_after_s),
            ..Self::new(
                "queue-full",
                "The job queue is full",
                429,
                format!(
                    "{capacity} jobs are already queued (queue_capacity); retry after {retry_after_s} s"
                ),
            )
        }
    }

    pub fn internal(detail: impl Into<String>) -> Self {
        Self::new("internal", "Internal error", 500, detail)
    }

    /// A job stopped by its owner: 409, and what makes a job read `cancelled`.
    pub fn cancelled(detail: &str) -> Self {
        Self::new("cancelled", "The job was cancelled", 409, detail)
    }

    /// A job whose `deadline_ms` (or time limit) passed before it finished: 422.
    pub fn deadline_exceeded(detail: String) -> Self {
        Self::new(
            "deadline-exceeded",
            "The job's deadline passed",
            422,
            detail,
        )
    }

    /// The last segment of `type`, e.g. `no-path`.
    pub fn kind(&self) -> &str {
        self.type_.rsplit('/').next().unwrap_or(&self.type_)
    }
}

/// A planning failure: the request's fields, no path (with what the search saw),
/// or a stop by cancellation, deadline or expansion cap.
impl From<PlanError> for Problem {
    fn from(e: PlanError) -> Self {
        match e {
            PlanError::Invalid(errs) => Self::invalid(errs),
            PlanError::NoPath { detail, report, .. } => Self {
                no_path: report,
                ..Self::new("no-path", "No path exists", 422, detail)
            },
            PlanError::BudgetExhausted { detail, .. } => Self::new(
                "budget-exhausted",
                "The planner's budget ran out before it found a path",
                422,
                detail,
            ),
            PlanError::Stopped { reason, expanded } => match reason {
                StopReason::Cancelled => {
                    Self::cancelled(&format!("cancelled after {expanded} expansions"))
                }
                StopReason::Deadline => Self::deadline_exceeded(format!(
                    "stopped at the time limit after {expanded} expansions (planner.time_limit_ms, deadline_ms or the server cap)"
                )),
                StopReason::ExpansionLimit => Self::new(
                    "iteration-limit",
                    "The expansion limit was reached",
                    422,
                    format!("stopped after {expanded} expansions (planner.max_iterations)"),
                ),
            },
        }
    }
}

/// An import failure: 400 damaged, 415 a variant not read, 422 unusable values,
/// 413 over the cell limit; each names the field.
impl From<ImportError> for Problem {
    fn from(e: ImportError) -> Self {
        let ImportError { kind, error } = e;
        match kind {
            ImportErrorKind::Malformed => Self::malformed(error),
            ImportErrorKind::Invalid => Self::invalid(vec![error]),
            ImportErrorKind::Unsupported => Self::about_field(
                "unsupported-terrain-format",
                "The terrain file uses a variant this service does not read",
                415,
                error,
            ),
            ImportErrorKind::TooLarge => Self::about_field(
                "payload-too-large",
                "The terrain is larger than the configured limits",
                413,
                error,
            ),
        }
    }
}

/// A request's terrain description: a bad field under `terrain`, or a stored id
/// that is not there.
impl From<TerrainError> for Problem {
    fn from(e: TerrainError) -> Self {
        match e {
            TerrainError::Invalid(f) => Self::invalid(vec![f.within("terrain")]),
            TerrainError::Stored(id) => Self::not_found("terrain", &id),
        }
    }
}

/// A terrain storage failure: logged in full, reported without server paths or
/// database errors; a terrain over what the store can hold is a 413.
impl From<TerrainStoreError> for Problem {
    fn from(e: TerrainStoreError) -> Self {
        match e {
            TerrainStoreError::TooLarge { bytes, limit } => Self::about_field(
                "payload-too-large",
                "The terrain is larger than the configured limits",
                413,
                FieldError::new(
                    "body",
                    format!(
                        "the terrain's heights take {bytes} bytes (8 a cell), over the {limit} one terrain may take in the database"
                    ),
                ),
            ),
            TerrainStoreError::NotOwner { id, .. } => Self::not_found("terrain", &id),
            e => {
                tracing::error!(error = %e, "terrain storage failed");
                terrain_storage_failed()
            }
        }
    }
}

/// What a client hears of any terrain storage failure.
fn terrain_storage_failed() -> Problem {
    Problem::internal("terrain storage failed (the server log has the details)")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn terrain_store_errors_answer_without_their_details() {
        let big = Problem::from(TerrainStoreError::TooLarge {
            bytes: 2 << 30,
            limit: 1 << 30,
        });
        assert_eq!(big.status, 413);
        assert_eq!(big.errors[0].field, "body");
        assert!(big.detail.contains("2147483648 bytes"), "{}", big.detail);
        let gone = Problem::from(TerrainStoreError::NotOwner {
            id: "t-1".into(),
            owner: "alice".into(),
        });
        assert_eq!(gone.status, 404);
        let damaged = Problem::from(TerrainStoreError::Damaged {
            id: "t-1".into(),
            place: "/srv/secret/t-1.json".into(),
            why: "short".into(),
        });
        assert_eq!(damaged.status, 500);
        assert!(!damaged.detail.contains("/srv"), "{}", damaged.detail);
    }
}
