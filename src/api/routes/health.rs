//! Liveness and readiness.

use crate::api::state::AppState;
use axum::Json;
use axum::extract::State;
use axum::http::StatusCode;
use serde::Serialize;
use utoipa::ToSchema;

/// Liveness.
#[derive(Serialize, ToSchema)]
pub struct Health {
    /// Always `ok`.
    pub status: &'static str,
}

/// 200 while the process runs.
#[utoipa::path(get, path = "/healthz", tag = "health", responses((status = 200, body = Health)))]
pub async fn healthz() -> Json<Health> {
    Json(Health { status: "ok" })
}

/// Readiness: whether jobs are being taken.
#[derive(Serialize, ToSchema)]
pub struct Ready {
    /// True while the service takes jobs (false once it is draining for shutdown).
    pub ready: bool,
    /// Jobs waiting in the queue.
    pub queue_depth: usize,
    /// Jobs that may wait in the queue before new ones get 429 (`--queue-capacity`,
    /// default 64).
    pub queue_capacity: usize,
}

/// 200 when the service takes jobs, 503 otherwise.
#[utoipa::path(get, path = "/readyz", tag = "health", responses(
    (status = 200, body = Ready), (status = 503, body = Ready)))]
pub async fn readyz(State(state): State<AppState>) -> (StatusCode, Json<Ready>) {
    let svc = &state.service;
    let ready = Ready {
        ready: !svc.is_draining(),
        queue_depth: svc.queue_depth(),
        queue_capacity: svc.config().queue_capacity,
    };
    let status = if ready.ready {
        StatusCode::OK
    } else {
        StatusCode::SERVICE_UNAVAILABLE
    };
    (status, Json(ready))
}
