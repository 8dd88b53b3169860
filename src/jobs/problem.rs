//! Problem details (RFC 9457): the one error shape of the service, also stored as a
//! failed job's `error`. `api` turns it into an `application/problem+json` response.

use crate::field::FieldError;
use crate::plan::error::NoPathReport;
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
        Self {
            errors: vec![error.clone()],
            ..Self::new(
                "malformed-request",
                "The request body is malformed",
                400,
                error.to_string(),
            )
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

    /// The last segment of `type`, e.g. `no-path`.
    pub fn kind(&self) -> &str {
        self.type_.rsplit('/').next().unwrap_or(&self.type_)
    }
}
