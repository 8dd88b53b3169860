//! `/v1/terrains`: store a terrain once (from any file a ground station holds, or a
//! generator), describe it, delete it (its layers are in `layers.rs`).

use super::{blocking, closed_value, read_body_limited};
use crate::api::auth::Owner;
use crate::api::error::{ApiError, ApiResult};
use crate::api::state::AppState;
use crate::field::FieldError;
use crate::jobs::Problem;
use crate::jobs::terrains::TerrainInfo;
use crate::terrain::io::{self, FileFormat, Format, ImportOptions};
use axum::Json;
use axum::body::Body;
use axum::extract::{Extension, Path, Query, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, Uri, header};
use axum::response::{IntoResponse, Response};

fn unsupported_type(ct: &str) -> ApiError {
    ApiError(Problem::new(
        "unsupported-media-type",
        "Unsupported media type",
        415,
        format!(
            "Content-Type {ct:?} is not a terrain format; send one of {:?}",
            Format::MEDIA_TYPES
        ),
    ))
}

/// The format of an upload: the `format` query parameter's where given (taken out
/// of `pairs`; a generated client sends every file as application/octet-stream),
/// else the one its `Content-Type` names (415 if none we read).
pub(super) fn upload_format(
    headers: &HeaderMap,
    pairs: &mut Vec<(String, String)>,
) -> ApiResult<Format> {
    if let Some(at) = pairs.iter().position(|(k, _)| k == "format") {
        let (_, v) = pairs.remove(at);
        let file: FileFormat = closed_value("format", &v, "asc, geotiff, png16, f32")?;
        return Ok(file.format());
    }
    let ct = headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .unwrap_or("");
    Format::from_media_type(ct).ok_or_else(|| unsupported_type(ct))
}

pub(super) fn query_pairs(uri: &Uri) -> ApiResult<Vec<(String, String)>> {
    Query::<Vec<(String, String)>>::try_from_uri(uri)
        .map(|q| q.0)
        .map_err(|e| {
            ApiError(Problem::malformed(FieldError::new(
                "query",
                format!("the query string cannot be read: {e}"),
            )))
        })
}

/// Refuses, from the query and `Content-Length` alone, a raw f32 upload that
/// cannot fit the limits or its own size, before its body is read.
fn precheck_raw(o: &ImportOptions, headers: &HeaderMap, max_cells: usize) -> ApiResult<()> {
    let (Some(rows), Some(cols)) = (o.rows, o.cols) else {
        return Ok(());
    };
    let cells = rows as u128 * cols as u128;
    if cells > max_cells as u128 {
        return Err(ApiError(Problem::from(io::ImportError::new(
            io::ImportErrorKind::TooLarge,
            "rows",
            format!("rows x cols = {cells} cells exceeds the limit of {max_cells} cells"),
        ))));
    }
    let declared = headers
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.parse::<u128>().ok());
    if let Some(len) = declared
        && len != cells * 4
    {
        return Err(ApiError(Problem::malformed(FieldError::new(
            "body",
            format!(
                "Content-Length is {len}; rows x cols x 4 = {rows} x {cols} x 4 = {} bytes expected",
                cells * 4
            ),
        ))));
    }
    Ok(())
}

/// Store a terrain.
///
/// The `format` parameter, or else the body's `Content-Type`, picks the format: a
/// JSON grid or generator (`application/json`), an ESRI
/// ASCII grid, a single-band GeoTIFF, a 16-bit greyscale PNG (with `cell_size`,
/// `z_scale`, `z_offset`) or raw little-endian f32 with row 0 = south first (with
/// `rows`, `cols`, `cell_size`). Every format ends in the same orientation. The id
/// is derived from the content: the same terrain again gives the same id (201 the
/// first time, 200 after). A header that declares more cells than the limit is
/// refused before the data is decoded. Without `format`, `text/plain` and
/// `application/x-esri-ascii-grid` name an ESRI grid, `image/tiff` a GeoTIFF,
/// `image/png` a PNG and `application/octet-stream` raw f32.
#[utoipa::path(post, path = "/v1/terrains", tag = "terrains",
    params(
        ("format" = Option<FileFormat>, Query, description = "The file's format, whatever its Content-Type says (a generated client sends every file as application/octet-stream); without it, the Content-Type names it"),
        ("cell_size" = Option<f64>, Query, description = "Metres per cell (PNG, raw f32; GeoTIFF without georeferencing; with `resample`, the target cell)"),
        ("resample" = Option<io::Resample>, Query, description = "GeoTIFF: `bilinear` or `nearest` resamples to square cells of `cell_size` (default: the smaller pixel side); without it, non-square pixels are refused (422)"),
        ("rows" = Option<usize>, Query, description = "Raw f32: rows"),
        ("cols" = Option<usize>, Query, description = "Raw f32: columns"),
        ("z_scale" = Option<f64>, Query, description = "PNG: metres per grey level (default 1)"),
        ("z_offset" = Option<f64>, Query, description = "PNG: height of grey level 0 (default 0)"),
        ("nodata" = Option<f64>, Query, description = "PNG: grey level, raw f32: height, that means missing"),
        ("x0" = Option<f64>, Query, description = "x of the south-west cell centre (default 0)"),
        ("y0" = Option<f64>, Query, description = "y of the south-west cell centre (default 0)"),
        ("crs" = Option<String>, Query, description = "Coordinate system of x/y: `EPSG:n`, an IAU code (`IAU_2015:49910`), a PROJ string or WKT (an ESRI .prj); overrides a GeoTIFF's GeoKeys. Geographic systems (degrees) are resampled onto a local transverse Mercator in metres")),
    request_body(description = "The terrain: a JSON description, or a file in the format `format` (or else its Content-Type) names", content(
        (crate::terrain::TerrainSpec = "application/json"),
        ("application/octet-stream"))),
    responses(
        (status = 201, body = TerrainInfo, headers(("Location" = String))),
        (status = 200, description = "Already stored", body = TerrainInfo, headers(("Location" = String))),
        (status = 400, description = "Malformed or truncated file", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "Missing or wrong API key", body = Problem, content_type = "application/problem+json"),
        (status = 408, description = "Body too slow", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Over max_terrain_body_bytes or max_cells", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Not a terrain format, or a variant not read (several bands, ...)", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Unusable values or geometry (rotated, non-square, inf, bad parameter)", body = Problem, content_type = "application/problem+json")),
    security(("bearer" = [])))]
