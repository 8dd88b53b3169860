//! `/v1/simulate`: drive a client-supplied path with the rover model.

use super::{blocking, json_body};
use crate::api::auth::Owner;
use crate::api::error::ApiResult;
use crate::api::state::AppState;
use crate::jobs::Problem;
use crate::jobs::simulate::SimulateRequest;
use crate::rover::SimulationResult;
use axum::Json;
use axum::body::Body;
use axum::extract::{Extension, State};
use axum::http::HeaderMap;

/// Drive a path over a terrain with the six-wheel rover and report metrics, a
/// feasibility verdict and the time series, exactly as a planning job's
/// `result.simulation`. Answered synchronously.
#[utoipa::path(post, path = "/v1/simulate", tag = "simulate",
    request_body(content = SimulateRequest, content_type = "application/json"),
    responses(
        (status = 200, body = SimulationResult),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "Unknown terrain id", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "Missing or wrong API key", body = Problem, content_type = "application/problem+json"),
        (status = 408, description = "Body too slow", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body too large", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid request", body = Problem, content_type = "application/problem+json")),
    security(("bearer" = [])))]
pub async fn simulate_path(
    State(state): State<AppState>,
    Extension(owner): Extension<Owner>,
    headers: HeaderMap,
    body: Body,
) -> ApiResult<Json<SimulationResult>> {
    let req = json_body(&state, &headers, body, SimulateRequest::from_json).await?;
    let svc = state.service.clone();
    blocking(move || svc.simulate_path(&owner.0, &req))
        .await
        .map(Json)
}
