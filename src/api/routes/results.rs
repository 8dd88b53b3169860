//! Result files: a finished job's plan as JSON, GeoJSON, CSV or a PNG map, and a
//! stored terrain's map. The formats themselves live in `render` and `plan`.

use super::reach::{self, Kind, RasterForm};
use super::{Params, blocking, closed_value};
use crate::api::auth::Owner;
use crate::api::error::{ApiError, ApiResult};
use crate::api::state::AppState;
use crate::field::FieldError;
use crate::jobs::Problem;
use crate::jobs::job::JobResult;
use crate::plan::trajectory::waypoints_csv;
use crate::plan::zones::drawn_shapes;
use crate::render::{self, Colour, MapOptions, Overlay};
use axum::extract::{Extension, Path, State};
use axum::http::{HeaderValue, header};
use axum::response::{IntoResponse, Response};
use serde::Deserialize;
use utoipa::{IntoParams, ToSchema};
use uuid::Uuid;

/// The forms a result can take (the `format` query parameter's values).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum ResultFormat {
    Json,
    GeoJson,
    Csv,
    Png,
    Svg,
    Gpx,
    Kml,
    F32,
    GeoTiff,
}

impl ResultFormat {
    fn parse(s: Option<&str>) -> ApiResult<Self> {
        let Some(s) = s else {
            return Ok(ResultFormat::Json);
        };
        closed_value(
            "format",
            s,
            "json, geojson, csv, png, svg, gpx, kml, f32, geotiff",
        )
    }
}

/// The `crs` query parameter's one value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum NativeCrs {
    /// The terrain's own coordinates, with a top-level `crs` member naming them.
    Native,
}

/// A GeoJSON FeatureCollection (RFC 7946), outlined: a path job's path, waypoints,
/// start and goal, or a reachability job's isochrone polygons (see `format`).
#[derive(ToSchema)]
#[allow(dead_code)] // documents a body that `render::geojson` writes
pub struct GeoJsonFeatureCollection {
    /// `FeatureCollection`.
    #[schema(rename = "type")]
    kind: String,
    /// The features, each a GeoJSON Feature.
    features: Vec<serde_json::Value>,
}

#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct ResultQuery {
    /// `json` (default, the result as in the job), `geojson` (FeatureCollection:
    /// RFC 7946 WGS 84 lon/lat when the terrain has an Earth CRS, else the terrain's
    /// coordinates), `csv` (the waypoint table), `png` or `svg` (the result figure:
    /// map, legend, profile, and simulation traces when simulated), `gpx` or
    /// `kml` (WGS 84 track; Earth CRSs only, 422 otherwise). A `reachability`
    /// job's: `json`, `f32` (little-endian, row 0 = south first, NaN where
    /// unreached), `geotiff` (float32, the terrain's CRS), `png` or `svg` (the cost
    /// map with its colour bar) and `geojson` (its isochrones as polygons); a
    /// `matrix` job's: `json`; a `benchmark` job's: `json`, `csv` (a row per
    /// run) and `png` or `svg` (box plots of cost and planning time). Each
    /// form has an operation of its own too (`result.geojson`, ...), with one
    /// response type, for generated clients.
    #[param(value_type = Option<ResultFormat>)]
    pub format: Option<String>,
    /// For `geojson`: `native` writes the terrain's own CRS coordinates with a
    /// top-level `crs` member naming it, instead of WGS 84 lon/lat.
    #[param(value_type = Option<NativeCrs>)]
    pub crs: Option<String>,
    /// For `png` and `svg`: draw cells as traversable or not at this slope,
    /// degrees in [0, 90].
    #[param(value_type = Option<f64>)]
    pub max_slope_deg: Option<String>,
    /// For `png` and `svg`: colour cells by `elevation` (default, colour bar in m)
    /// or `slope` (0 to 45 degrees); `max_slope_deg` overrides it.
    #[param(value_type = Option<MapColour>)]
    pub colour: Option<String>,
    /// For a reachability job's `geojson`, `png` and `svg`: isochrone thresholds to draw
    /// instead of the job's, comma-separated, in the cost model's unit (up to 32,
    /// each positive).
    pub isochrones: Option<String>,
}

