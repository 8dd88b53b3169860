//! `/v1/terrains`: store a terrain once (from any file a ground station holds, or a
//! generator), describe it, download its layers, delete it.

use super::{blocking, read_body_limited};
use crate::api::auth::Owner;
use crate::api::error::{ApiError, ApiResult};
use crate::api::state::AppState;
use crate::field::FieldError;
use crate::jobs::Problem;
use crate::jobs::terrains::TerrainInfo;
use crate::terrain::io::{self, Format, ImportOptions};
use crate::terrain::layers::{check_window, roughness};
use axum::Json;
use axum::body::Body;
use axum::extract::{Extension, Path, Query, State};
use axum::http::{HeaderMap, HeaderName, HeaderValue, StatusCode, Uri, header};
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

fn query_pairs(uri: &Uri) -> ApiResult<Vec<(String, String)>> {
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
/// The body's `Content-Type` picks the format: a JSON grid or generator, an ESRI
/// ASCII grid, a single-band GeoTIFF, a 16-bit greyscale PNG (with `cell_size`,
/// `z_scale`, `z_offset`) or raw little-endian f32 with row 0 = south first (with
/// `rows`, `cols`, `cell_size`). Every format ends in the same orientation. The id
/// is derived from the content: the same terrain again gives the same id (201 the
/// first time, 200 after). A header that declares more cells than the limit is
/// refused before the data is decoded.
#[utoipa::path(post, path = "/v1/terrains", tag = "terrains",
    params(
        ("cell_size" = Option<f64>, Query, description = "Metres per cell (PNG, raw f32; GeoTIFF without georeferencing; with `resample`, the target cell)"),
        ("resample" = Option<String>, Query, description = "GeoTIFF: `bilinear` or `nearest` resamples to square cells of `cell_size` (default: the smaller pixel side); without it, non-square pixels are refused (422)"),
        ("rows" = Option<usize>, Query, description = "Raw f32: rows"),
        ("cols" = Option<usize>, Query, description = "Raw f32: columns"),
        ("z_scale" = Option<f64>, Query, description = "PNG: metres per grey level (default 1)"),
        ("z_offset" = Option<f64>, Query, description = "PNG: height of grey level 0 (default 0)"),
        ("nodata" = Option<f64>, Query, description = "PNG: grey level, raw f32: height, that means missing"),
        ("x0" = Option<f64>, Query, description = "x of the south-west cell centre (default 0)"),
        ("y0" = Option<f64>, Query, description = "y of the south-west cell centre (default 0)"),
        ("crs" = Option<String>, Query, description = "Coordinate system of x/y: `EPSG:n`, an IAU code (`IAU_2015:49910`), a PROJ string or WKT (an ESRI .prj); overrides a GeoTIFF's GeoKeys. Geographic systems (degrees) are resampled onto a local transverse Mercator in metres")),
    request_body(description = "The terrain, in the format its Content-Type names", content(
        (crate::terrain::TerrainSpec = "application/json"),
        ("text/plain"),
        ("application/x-esri-ascii-grid"),
        ("image/tiff"),
        ("image/png"),
        ("application/octet-stream"))),
    responses(
        (status = 201, body = TerrainInfo, headers(("Location" = String))),
        (status = 200, description = "Already stored", body = TerrainInfo, headers(("Location" = String))),
        (status = 400, description = "Malformed or truncated file", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "Missing or wrong API key", body = Problem, content_type = "application/problem+json"),
        (status = 408, description = "Body too slow", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Over max_terrain_body_bytes or max_cells", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Not a terrain format, or a variant not read (several bands, ...)", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Unusable values or geometry (rotated, non-square, inf, bad parameter)", body = Problem, content_type = "application/problem+json")))]
pub async fn create_terrain(
    State(state): State<AppState>,
    Extension(owner): Extension<Owner>,
    headers: HeaderMap,
    uri: Uri,
    body: Body,
) -> ApiResult<Response> {
    let ct = headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .unwrap_or("");
    let format = Format::from_media_type(ct).ok_or_else(|| unsupported_type(ct))?;
    // Parameters first: a typo or an impossible size is refused before the upload.
    let options = ImportOptions::from_pairs(format, &query_pairs(&uri)?)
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
    responses((status = 200, body = TerrainInfo), (status = 404, body = Problem, content_type = "application/problem+json")))]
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
    responses((status = 204, description = "Deleted"), (status = 404, body = Problem, content_type = "application/problem+json")))]