pub async fn create_terrain(
    State(state): State<AppState>,
    Extension(owner): Extension<Owner>,
    headers: HeaderMap,
    uri: Uri,
    body: Body,
) -> ApiResult<Response> {
    let mut pairs = query_pairs(&uri)?;
    let format = upload_format(&headers, &mut pairs)?;
    // Parameters first: a typo or an impossible size is refused before the upload.
    let options = ImportOptions::from_pairs(format, &pairs)
        .map_err(|e| ApiError(Problem::invalid(vec![e])))?;
    let max_cells = state.service.config().max_cells;
    if format == Format::F32 {
        precheck_raw(&options, &headers, max_cells)?;
    }
    let body =
        read_body_limited(body, state.max_terrain_body_bytes, "max_terrain_body_bytes").await?;
    let svc = state.service.clone();
    let (info, created) = blocking(move || match format {
        Format::Json => {
            let spec = crate::terrain::TerrainSpec::from_upload(&body)?;
            svc.add_terrain(&owner.0, &spec)
        }
        f => svc.add_terrain_file(&owner.0, f, &body, &options),
    })
    .await?;
    let status = if created {
        StatusCode::CREATED
    } else {
        StatusCode::OK
    };
    let location = format!("/v1/terrains/{}", info.id);
    let mut res = (status, Json(info)).into_response();
    res.headers_mut().insert(
        header::LOCATION,
        HeaderValue::from_str(&location).expect("a hex id is a valid header"),
    );
    Ok(res)
}

/// Describe a stored terrain: size, extent, heights, slope histogram, step and
/// roughness summaries, and the share traversable at the default limits.
#[utoipa::path(get, path = "/v1/terrains/{id}", tag = "terrains",
    params(("id" = String, Path, description = "Terrain id")),
    responses(
        (status = 200, body = TerrainInfo),
        (status = 401, description = "Missing or wrong API key", body = Problem, content_type = "application/problem+json"),
        (status = 404, body = Problem, content_type = "application/problem+json")),
    security(("bearer" = [])))]
pub async fn get_terrain(
    State(state): State<AppState>,
    Extension(owner): Extension<Owner>,
    Path(id): Path<String>,
) -> ApiResult<Json<TerrainInfo>> {
    let svc = state.service.clone();
    blocking(move || svc.terrain_info(&owner.0, &id))
        .await
        .map(Json)
}

/// Delete a stored terrain (from memory and the data directory). Jobs already
/// running on it finish on their copy.
#[utoipa::path(delete, path = "/v1/terrains/{id}", tag = "terrains",
    params(("id" = String, Path, description = "Terrain id")),
    responses(
        (status = 204, description = "Deleted"),
        (status = 401, description = "Missing or wrong API key", body = Problem, content_type = "application/problem+json"),
        (status = 404, body = Problem, content_type = "application/problem+json")),
    security(("bearer" = [])))]
pub async fn delete_terrain(
    State(state): State<AppState>,
    Extension(owner): Extension<Owner>,
    Path(id): Path<String>,
) -> ApiResult<StatusCode> {
    let svc = state.service.clone();
    blocking(move || svc.delete_terrain(&owner.0, &id)).await?;
    Ok(StatusCode::NO_CONTENT)
}
