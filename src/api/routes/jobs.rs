//! `/v1/jobs` and `/v1/plan`: submit, read, list, stream and cancel planning jobs.

use super::{Params, blocking, read_body, require_json};
use crate::api::auth::Owner;
use crate::api::error::{ApiError, ApiResult};
use crate::api::state::AppState;
use crate::jobs::job::JobPage;
use crate::jobs::{DecodeError, JobRequest, JobStatus, JobView, Problem, Submitted};
use axum::Json;
use axum::body::Body;
use axum::extract::{Extension, Path, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use futures_util::stream::Stream;
use serde::Deserialize;
use std::convert::Infallible;
use std::time::Duration;
use utoipa::{IntoParams, ToSchema};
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

fn idempotency_key(headers: &HeaderMap) -> ApiResult<Option<String>> {
    match headers.get("idempotency-key") {
        None => Ok(None),
        Some(v) => match v.to_str() {
            Ok(s) if !s.is_empty() && s.len() <= 255 => Ok(Some(s.to_string())),
            _ => Err(ApiError(Problem::invalid(vec![
                crate::field::FieldError::new(
                    "Idempotency-Key",
                    "must be 1 to 255 visible ASCII characters",
                ),
            ]))),
        },
    }
}

/// The job's own URL: `Location` on a 202 (where to poll), `Content-Location` on
/// `POST /v1/plan`'s 200 (the body is that resource; a `Location` there reads as
/// a redirect to HTTP clients such as oha).
pub(super) fn with_location(status: StatusCode, view: JobView, replayed: bool) -> Response {
    let location = format!("/v1/jobs/{}", view.id);
    let pending = !view.status.is_final();
    let mut res = (status, Json(view)).into_response();
    let h = res.headers_mut();
    let name = if status == StatusCode::OK {
        header::CONTENT_LOCATION
    } else {
        header::LOCATION
    };
    h.insert(
        name,
        HeaderValue::from_str(&location).expect("a uuid path is a valid header"),
    );
    if pending {
        h.insert(header::RETRY_AFTER, HeaderValue::from(1));
    }
    if replayed {
        h.insert("idempotent-replayed", HeaderValue::from_static("true"));
    }
    res
}

async fn submit(
    state: &AppState,
    owner: &Owner,
    headers: &HeaderMap,
    body: Body,
) -> ApiResult<Submitted> {
    let body = read_body(state, body).await?;
    submit_bytes(state, owner, headers, body).await
}

/// [`submit`] of a body already read (`POST /v1/benchmarks` rewrites it first).
pub(super) async fn submit_bytes(
    state: &AppState,
    owner: &Owner,
    headers: &HeaderMap,
    body: axum::body::Bytes,
) -> ApiResult<Submitted> {
    let req = decode(headers, &body)?;
    let key = idempotency_key(headers)?;
    let svc = state.service.clone();
    let owner = owner.0.clone();
    // A small request on a terrain already in memory costs validation and one
    // SQLite insert (tens of microseconds): cheaper here than the hop to a blocking
    // thread and back. Anything that may build, load or hash much goes to that thread.
    if body.len() <= INLINE_SUBMIT_MAX_BODY
        && let Some(terrain) = svc.terrain_in_memory(&req.terrain)
    {
        return svc
            .submit_on(&owner, &req, &body, key.as_deref(), Some(terrain))
            .map_err(ApiError);
    }
    blocking(move || svc.submit(&owner, &req, &body, key.as_deref())).await
}

/// Largest body submitted on the async thread (see `submit`).
const INLINE_SUBMIT_MAX_BODY: usize = 16 << 10;

/// Queue a planning job.
///
/// The request is validated against its terrain and committed to the durable store
/// before the 202 is sent. A start or goal off the grid or on a cell that breaks a
/// limit is a 422 naming the limit. With an `Idempotency-Key`, repeating the same
/// body returns the first job (header `Idempotent-Replayed: true`).
#[utoipa::path(post, path = "/v1/jobs", tag = "jobs",
    request_body(content = JobRequest, content_type = "application/json"),
    params(("Idempotency-Key" = Option<String>, Header, description = "Makes retries safe: the same key and body give the same job")),
    responses(
        (status = 202, description = "Accepted; poll the `Location`", body = JobView,
            headers(("Location" = String, description = "/v1/jobs/{id}"))),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "Missing or wrong API key", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "Unknown terrain id", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "Same Idempotency-Key still in progress", body = Problem, content_type = "application/problem+json"),
        (status = 408, description = "Body too slow", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body too large", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid request", body = Problem, content_type = "application/problem+json"),
        (status = 429, description = "Queue full; see `Retry-After`", body = Problem, content_type = "application/problem+json",
            headers(("Retry-After" = u64, description = "seconds"))),
        (status = 503, description = "Draining", body = Problem, content_type = "application/problem+json")),
    security(("bearer" = [])))]