/// `10,20.5,40` as thresholds, a bad one named.
fn parse_thresholds(s: Option<&str>) -> ApiResult<Option<Vec<f64>>> {
    let Some(s) = s else { return Ok(None) };
    let bad = |m: String| ApiError(Problem::invalid(vec![FieldError::new("isochrones", m)]));
    let values = s
        .split(',')
        .map(|v| match v.trim().parse::<f64>() {
            Ok(x) if x.is_finite() && x > 0.0 => Ok(x),
            _ => Err(bad(format!("not a positive cost: {v:?}"))),
        })
        .collect::<ApiResult<Vec<f64>>>()?;
    if values.len() > crate::jobs::tasks::MAX_ISOCHRONES {
        return Err(bad(format!(
            "at most {} thresholds (got {})",
            crate::jobs::tasks::MAX_ISOCHRONES,
            values.len()
        )));
    }
    Ok(Some(values))
}

#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct RenderQuery {
    /// Draw cells as traversable or not at this slope, degrees in [0, 90]
    /// (overrides `colour`).
    #[param(value_type = Option<f64>)]
    pub max_slope_deg: Option<String>,
    /// `elevation` (default: a tint with its colour bar in m) or `slope` (a 0 to 45
    /// degree ramp).
    #[param(value_type = Option<MapColour>)]
    pub colour: Option<String>,
}

/// What a map's colours show (the `colour` query parameter's values).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum MapColour {
    /// Height, hillshaded; the colour bar in metres.
    Elevation,
    /// Slope, hillshaded; the colour bar in degrees (0 to 45).
    Slope,
}

/// The map options of a query: the slope limit and the colouring, bad values named.
fn map_options(max_slope_deg: Option<&str>, colour: Option<&str>) -> ApiResult<MapOptions> {
    let colour = match colour {
        None => Colour::Elevation,
        Some(c) => match closed_value::<MapColour>("colour", c, "elevation, slope")? {
            MapColour::Elevation => Colour::Elevation,
            MapColour::Slope => Colour::Slope,
        },
    };
    Ok(MapOptions {
        max_slope_deg: parse_limit(max_slope_deg)?,
        colour,
    })
}

/// Parsed here rather than by the extractor so a bad value is a 422 naming the field.
fn parse_limit(s: Option<&str>) -> ApiResult<Option<f64>> {
    let Some(s) = s else { return Ok(None) };
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && (0.0..=90.0).contains(&v) => Ok(Some(v)),
        _ => Err(ApiError(Problem::invalid(vec![FieldError::new(
            "max_slope_deg",
            format!("must be a number of degrees in [0, 90] (got {s:?})"),
        )]))),
    }
}

fn with_type(body: impl IntoResponse, content_type: &'static str) -> Response {
    let mut res = body.into_response();
    res.headers_mut()
        .insert(header::CONTENT_TYPE, HeaderValue::from_static(content_type));
    res
}

/// A finished job's result in one of several forms.
///
/// `png` and `svg` are the result figure: the terrain's map (hillshaded, coloured
/// by elevation, slope or slope classes, with axes in metres, a numbered colour
/// bar, scale bar, north arrow and title) with the path in red, start green, goal
/// blue, waypoints as white rings and the job's keep-out and penalty zones, a
/// legend, the elevation (black) and slope (orange) profile against arc length
/// with the job's slope limit dashed, and, when the job was simulated, the
/// rover's speed, cross-track error, pitch and roll, and power against time.
#[utoipa::path(get, path = "/v1/jobs/{id}/result", tag = "jobs",
    params(("id" = String, Path, description = "Job id"), ResultQuery),
    responses(
        (status = 200, description = "The result in the form `format` names", content(
            (crate::jobs::job::JobOutput = "application/json"),
            (GeoJsonFeatureCollection = "application/geo+json"),
            ("text/csv"), ("image/png"), ("image/svg+xml"), ("application/gpx+xml"),
            ("application/vnd.google-earth.kml+xml"), ("application/octet-stream"), ("image/tiff"))),
        (status = 401, body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such job for this caller, or (png) its terrain is no longer held", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "The job is queued or running (`not-finished`), or failed or was cancelled (`no-result`)", body = Problem, content_type = "application/problem+json"),
        (status = 422, body = Problem, content_type = "application/problem+json")),
    security(("bearer" = [])))]
pub async fn job_result(
    State(state): State<AppState>,
    Extension(owner): Extension<Owner>,
    Path(id): Path<String>,
    Params(q): Params<ResultQuery>,
) -> ApiResult<Response> {
    let format = ResultFormat::parse(q.format.as_deref())?;
    let options = DownloadQuery {
        crs: q.crs,
        max_slope_deg: q.max_slope_deg,
        colour: q.colour,
        isochrones: q.isochrones,
    };
    answer(state, owner, id, format, options).await
}

/// The options of the result's forms, read by every result operation (each form
/// uses its own; the others are ignored).
#[derive(Debug, Default, Deserialize)]
pub struct DownloadQuery {
    crs: Option<String>,
    max_slope_deg: Option<String>,
    colour: Option<String>,
    isochrones: Option<String>,
}