pub async fn delete_terrain(
    State(state): State<AppState>,
    Extension(owner): Extension<Owner>,
    Path(id): Path<String>,
) -> ApiResult<StatusCode> {
    let svc = state.service.clone();
    blocking(move || svc.delete_terrain(&owner.0, &id)).await?;
    Ok(StatusCode::NO_CONTENT)
}

/// The layers a terrain has, by URL name.
const LAYERS: [&str; 5] = ["height", "slope", "step", "roughness", "normals"];

/// Download one layer of a stored terrain.
///
/// The forms a layer is downloaded in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum LayerFormat {
    F32,
    Asc,
    GeoTiff,
}

/// `format=f32` (default): little-endian f32, row 0 = south first, NaN where
/// undefined, three values (nx, ny, nz) per cell for `normals`; the shape is in the
/// `X-Terrain-*` headers, and the file reads back with `POST /v1/terrains` as
/// `application/octet-stream`. `format=geotiff`: a float32 GeoTIFF with the
/// terrain's transform and CRS, which GIS tools lay over the source DEM (not for
/// normals). `format=asc`: an ESRI ASCII grid (not for normals),
/// undefined cells as NODATA_VALUE -9999. `slope` is in degrees, `height`, `step`
/// and `roughness` in metres; `window` recomputes roughness over another odd window.
#[utoipa::path(get, path = "/v1/terrains/{id}/layers/{layer}", tag = "terrains",
    params(
        ("id" = String, Path, description = "Terrain id"),
        ("layer" = String, Path, description = "height | slope | step | roughness | normals"),
        ("format" = Option<String>, Query, description = "f32 (default), asc, or geotiff (float32, DEFLATE, with the terrain's georeference and CRS as GeoKeys; not for normals)"),
        ("window" = Option<usize>, Query, description = "Roughness window in cells: odd, 3..=31 (default 3)")),
    responses(
        (status = 200, description = "The layer", content(("application/octet-stream"), ("application/x-esri-ascii-grid"), ("image/tiff")),
            headers(
                ("X-Terrain-Rows" = usize), ("X-Terrain-Cols" = usize), ("X-Terrain-Cell-Size" = f64),
                ("X-Terrain-X0" = f64), ("X-Terrain-Y0" = f64),
                ("X-Terrain-Bands" = usize, description = "Values per cell: 3 for normals, else 1"))),
        (status = 404, description = "Unknown terrain or layer", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Bad format or window", body = Problem, content_type = "application/problem+json")))]
pub async fn get_layer(
    State(state): State<AppState>,
    Extension(owner): Extension<Owner>,
    Path((id, layer)): Path<(String, String)>,
    uri: Uri,
) -> ApiResult<Response> {
    if !LAYERS.contains(&layer.as_str()) {
        return Err(ApiError(Problem::new(
            "not-found",
            "Not found",
            404,
            format!("no layer {layer:?}; layers are {LAYERS:?}"),
        )));
    }
    let mut kind = LayerFormat::F32;
    let mut window = None;
    for (k, v) in query_pairs(&uri)? {
        match k.as_str() {
            "format" => match v.as_str() {
                "f32" => kind = LayerFormat::F32,
                "asc" => kind = LayerFormat::Asc,
                "geotiff" | "tif" | "tiff" => kind = LayerFormat::GeoTiff,
                _ => {
                    return Err(ApiError(Problem::invalid(vec![FieldError::new(
                        "format",
                        format!("`{v}` is not a layer format; use f32, asc or geotiff"),
                    )])));
                }
            },
            "window" if layer == "roughness" => {
                let w = v
                    .parse::<usize>()
                    .map_err(|_| format!("`{v}` is not a whole number"))
                    .and_then(check_window)
                    .map_err(|m| ApiError(Problem::invalid(vec![FieldError::new("window", m)])))?;
                window = Some(w);
            }
            _ => {
                return Err(ApiError(Problem::invalid(vec![FieldError::new(
                    k.as_str(),
                    "unknown query parameter, expected format (and window for roughness)",
                )])));
            }
        }
    }
    if kind != LayerFormat::F32 && layer == "normals" {
        return Err(ApiError(Problem::invalid(vec![FieldError::new(
            "format",
            "normals have three components per cell, which an ASCII grid or a one-band GeoTIFF cannot hold; use format=f32",
        )])));
    }
    let svc = state.service.clone();
    let layer_name = layer.clone();
    let (bytes, t) = blocking(move || {
        let t = svc.stored_terrain(&owner.0, &id)?;
        let g = &t.grid;
        let l = &t.layers;
        let recomputed;
        let values: Box<dyn Iterator<Item = f64> + '_> = match layer_name.as_str() {
            "height" => Box::new(g.heights().iter().copied()),
            "slope" => Box::new((0..g.len()).map(|i| l.slope_deg(i))),
            "step" => Box::new(l.step_m(g).iter().map(|&v| f64::from(v))),
            "roughness" => match window {
                Some(w) if w != l.roughness_window => {
                    recomputed = roughness(g, w);
                    Box::new(recomputed.iter().map(|&v| f64::from(v)))
                }
                _ => Box::new(l.roughness_m(g).iter().map(|&v| f64::from(v))),
            },
            _ => Box::new(l.normals().flatten()),
        };
        let bytes = match kind {
            LayerFormat::Asc => {
                let values: Vec<f64> = values.collect();
                io::asc::write(
                    g.rows(),
                    g.cols(),
                    g.cell_size(),
                    g.origin(),
                    &values,
                    -9999.0,
                )
                .into_bytes()
            }
            LayerFormat::GeoTiff => {
                let values: Vec<f64> = values.collect();
                io::geotiff_write::write(
                    g.rows(),
                    g.cols(),
                    g.cell_size(),
                    g.origin(),
                    &values,
                    g.crs(),
                )
                .map_err(|m| Problem::invalid(vec![FieldError::new("format", m)]))?
            }
            LayerFormat::F32 => io::f32::write(values),
        };
        Ok((bytes, t))
    })
    .await?;
    let g = &t.grid;
    let mut res = Response::new(Body::from(bytes));
    let h = res.headers_mut();
    let (content_type, ext) = match kind {
        LayerFormat::Asc => ("application/x-esri-ascii-grid", "asc"),
        LayerFormat::GeoTiff => ("image/tiff; application=geotiff", "tif"),
        LayerFormat::F32 => ("application/octet-stream", "f32"),
    };
    h.insert(header::CONTENT_TYPE, HeaderValue::from_static(content_type));
    let file = format!("attachment; filename=\"{}-{layer}.{ext}\"", t.id);
    let meta = [
        ("x-terrain-rows", g.rows().to_string()),
        ("x-terrain-cols", g.cols().to_string()),
        ("x-terrain-cell-size", format!("{:?}", g.cell_size())),
        ("x-terrain-x0", format!("{:?}", g.origin()[0])),
        ("x-terrain-y0", format!("{:?}", g.origin()[1])),
        (
            "x-terrain-bands",
            if layer == "normals" { "3" } else { "1" }.to_string(),
        ),
        ("content-disposition", file),
    ];
    for (k, v) in meta {
        h.insert(
            HeaderName::from_static(k),
            HeaderValue::from_str(&v).expect("numbers and hex ids are valid headers"),
        );
    }
    Ok(res)
}