pub async fn create_job(
    State(state): State<AppState>,
    Extension(owner): Extension<Owner>,
    headers: HeaderMap,
    body: Body,
) -> ApiResult<Response> {
    let s = submit(&state, &owner, &headers, body).await?;
    Ok(with_location(StatusCode::ACCEPTED, s.view, s.replayed))
}

#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct PlanQuery {
    /// How long to wait for the result, ms (default 10000, at most 60000); after it
    /// the answer is a 202 to poll, as from `POST /v1/jobs`.
    pub wait_ms: Option<u64>,
}

/// Plan synchronously: the finished job (200), or a 202 after `wait_ms`.
#[utoipa::path(post, path = "/v1/plan", tag = "jobs",
    request_body(content = JobRequest, content_type = "application/json"),
    params(PlanQuery, ("Idempotency-Key" = Option<String>, Header, description = "As for POST /v1/jobs")),
    responses(
        (status = 200, description = "Finished (succeeded, failed or cancelled)", body = JobView,
            headers(("Content-Location" = String, description = "/v1/jobs/{id}"))),
        (status = 202, description = "Still running after wait_ms; poll the `Location`", body = JobView,
            headers(("Location" = String, description = "/v1/jobs/{id}"))),
        (status = 400, body = Problem, content_type = "application/problem+json"),
        (status = 401, body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "Unknown terrain id", body = Problem, content_type = "application/problem+json"),
        (status = 408, description = "Body too slow", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "Same Idempotency-Key still in progress", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body too large", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, body = Problem, content_type = "application/problem+json"),
        (status = 429, body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Draining", body = Problem, content_type = "application/problem+json")),
    security(("bearer" = [])))]
pub async fn plan_sync(
    State(state): State<AppState>,
    Extension(owner): Extension<Owner>,
    Params(q): Params<PlanQuery>,
    headers: HeaderMap,
    body: Body,
) -> ApiResult<Response> {
    let wait = Duration::from_millis(q.wait_ms.unwrap_or(10_000).min(60_000));
    let s = submit(&state, &owner, &headers, body).await?;
    let id = parse_id(&s.view.id)?;
    let view = state
        .service
        .wait(&owner.0, &id, wait)
        .await
        .unwrap_or(s.view);
    let status = if view.status.is_final() {
        StatusCode::OK
    } else {
        StatusCode::ACCEPTED
    };
    Ok(with_location(status, view, s.replayed))
}

/// Read a job: its status, progress and, once finished, its result or error.
#[utoipa::path(get, path = "/v1/jobs/{id}", tag = "jobs",
    params(("id" = String, Path, description = "Job id")),
    responses(
        (status = 200, body = JobView, headers(("Retry-After" = u64, description = "while not finished"))),
        (status = 401, body = Problem, content_type = "application/problem+json"),
        (status = 404, body = Problem, content_type = "application/problem+json")),
    security(("bearer" = [])))]
pub async fn get_job(
    State(state): State<AppState>,
    Extension(owner): Extension<Owner>,
    Path(id): Path<String>,
) -> ApiResult<Response> {
    let uuid = parse_id(&id)?;
    let view = state
        .service
        .get(&owner.0, &uuid)
        .ok_or_else(|| ApiError(Problem::not_found("job", &id)))?;
    let pending = !view.status.is_final();
    let mut res = Json(view).into_response();
    if pending {
        res.headers_mut()
            .insert(header::RETRY_AFTER, HeaderValue::from(1));
    }
    Ok(res)
}

#[derive(Debug, Deserialize, IntoParams, ToSchema)]
#[into_params(parameter_in = Query)]
pub struct ListQuery {
    /// Only jobs in this state.
    pub status: Option<JobStatus>,
    /// Page size (default 50, at most 500).
    pub page_size: Option<usize>,
    /// `next_page_token` of the previous page.
    pub page_token: Option<String>,
}

