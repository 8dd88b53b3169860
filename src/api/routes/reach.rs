//! A reachability job's products: its raster (f32, GeoTIFF, PNG), its isochrones
//! (GeoJSON), and the path to any cell (`/v1/jobs/{id}/path`), read from what the
//! job stored, with no new search.

use super::{Params, blocking};
use crate::api::auth::Owner;
use crate::api::error::{ApiError, ApiResult};
use crate::api::state::AppState;
use crate::field::FieldError;
use crate::jobs::job::JobResult;
use crate::jobs::{JobView, Problem};
use crate::plan::Location;
use crate::render::cost_map::{CostMapOptions, cost_png, cost_svg};
use crate::render::isochrone::{CostField, isochrones};
use crate::rover::SimulationSettings;
use crate::terrain::io;
use axum::Json;
use axum::extract::{Extension, Path, State};
use axum::http::{HeaderValue, header};
use axum::response::{IntoResponse, Response};
use serde::Deserialize;
use serde_json::value::RawValue;
use utoipa::IntoParams;
use uuid::Uuid;

/// The forms of a reachability result besides its JSON.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RasterForm {
    F32,
    GeoTiff,
    Png,
    Svg,
    GeoJson,
}

fn typed(body: Vec<u8>, content_type: &'static str) -> Response {
    let mut res = body.into_response();
    res.headers_mut()
        .insert(header::CONTENT_TYPE, HeaderValue::from_static(content_type));
    res
}

/// A reachability job's raster or isochrones, from its view and result as read
/// ([`crate::jobs::Service::succeeded`]); `native` as for path GeoJSON;
/// `thresholds` instead of the job's isochrones.
pub async fn raster_result(
    state: AppState,
    (view, raw): (JobView, Box<RawValue>),
    form: RasterForm,
    native: bool,
    thresholds: Option<Vec<f64>>,
) -> ApiResult<Response> {
    let svc = state.service.clone();
    blocking(move || {
        let (result, raster) = svc.raster_of(&view, &raw)?;
        let r = &result.reachability;
        let field = CostField {
            rows: raster.rows,
            cols: raster.cols,
            cell_size: r.cell_size_m,
            origin: r.origin,
            cost: &raster.cost,
        };
        let nan = || {
            raster
                .cost
                .iter()
                .map(|&c| if c.is_finite() { c } else { f64::NAN })
        };
        let thresholds: Vec<f64> =
            thresholds.unwrap_or_else(|| r.isochrones.iter().map(|i| i.threshold).collect());
        Ok(match form {
            RasterForm::F32 => typed(io::f32::write(nan()), "application/octet-stream"),
            RasterForm::GeoTiff => {
                let values: Vec<f64> = nan().collect();
                let bytes = io::geotiff_write::write(
                    raster.rows,
                    raster.cols,
                    r.cell_size_m,
                    r.origin,
                    &values,
                    result.crs.as_ref(),
                )
                .map_err(Problem::internal)?;
                typed(bytes, "image/tiff")
            }
            RasterForm::Png | RasterForm::Svg => {
                let terrain = svc.terrain_grid(&view.terrain_id);
                let opts = CostMapOptions {
                    hillshade: terrain.as_deref(),
                    unit: &r.unit,
                    crs: result.crs.as_ref().map(|c| c.name.as_str()),
                };
                if form == RasterForm::Png {
                    typed(cost_png(&field, &thresholds, &opts), "image/png")
                } else {
                    typed(
                        cost_svg(&field, &thresholds, &opts).into_bytes(),
                        "image/svg+xml",
                    )
                }
            }
            RasterForm::GeoJson => {
                let fc = isochrones(
                    &field,
                    &thresholds,
                    0.25 * r.cell_size_m,
                    result.crs.as_ref(),
                    native,
                )
                .map_err(|m| Problem::invalid(vec![FieldError::new("format", m)]))?;
                typed(fc.to_string().into_bytes(), "application/geo+json")
            }
        })
    })
    .await
}

#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct PathQuery {
    /// Cell row of the target (with `col`).
    #[param(value_type = Option<usize>)]
    pub row: Option<String>,
    /// Cell column of the target (with `row`).
    #[param(value_type = Option<usize>)]
    pub col: Option<String>,
    /// Target x, m in the terrain's CRS (with `y`; the nearest cell centre).
    #[param(value_type = Option<f64>)]
    pub x: Option<String>,
    /// Target y, m (with `x`).
    #[param(value_type = Option<f64>)]
    pub y: Option<String>,
    /// Target longitude, degrees (with `lat`; terrains with a CRS).
    #[param(value_type = Option<f64>)]
    pub lon: Option<String>,
    /// Target latitude, degrees (with `lon`).
    #[param(value_type = Option<f64>)]
    pub lat: Option<String>,
    /// `true` to drive the path with the rover simulation (default settings).
    #[param(value_type = Option<bool>)]
    pub simulate: Option<String>,
}