/// A finished job's result in `format`.
pub(super) async fn answer(
    state: AppState,
    owner: Owner,
    id: String,
    format: ResultFormat,
    q: DownloadQuery,
) -> ApiResult<Response> {
    let uuid = Uuid::parse_str(&id).map_err(|_| ApiError(Problem::not_found("job", &id)))?;
    let native = match q.crs.as_deref() {
        None => false,
        Some("native") => true,
        Some(other) => {
            return Err(ApiError(Problem::invalid(vec![FieldError::new(
                "crs",
                format!(
                    "the only value is `native` (got {other:?}); leave it out for WGS 84 lon/lat"
                ),
            )])));
        }
    };
    let opts = map_options(q.max_slope_deg.as_deref(), q.colour.as_deref())?;
    let thresholds = parse_thresholds(q.isochrones.as_deref())?;
    let (view, raw) = state.service.succeeded(&owner.0, &uuid)?;
    let kind = reach::kind_of(&view);
    let wrong = |takes: &str| {
        Err(ApiError(Problem::invalid(vec![FieldError::new(
            "format",
            format!("this job's result comes as {takes}"),
        )])))
    };
    match (kind, format) {
        (_, ResultFormat::Json) => {}
        (Kind::Reachability, f) => {
            let form = match f {
                ResultFormat::F32 => RasterForm::F32,
                ResultFormat::GeoTiff => RasterForm::GeoTiff,
                ResultFormat::Png => RasterForm::Png,
                ResultFormat::Svg => RasterForm::Svg,
                ResultFormat::GeoJson => RasterForm::GeoJson,
                _ => return wrong("json, f32, geotiff, png, svg or geojson (a reachability job)"),
            };
            return reach::raster_result(state, (view, raw), form, native, thresholds).await;
        }
        (Kind::Matrix, _) => return wrong("json (a matrix job)"),
        (Kind::Benchmark, ResultFormat::Csv | ResultFormat::Png | ResultFormat::Svg) => {
            use super::benchmarks::{Form, form};
            let f = match format {
                ResultFormat::Csv => Form::Csv,
                ResultFormat::Png => Form::Png,
                _ => Form::Svg,
            };
            let raw = raw.get().to_string();
            let (bytes, media) = blocking(move || form(&raw, f)).await?;
            return Ok(with_type(bytes, media));
        }
        (Kind::Benchmark, _) => return wrong("json, csv, png or svg (a benchmark job)"),
        (Kind::Path, ResultFormat::F32 | ResultFormat::GeoTiff) => {
            return wrong("json, geojson, csv, png, svg, gpx or kml (a path job)");
        }
        (Kind::Path, _) => {}
    }
    if format == ResultFormat::Json {
        return Ok(with_type(raw.get().to_string(), "application/json"));
    }
    let result: JobResult = serde_json::from_str(raw.get())
        .map_err(|e| ApiError(Problem::internal(format!("stored result unreadable: {e}"))))?;
    match format {
        ResultFormat::Json | ResultFormat::F32 | ResultFormat::GeoTiff => {
            unreachable!("answered above")
        }
        ResultFormat::GeoJson => {
            let fc = render::geojson::plan_feature_collection(
                &result.plan,
                Some(&view.terrain_id),
                result.crs.as_ref(),
                native,
            )
            .map_err(|m| ApiError(Problem::invalid(vec![FieldError::new("format", m)])))?;
            Ok(with_type(fc.to_string(), "application/geo+json"))
        }
        ResultFormat::Gpx | ResultFormat::Kml => {
            let (bytes, media) = if format == ResultFormat::Gpx {
                (
                    render::geo::gpx(&result.plan, result.crs.as_ref()),
                    "application/gpx+xml",
                )
            } else {
                (
                    render::geo::kml(&result.plan, result.crs.as_ref()),
                    "application/vnd.google-earth.kml+xml",
                )
            };
            let bytes = bytes
                .map_err(|m| ApiError(Problem::invalid(vec![FieldError::new("format", m)])))?;
            Ok(with_type(bytes, media))
        }
        ResultFormat::Csv => Ok(with_type(
            waypoints_csv(&result.plan.waypoints),
            "text/csv; charset=utf-8",
        )),
        ResultFormat::Png | ResultFormat::Svg => {
            let terrain = state
                .service
                .terrain_grid(&view.terrain_id)
                .ok_or_else(|| ApiError(Problem::not_found("terrain", &view.terrain_id)))?;
            let svc = state.service.clone();
            let figure = blocking(move || {
                let req = svc.stored_request(&view.id)?.plan_request();
                let (keep_out, zones) = drawn_shapes(&terrain, &req);
                let overlay = Overlay {
                    keep_out: &keep_out,
                    zones: &zones,
                    slope_limit: Some(req.constraints.max_slope_deg),
                    simulation: result.simulation.as_ref(),
                    ..Overlay::of(&result.plan)
                };
                Ok(figure(&terrain, Some(&overlay), &opts, format))
            })
            .await?;
            Ok(figure)
        }
    }
}