/// List the caller's jobs, oldest first (results omitted; read each job for them).
#[utoipa::path(get, path = "/v1/jobs", tag = "jobs", params(ListQuery),
    responses(
        (status = 200, body = JobPage),
        (status = 401, body = Problem, content_type = "application/problem+json"),
        (status = 422, body = Problem, content_type = "application/problem+json")),
    security(("bearer" = [])))]
pub async fn list_jobs(
    State(state): State<AppState>,
    Extension(owner): Extension<Owner>,
    Params(q): Params<ListQuery>,
) -> ApiResult<Json<JobPage>> {
    let size = q.page_size.unwrap_or(50).clamp(1, 500);
    let svc = state.service.clone();
    blocking(move || svc.list(&owner.0, q.status, size, q.page_token.as_deref()))
        .await
        .map(Json)
}

/// Cancel a queued or running job (a finished job is returned unchanged).
#[utoipa::path(delete, path = "/v1/jobs/{id}", tag = "jobs",
    params(("id" = String, Path, description = "Job id")),
    responses(
        (status = 200, description = "The job: `cancelled` when it was queued, or still `running` with `cancel_requested: true` until its search stops", body = JobView),
        (status = 401, body = Problem, content_type = "application/problem+json"),
        (status = 404, body = Problem, content_type = "application/problem+json")),
    security(("bearer" = [])))]
pub async fn cancel_job(
    State(state): State<AppState>,
    Extension(owner): Extension<Owner>,
    Path(id): Path<String>,
) -> ApiResult<Json<JobView>> {
    let uuid = parse_id(&id)?;
    state
        .service
        .cancel(&owner.0, &uuid)
        .map(Json)
        .ok_or_else(|| ApiError(Problem::not_found("job", &id)))
}

/// One Server-Sent Event of a job's stream, as the `text/event-stream` schema
/// describes each event (the field names of the SSE format).
#[derive(ToSchema)]
#[allow(dead_code)] // documents what `job_events` writes
pub struct JobEvent {
    /// The event's name: always `job`.
    event: JobEventName,
    /// The job view without its result, as JSON text (a `JobView`).
    data: String,
}

/// The name of a job stream's events.
#[derive(ToSchema)]
#[serde(rename_all = "lowercase")]
#[allow(dead_code)]
pub enum JobEventName {
    Job,
}

/// Stream a job's status changes and progress as Server-Sent Events (`event: job`,
/// data = the job view without its result); the stream ends after the final state.
#[utoipa::path(get, path = "/v1/jobs/{id}/events", tag = "jobs",
    params(("id" = String, Path, description = "Job id")),
    responses(
        (status = 200, description = "text/event-stream of job views, one event per change", content_type = "text/event-stream", body = JobEvent),
        (status = 401, body = Problem, content_type = "application/problem+json"),
        (status = 404, body = Problem, content_type = "application/problem+json")),
    security(("bearer" = [])))]
pub async fn job_events(
    State(state): State<AppState>,
    Extension(owner): Extension<Owner>,
    Path(id): Path<String>,
) -> ApiResult<Sse<impl Stream<Item = Result<Event, Infallible>>>> {
    let uuid = parse_id(&id)?;
    if state.service.get(&owner.0, &uuid).is_none() {
        return Err(ApiError(Problem::not_found("job", &id)));
    }
    struct St {
        svc: crate::jobs::Service,
        owner: String,
        id: Uuid,
        last: Option<(JobStatus, u64)>,
        done: bool,
    }
    let st = St {
        svc: state.service.clone(),
        owner: owner.0,
        id: uuid,
        last: None,
        done: false,
    };
    let stream = futures_util::stream::unfold(st, |mut st| async move {
        if st.done {
            return None;
        }
        loop {
            let mut view = st.svc.get(&st.owner, &st.id)?;
            let now = (view.status, view.progress.expanded);
            if st.last != Some(now) {
                st.last = Some(now);
                st.done = view.status.is_final();
                view.result = None;
                let data = serde_json::to_string(&view).unwrap_or_default();
                return Some((Ok(Event::default().event("job").data(data)), st));
            }
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    });
    Ok(Sse::new(stream).keep_alive(KeepAlive::default()))
}