/// One coordinate pair of the query, parsed so a bad value names its field.
fn pair<T: std::str::FromStr>(
    a: (&str, &Option<String>),
    b: (&str, &Option<String>),
) -> Result<Option<(T, T)>, FieldError> {
    let parse = |(name, v): (&str, &Option<String>)| -> Result<Option<T>, FieldError> {
        v.as_deref()
            .map(|s| {
                s.parse::<T>()
                    .map_err(|_| FieldError::new(name, format!("not a number: {s:?}")))
            })
            .transpose()
    };
    match (parse(a)?, parse(b)?) {
        (Some(x), Some(y)) => Ok(Some((x, y))),
        (None, None) => Ok(None),
        (Some(_), None) => Err(FieldError::new(b.0, format!("give {} with {}", b.0, a.0))),
        (None, Some(_)) => Err(FieldError::new(a.0, format!("give {} with {}", a.0, b.0))),
    }
}

/// The target the query names, and the field its errors are reported under.
fn target(q: &PathQuery) -> Result<(Location, &'static str), FieldError> {
    let cell = pair::<i64>(("row", &q.row), ("col", &q.col))?;
    let xy = pair::<f64>(("x", &q.x), ("y", &q.y))?;
    let ll = pair::<f64>(("lon", &q.lon), ("lat", &q.lat))?;
    match (cell, xy, ll) {
        (Some((row, col)), None, None) => Ok((Location::cell(row, col), "row")),
        (None, Some((x, y)), None) => Ok((
            Location {
                x: Some(x),
                y: Some(y),
                ..Location::default()
            },
            "x",
        )),
        (None, None, Some((lon, lat))) => Ok((
            Location {
                lon: Some(lon),
                lat: Some(lat),
                ..Location::default()
            },
            "lon",
        )),
        _ => Err(FieldError::new(
            "row",
            "give exactly one of: row and col; x and y; lon and lat",
        )),
    }
}

/// The optimal path from a finished reachability job's sources to one cell, read
/// from the predecessors the job stored (no new search): the same body as a path
/// job's result, its cost exactly the raster's at that cell.
#[utoipa::path(get, path = "/v1/jobs/{id}/path", tag = "jobs",
    params(("id" = String, Path, description = "Job id (a `task: reachability` job)"), PathQuery),
    responses(
        (status = 200, description = "The path result", body = JobResult),
        (status = 401, body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such job for this caller, or its terrain is gone", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "The job is not finished (`not-finished`), has no result (`no-result`), or is not a reachability job (`no-raster`)", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "A bad target, or one not reached (`no-path`)", body = Problem, content_type = "application/problem+json")),
    security(("bearer" = [])))]
pub async fn job_path(
    State(state): State<AppState>,
    Extension(owner): Extension<Owner>,
    Path(id): Path<String>,
    Params(q): Params<PathQuery>,
) -> ApiResult<Json<JobResult>> {
    let uuid = Uuid::parse_str(&id).map_err(|_| ApiError(Problem::not_found("job", &id)))?;
    let (to, field) = target(&q).map_err(|e| ApiError(Problem::invalid(vec![e])))?;
    let simulate = match q.simulate.as_deref() {
        None | Some("false") => None,
        Some("true") => Some(SimulationSettings::default()),
        Some(other) => {
            return Err(ApiError(Problem::invalid(vec![FieldError::new(
                "simulate",
                format!("must be true or false (got {other:?})"),
            )])));
        }
    };
    let svc = state.service.clone();
    let out = blocking(move || svc.raster_path(&owner.0, &uuid, &to, field, simulate)).await?;
    Ok(Json(out))
}

/// Whether a stored result is a reachability, matrix or benchmark job's (they
/// have their own forms), read without decoding the rest.
pub fn kind_of(view: &JobView) -> Kind {
    #[derive(Deserialize)]
    struct Probe {
        reachability: Option<serde::de::IgnoredAny>,
        matrix: Option<serde::de::IgnoredAny>,
        summary: Option<serde::de::IgnoredAny>,
    }
    match view
        .result
        .as_ref()
        .and_then(|r| serde_json::from_str::<Probe>(r.get()).ok())
    {
        Some(Probe {
            reachability: Some(_),
            ..
        }) => Kind::Reachability,
        Some(Probe {
            matrix: Some(_), ..
        }) => Kind::Matrix,
        Some(Probe {
            summary: Some(_), ..
        }) => Kind::Benchmark,
        _ => Kind::Path,
    }
}

/// What a result holds, for the forms it can take.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Path,
    Reachability,
    Matrix,
    Benchmark,
}