/// A map figure as a response in `format` (`png`, else `svg`).
fn figure(
    terrain: &crate::terrain::Terrain,
    overlay: Option<&Overlay>,
    opts: &MapOptions,
    format: ResultFormat,
) -> Response {
    if format == ResultFormat::Png {
        with_type(render::map_png(terrain, overlay, opts), "image/png")
    } else {
        with_type(render::map_svg(terrain, overlay, opts), SVG)
    }
}

/// The SVG media type.
pub const SVG: &str = "image/svg+xml";

/// The world file (`.pgw`) of a terrain's map PNG, and of its jobs' PNGs: six lines
/// that place the picture in the terrain's coordinates (its CRS is in
/// `GET /v1/terrains/{id}`), so GIS tools lay the PNG over the DEM.
#[utoipa::path(get, path = "/v1/terrains/{id}/render.pgw", tag = "terrains",
    params(("id" = String, Path, description = "Terrain id")),
    responses(
        (status = 200, description = "ESRI world file", content_type = "text/plain"),
        (status = 401, body = Problem, content_type = "application/problem+json"),
        (status = 404, body = Problem, content_type = "application/problem+json")),
    security(("bearer" = [])))]
pub async fn render_world_file(
    State(state): State<AppState>,
    Extension(owner): Extension<Owner>,
    Path(id): Path<String>,
) -> ApiResult<Response> {
    let svc = state.service.clone();
    let text = blocking(move || Ok(render::world_file(&*svc.terrain_for(&owner.0, &id)?))).await?;
    Ok(with_type(text, "text/plain; charset=utf-8"))
}

/// A stored terrain's map as PNG: hillshaded, coloured by elevation (default),
/// slope, or traversable / not-traversable classes at `max_slope_deg`, with axes
/// in metres (easting and northing under a CRS), a numbered colour bar with its
/// unit, scale bar, north arrow and title. Row 0 (south) is at the bottom.
#[utoipa::path(get, path = "/v1/terrains/{id}/render.png", tag = "terrains",
    params(("id" = String, Path, description = "Terrain id"), RenderQuery),
    responses(
        (status = 200, description = "PNG map", content_type = "image/png"),
        (status = 401, body = Problem, content_type = "application/problem+json"),
        (status = 404, body = Problem, content_type = "application/problem+json"),
        (status = 422, body = Problem, content_type = "application/problem+json")),
    security(("bearer" = [])))]
pub async fn render_terrain(
    State(state): State<AppState>,
    Extension(owner): Extension<Owner>,
    Path(id): Path<String>,
    Params(q): Params<RenderQuery>,
) -> ApiResult<Response> {
    render(state, owner, id, q, ResultFormat::Png).await
}

/// The same map as `render.png` as an SVG document (text as text, the cells as
/// an embedded image).
#[utoipa::path(get, path = "/v1/terrains/{id}/render.svg", tag = "terrains",
    params(("id" = String, Path, description = "Terrain id"), RenderQuery),
    responses(
        (status = 200, description = "SVG map", content_type = "image/svg+xml"),
        (status = 401, body = Problem, content_type = "application/problem+json"),
        (status = 404, body = Problem, content_type = "application/problem+json"),
        (status = 422, body = Problem, content_type = "application/problem+json")),
    security(("bearer" = [])))]
pub async fn render_terrain_svg(
    State(state): State<AppState>,
    Extension(owner): Extension<Owner>,
    Path(id): Path<String>,
    Params(q): Params<RenderQuery>,
) -> ApiResult<Response> {
    render(state, owner, id, q, ResultFormat::Svg).await
}

async fn render(
    state: AppState,
    owner: Owner,
    id: String,
    q: RenderQuery,
    format: ResultFormat,
) -> ApiResult<Response> {
    let opts = map_options(q.max_slope_deg.as_deref(), q.colour.as_deref())?;
    let svc = state.service.clone();
    blocking(move || {
        Ok(figure(
            &*svc.terrain_for(&owner.0, &id)?,
            None,
            &opts,
            format,
        ))
    })
    .await
}
