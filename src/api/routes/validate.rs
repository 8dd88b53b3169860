//! `/v1/validate`: check a client's path against a terrain, limits, zones and layers.

use super::{blocking, json_body};
use crate::api::auth::Owner;
use crate::api::error::ApiResult;
use crate::api::state::AppState;
use crate::jobs::Problem;
use crate::jobs::validate::ValidateRequest;
use crate::plan::check::CheckReport;
use axum::Json;
use axum::body::Body;
use axum::extract::{Extension, State};
use axum::http::HeaderMap;

/// Check a path (any frame a job takes) against a terrain, the job limits, keep-outs,
/// clearance and layers. Answers at once with `valid` and every violation: its
/// `code`, where it starts (`s_m`, `x`, `y`), its worst `value` and the `limit`.
#[utoipa::path(post, path = "/v1/validate", tag = "simulate",
    request_body(content = ValidateRequest, content_type = "application/json"),
    responses(
        (status = 200, body = CheckReport),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "Unknown terrain id", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "Missing or wrong API key", body = Problem, content_type = "application/problem+json"),
        (status = 408, description = "Body too slow", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body too large", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid request", body = Problem, content_type = "application/problem+json")),
    security(("bearer" = [])))]
pub async fn validate_path(
    State(state): State<AppState>,
    Extension(owner): Extension<Owner>,
    headers: HeaderMap,
    body: Body,
) -> ApiResult<Json<CheckReport>> {
    let req = json_body(&state, &headers, body, ValidateRequest::from_json).await?;
    let svc = state.service.clone();
    blocking(move || svc.validate_path(&owner.0, &req))
        .await
        .map(Json)
}
