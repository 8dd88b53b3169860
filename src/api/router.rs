//! Routes, layers and the OpenAPI document assembled from the handlers.

use super::auth::authenticate;
use super::error::ApiError;
use super::routes::{
    benchmarks, console, downloads, health, jobs, layers, metrics, reach, results, simulate,
    terrains, validate,
};
use super::state::AppState;
use crate::jobs::Problem;
use axum::Router;
use axum::http::Request;
use axum::http::{HeaderValue, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use tower_http::request_id::{MakeRequestUuid, PropagateRequestIdLayer, SetRequestIdLayer};
use tower_http::timeout::RequestBodyTimeoutLayer;
use tower_http::trace::TraceLayer;
use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityScheme};
use utoipa::{Modify, OpenApi};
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
        (name = "simulate", description = "Driving a supplied path with the rover model"),
        (name = "health", description = "Liveness, readiness and metrics")
    ),
    // Query parameters' enums, which the path attributes refer to but do not collect.
    components(schemas(
        results::ResultFormat,
        results::NativeCrs,
        results::MapColour,
        layers::LayerFormat,
        crate::terrain::io::Resample
    )),
    modifiers(&BearerAuth)
)]
struct ApiDoc;

/// Declares the optional `Authorization: Bearer <key>` scheme.
struct BearerAuth;

impl Modify for BearerAuth {
    fn modify(&self, openapi: &mut utoipa::openapi::OpenApi) {
        let components = openapi.components.get_or_insert_with(Default::default);
        components.add_security_scheme(
            "bearer",
            SecurityScheme::Http(
                HttpBuilder::new()
                    .scheme(HttpAuthScheme::Bearer)
                    .description(Some(
                        "API key, when the server is started with keys (--api-keys-file or ROVER_PLANNER_API_KEYS); \
                         without keys the service is open",
                    ))
                    .build(),
            ),
        );
    }
}

/// Routes under `/v1`: behind authentication.
fn v1_router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(jobs::create_job, jobs::list_jobs))
        .routes(routes!(jobs::get_job, jobs::cancel_job))
        .routes(routes!(jobs::job_events))
        .routes(routes!(jobs::plan_sync))
        .routes(routes!(benchmarks::create_benchmark))
        .routes(routes!(terrains::create_terrain))
        .routes(routes!(terrains::get_terrain, terrains::delete_terrain))
        .routes(routes!(
            layers::get_layer,
            layers::put_layer,
            layers::delete_layer
        ))
        .routes(routes!(simulate::simulate_path))
        .routes(routes!(validate::validate_path))
        .routes(routes!(results::job_result))
        .routes(routes!(downloads::job_result_geojson))
        .routes(routes!(downloads::job_result_png))
        .routes(routes!(downloads::job_result_svg))
        .routes(routes!(downloads::job_result_csv))
        .routes(routes!(downloads::job_result_gpx))
        .routes(routes!(downloads::job_result_kml))
        .routes(routes!(downloads::job_result_f32))
        .routes(routes!(downloads::job_result_geotiff))
        .routes(routes!(reach::job_path))
        .routes(routes!(results::render_terrain))
        .routes(routes!(results::render_terrain_svg))
        .routes(routes!(results::render_world_file))
}

/// Open routes: health, metrics.
fn open_router() -> OpenApiRouter<AppState> {
    OpenApiRouter::with_openapi(ApiDoc::openapi())
        .routes(routes!(health::healthz))
        .routes(routes!(health::readyz))
        .routes(routes!(metrics::metrics))
}

fn api_router() -> OpenApiRouter<AppState> {
    open_router().merge(v1_router())
}

/// The OpenAPI document as served at `/openapi.json` and committed in `openapi/`,
/// with the links between its operations, in the shapes client generators read.
pub fn openapi_json() -> String {
    let (_, mut doc) = api_router().split_for_parts();
    super::links::add(&mut doc);
    let mut doc = serde_json::to_value(&doc).expect("the OpenAPI document serializes");
    super::generators::adapt(&mut doc);
    let s = serde_json::to_string_pretty(&doc).expect("a JSON value serializes");
    // utoipa 5 writes a link's `operationId` in snake case, which no client
    // reads; no schema of ours has a property of that name.
    let mut s = s.replace("\"operation_id\": ", "\"operationId\": ");
    s.push('\n');
    s
}

async fn not_found() -> ApiError {
    ApiError(Problem::new("not-found", "Not found", 404, "no such route"))
}

/// The whole application router.
pub fn router(state: AppState) -> Router {
    let (v1, _) = v1_router()
        .layer(axum::middleware::from_fn_with_state(
            state.api_keys.clone(),
            authenticate,
        ))
        .split_for_parts();
    let (open, _) = open_router().split_for_parts();
    let api = open.merge(v1);
    let json = openapi_json();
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
        .merge(console::router())
        .fallback(not_found)
        .layer(RequestBodyTimeoutLayer::new(state.body_timeout))
        .layer(axum::middleware::from_fn_with_state(
            state.clone(),
            super::limit::concurrency,
        ))
        .layer(PropagateRequestIdLayer::x_request_id())
        .layer(TraceLayer::new_for_http().make_span_with(|req: &Request<_>| {
            let id = req
                .headers()
                .get("x-request-id")
                .and_then(|v| v.to_str().ok())
                .unwrap_or("-");
            tracing::info_span!("request", method = %req.method(), uri = %req.uri(), request_id = %id)
        }))
        .layer(SetRequestIdLayer::x_request_id(MakeRequestUuid))
        .with_state(state)
}
