//! One operation per result form (`/v1/jobs/{id}/result.geojson`, ...): the same
//! bodies as `result?format=`, each under one declared response type, which is
//! what a generated client needs to type its answer (a client generator reads one
//! body type per status, not one per query value).

use super::Params;
use super::results::{DownloadQuery, GeoJsonFeatureCollection, ResultFormat, answer};
use crate::api::auth::Owner;
use crate::api::error::ApiResult;
use crate::api::state::AppState;
use crate::jobs::Problem;
use axum::extract::{Extension, Path, State};
use axum::response::Response;

/// The path job's path, start, goal and waypoints, or the reachability job's
/// isochrones, as GeoJSON: `result?format=geojson`.
#[utoipa::path(get, path = "/v1/jobs/{id}/result.geojson", tag = "jobs",
    params(
        ("id" = String, Path, description = "Job id"),
        ("crs" = Option<super::results::NativeCrs>, Query, description = "`native` writes the terrain's own CRS coordinates with a top-level `crs` member naming it, instead of WGS 84 lon/lat"),
        ("isochrones" = Option<String>, Query, description = "A reachability job's isochrone thresholds to draw instead of the job's, comma-separated, in the cost model's unit (up to 32, each positive)")),
    responses(
        (status = 200, description = "RFC 7946 FeatureCollection", body = GeoJsonFeatureCollection, content_type = "application/geo+json"),
        (status = 401, description = "Missing or wrong API key", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such job for this caller", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "Not finished, or no result", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "A matrix job, or a bad parameter", body = Problem, content_type = "application/problem+json")),
    security(("bearer" = [])))]
pub async fn job_result_geojson(
    State(state): State<AppState>,
    Extension(owner): Extension<Owner>,
    Path(id): Path<String>,
    Params(q): Params<DownloadQuery>,
) -> ApiResult<Response> {
    answer(state, owner, id, ResultFormat::GeoJson, q).await
}

/// A path job's map and profile, a reachability job's cost map with its colour
/// bar and isochrones, or a benchmark job's box plots: `result?format=png`.
#[utoipa::path(get, path = "/v1/jobs/{id}/result.png", tag = "jobs",
    params(
        ("id" = String, Path, description = "Job id"),
        ("max_slope_deg" = Option<f64>, Query, description = "A path job's map: draw cells as traversable or not at this slope, degrees in [0, 90]"),
        ("colour" = Option<super::results::MapColour>, Query, description = "A path job's map: colour cells by `elevation` (default) or `slope`"),
        ("isochrones" = Option<String>, Query, description = "A reachability job's isochrone thresholds to draw instead of the job's, comma-separated, in the cost model's unit (up to 32, each positive)")),
    responses(
        (status = 200, description = "PNG picture", content_type = "image/png"),
        (status = 401, description = "Missing or wrong API key", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such job for this caller, or its terrain is no longer held", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "Not finished, or no result", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "A matrix job, or a bad parameter", body = Problem, content_type = "application/problem+json")),
    security(("bearer" = [])))]
pub async fn job_result_png(
    State(state): State<AppState>,
    Extension(owner): Extension<Owner>,
    Path(id): Path<String>,
    Params(q): Params<DownloadQuery>,
) -> ApiResult<Response> {
    answer(state, owner, id, ResultFormat::Png, q).await
}

/// The same figure as `result.png` as an SVG document (text as text, the cells
/// as an embedded image): `result?format=svg`.
#[utoipa::path(get, path = "/v1/jobs/{id}/result.svg", tag = "jobs",
    params(
        ("id" = String, Path, description = "Job id"),
        ("max_slope_deg" = Option<f64>, Query, description = "A path job's map: draw cells as traversable or not at this slope, degrees in [0, 90]"),
        ("colour" = Option<super::results::MapColour>, Query, description = "A path job's map: colour cells by `elevation` (default) or `slope`"),
        ("isochrones" = Option<String>, Query, description = "A reachability job's isochrone thresholds to draw instead of the job's, comma-separated, in the cost model's unit (up to 32, each positive)")),
    responses(
        (status = 200, description = "SVG picture", content_type = "image/svg+xml"),
        (status = 401, description = "Missing or wrong API key", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such job for this caller, or its terrain is no longer held", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "Not finished, or no result", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "A matrix job, or a bad parameter", body = Problem, content_type = "application/problem+json")),
    security(("bearer" = [])))]
pub async fn job_result_svg(
    State(state): State<AppState>,
    Extension(owner): Extension<Owner>,
    Path(id): Path<String>,
    Params(q): Params<DownloadQuery>,
) -> ApiResult<Response> {
    answer(state, owner, id, ResultFormat::Svg, q).await
}

/// Declares one parameterless form's operation: path, operation, media type, what
/// it is.
macro_rules! plain_form {
    ($fn:ident, $path:literal, $format:expr, $media:literal, $what:literal, $doc:literal) => {
        #[doc = $doc]
        #[utoipa::path(get, path = $path, tag = "jobs",
            params(("id" = String, Path, description = "Job id")),
            responses(
                (status = 200, description = $what, content_type = $media),
                (status = 401, description = "Missing or wrong API key", body = Problem, content_type = "application/problem+json"),
                (status = 404, description = "No such job for this caller", body = Problem, content_type = "application/problem+json"),
                (status = 409, description = "Not finished, or no result", body = Problem, content_type = "application/problem+json"),
                (status = 422, description = "A job whose result has no such form", body = Problem, content_type = "application/problem+json")),
            security(("bearer" = [])))]
        pub async fn $fn(
            State(state): State<AppState>,
            Extension(owner): Extension<Owner>,
            Path(id): Path<String>,
        ) -> ApiResult<Response> {
            answer(state, owner, id, $format, DownloadQuery::default()).await
        }
    };
}

plain_form!(
    job_result_csv,
    "/v1/jobs/{id}/result.csv",
    ResultFormat::Csv,
    "text/csv",
    "The waypoint table, or a benchmark's records",
    "A path job's waypoint table, or a benchmark job's records (a row per run), as CSV: `result?format=csv`."
);
plain_form!(
    job_result_gpx,
    "/v1/jobs/{id}/result.gpx",
    ResultFormat::Gpx,
    "application/gpx+xml",
    "GPX track, WGS 84",
    "A path job's track as GPX (Earth CRSs only): `result?format=gpx`."
);
plain_form!(
    job_result_kml,
    "/v1/jobs/{id}/result.kml",
    ResultFormat::Kml,
    "application/vnd.google-earth.kml+xml",
    "KML track, WGS 84",
    "A path job's track as KML (Earth CRSs only): `result?format=kml`."
);
plain_form!(
    job_result_f32,
    "/v1/jobs/{id}/result.f32",
    ResultFormat::F32,
    "application/octet-stream",
    "Little-endian f32 costs, row 0 = south first, NaN where unreached",
    "A reachability job's cost raster as raw f32: `result?format=f32`."
);
plain_form!(
    job_result_geotiff,
    "/v1/jobs/{id}/result.tif",
    ResultFormat::GeoTiff,
    "image/tiff",
    "Float32 GeoTIFF in the terrain's CRS, NaN nodata",
    "A reachability job's cost raster as GeoTIFF: `result?format=geotiff`."
);
