//! Routes, layers and the OpenAPI document assembled from the handlers.

use super::AppState;
use super::error::ApiError;
use super::routes::{health, jobs, terrains};
use crate::jobs::Problem;
use axum::Router;
use axum::http::{HeaderValue, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use tower_http::trace::TraceLayer;
use utoipa::OpenApi;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;
use utoipa_swagger_ui::{Config, SwaggerUi};

#[derive(OpenApi)]
#[openapi(
    info(
        title = "rover-planner",
        description = "Plans safe, short, low-energy traverses for wheeled rovers over rugged terrain. \
            Jobs are queued and run on a worker pool; errors are RFC 9457 problem+json.",
        license(name = "MIT OR Apache-2.0")
    ),
    tags(
        (name = "jobs", description = "Planning jobs"),
        (name = "terrains", description = "Stored terrains"),
        (name = "health", description = "Liveness and readiness")
    )
)]
struct ApiDoc;

fn api_router() -> OpenApiRouter<AppState> {
    OpenApiRouter::with_openapi(ApiDoc::openapi())
        .routes(routes!(health::healthz))
        .routes(routes!(health::readyz))
        .routes(routes!(jobs::create_job))
        .routes(routes!(jobs::get_job, jobs::cancel_job))
        .routes(routes!(terrains::create_terrain))
        .routes(routes!(terrains::get_terrain, terrains::delete_terrain))
        .routes(routes!(terrains::get_layer))
}

/// The OpenAPI document as served at `/openapi.json` and committed in `openapi/`.
pub fn openapi_json() -> String {
    let (_, doc) = api_router().split_for_parts();
    let mut s = doc
        .to_pretty_json()
        .expect("the OpenAPI document serializes");
    s.push('\n');
    s
}

async fn not_found() -> ApiError {
    ApiError(Problem::new("not-found", "Not found", 404, "no such route"))
}

/// The whole application router.
pub fn router(state: AppState) -> Router {
    let (api, doc) = api_router().split_for_parts();
    let mut json = doc
        .to_pretty_json()
        .expect("the OpenAPI document serializes");
    json.push('\n');
    let openapi = move || {
        let json = json.clone();
        async move {
            let mut res: Response = json.into_response();
            res.headers_mut().insert(
                header::CONTENT_TYPE,
                HeaderValue::from_static("application/json"),
            );
            res
        }
    };
    api.route("/openapi.json", get(openapi))
        .merge(SwaggerUi::new("/docs").config(Config::new(["/openapi.json"])))
        .fallback(not_found)
        .layer(TraceLayer::new_for_http())
        .with_state(state)
}
