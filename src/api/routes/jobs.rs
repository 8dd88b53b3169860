//! `/v1/jobs`: submit, read and cancel planning jobs.

use super::{blocking, read_body, require_json};
use crate::api::AppState;
use crate::api::error::{ApiError, ApiResult};
use crate::jobs::{DecodeError, JobRequest, JobView, Problem};
use axum::Json;
use axum::body::Body;
use axum::extract::{Path, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use uuid::Uuid;

/// Decodes a job body: 415 for a non-JSON type, 400 for broken JSON, 422 for bad fields.
pub fn decode(headers: &HeaderMap, body: &[u8]) -> ApiResult<JobRequest> {
    require_json(headers)?;
    JobRequest::from_json(body).map_err(|e| {
        ApiError(match e {
            DecodeError::Syntax(f) => Problem::malformed(f),
            DecodeError::Invalid(errs) => Problem::invalid(errs),
        })
    })
}

fn parse_id(id: &str) -> ApiResult<Uuid> {
    Uuid::parse_str(id).map_err(|_| ApiError(Problem::not_found("job", id)))
}

/// Queue a planning job.
///
/// The request is validated against its terrain before it is accepted: a start or
/// goal off the grid or on a cell that breaks a limit is a 422 naming the limit.
#[utoipa::path(post, path = "/v1/jobs", tag = "jobs",
    request_body(content = JobRequest, content_type = "application/json"),
    responses(
        (status = 202, description = "Accepted; poll the `Location`", body = JobView,
            headers(("Location" = String, description = "/v1/jobs/{id}"))),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "Unknown terrain id", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid request", body = Problem, content_type = "application/problem+json"),
        (status = 429, description = "Queue full; see `Retry-After`", body = Problem, content_type = "application/problem+json",
            headers(("Retry-After" = u64, description = "seconds")))))]
pub async fn create_job(
    State(state): State<AppState>,
    headers: HeaderMap,
    body: Body,
) -> ApiResult<Response> {
    let body = read_body(&state, body).await?;
    let req = decode(&headers, &body)?;
    let svc = state.service.clone();
    let view = blocking(move || svc.submit(&req)).await?;
    let location = format!("/v1/jobs/{}", view.id);
    let mut res = (StatusCode::ACCEPTED, Json(view)).into_response();
    res.headers_mut().insert(
        header::LOCATION,
        HeaderValue::from_str(&location).expect("a uuid path is a valid header"),
    );
    Ok(res)
}

/// Read a job: its status, progress and, once finished, its result or error.
#[utoipa::path(get, path = "/v1/jobs/{id}", tag = "jobs",
    params(("id" = String, Path, description = "Job id")),
    responses(
        (status = 200, body = JobView, headers(("Retry-After" = u64, description = "while not finished"))),
        (status = 404, body = Problem, content_type = "application/problem+json")))]
pub async fn get_job(State(state): State<AppState>, Path(id): Path<String>) -> ApiResult<Response> {
    let uuid = parse_id(&id)?;
    let view = state
        .service
        .get(&uuid)
        .ok_or_else(|| ApiError(Problem::not_found("job", &id)))?;
    let pending = !view.status.is_final();
    let mut res = Json(view).into_response();
    if pending {
        res.headers_mut()
            .insert(header::RETRY_AFTER, HeaderValue::from(1));
    }
    Ok(res)
}

/// Cancel a queued or running job (a finished job is returned unchanged).
#[utoipa::path(delete, path = "/v1/jobs/{id}", tag = "jobs",
    params(("id" = String, Path, description = "Job id")),
    responses(
        (status = 200, body = JobView),
        (status = 404, body = Problem, content_type = "application/problem+json")))]
pub async fn cancel_job(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> ApiResult<Json<JobView>> {
    let uuid = parse_id(&id)?;
    state
        .service
        .cancel(&uuid)
        .map(Json)
        .ok_or_else(|| ApiError(Problem::not_found("job", &id)))
}
