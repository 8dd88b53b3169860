//! `/v1/terrains/{id}/layers/{name}`: download a terrain's built-in layers, and
//! upload, download and delete the hazard and cost layers an operator lays on it.

use super::terrains::{query_pairs, upload_format};
use super::{blocking, closed_value, read_body_limited};
use crate::api::auth::Owner;
use crate::api::error::{ApiError, ApiResult};
use crate::api::state::AppState;
use crate::field::FieldError;
use crate::jobs::Problem;
use crate::jobs::layer_info::LayerInfo;
use crate::jobs::service::{LayerOptions, RESERVED_LAYER_NAMES};
use crate::terrain::io;
use crate::terrain::layers::{check_window, roughness};
use axum::Json;
use axum::body::Body;
use axum::extract::{Extension, Path, State};
use axum::http::{HeaderMap, HeaderName, HeaderValue, StatusCode, Uri, header};
use axum::response::{IntoResponse, Response};

/// The forms a layer is downloaded in (`tif` and `tiff` name `geotiff` too).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum LayerFormat {
    F32,
    Asc,
    #[serde(alias = "tif", alias = "tiff")]
    GeoTiff,
}

/// Download one layer of a stored terrain.
///
/// Built-in layers (`height`, `slope`, `step`, `roughness`, `normals`) or one the
/// caller uploaded. `format=f32` (default): little-endian f32, row 0 = south first,
/// NaN where undefined (or blocked), three values (nx, ny, nz) per cell for
/// `normals`; the shape is in the `X-Terrain-*` headers, and the file reads back
/// with `POST /v1/terrains` (or `PUT` here) as `application/octet-stream`.
/// `format=geotiff`: a float32 GeoTIFF with the terrain's transform and CRS, which
/// GIS tools lay over the source DEM (not for normals). `format=asc`: an ESRI ASCII
/// grid (not for normals), undefined cells as NODATA_VALUE -9999. `slope` is in
/// degrees, `height`, `step` and `roughness` in metres; `window` recomputes
/// roughness over another odd window.
#[utoipa::path(get, path = "/v1/terrains/{id}/layers/{layer}", tag = "terrains",
    params(
        ("id" = String, Path, description = "Terrain id"),
        ("layer" = String, Path, description = "height | slope | step | roughness | normals, or the name of an uploaded layer"),
        ("format" = Option<LayerFormat>, Query, description = "f32 (default), asc, or geotiff (float32, DEFLATE, with the terrain's georeference and CRS as GeoKeys; not for normals)"),
        ("window" = Option<usize>, Query, description = "Roughness window in cells: odd, 3..=31 (default 3)")),
    responses(
        (status = 200, description = "The layer", content(("application/octet-stream"), ("application/x-esri-ascii-grid"), ("image/tiff")),
            headers(
                ("X-Terrain-Rows" = usize), ("X-Terrain-Cols" = usize), ("X-Terrain-Cell-Size" = f64),
                ("X-Terrain-X0" = f64), ("X-Terrain-Y0" = f64),
                ("X-Terrain-Bands" = usize, description = "Values per cell: 3 for normals, else 1"))),
        (status = 404, description = "Unknown terrain or layer", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "Missing or wrong API key", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Bad format or window", body = Problem, content_type = "application/problem+json")),
    security(("bearer" = [])))]
pub async fn get_layer(
    State(state): State<AppState>,
    Extension(owner): Extension<Owner>,
    Path((id, layer)): Path<(String, String)>,
    uri: Uri,
) -> ApiResult<Response> {
    let built_in = RESERVED_LAYER_NAMES.contains(&layer.as_str());
    let mut kind = LayerFormat::F32;
    let mut window = None;
    for (k, v) in query_pairs(&uri)? {
        match k.as_str() {
            "format" => kind = closed_value("format", &v, "f32, asc, geotiff")?,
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
        let uploaded = match built_in {
            true => None,
            false => Some(svc.uploaded_layer(&owner.0, &id, &layer_name)?),
        };
        let g = &t.grid;
        let l = &t.layers;
        let recomputed;
        let values: Box<dyn Iterator<Item = f64> + '_> = match (layer_name.as_str(), &uploaded) {
            (_, Some(u)) => Box::new(u.values.iter().map(|&v| f64::from(v))),
            ("height", _) => Box::new(g.heights().iter().copied()),
            ("slope", _) => Box::new((0..g.len()).map(|i| l.slope_deg(i))),
            ("step", _) => Box::new(l.step_m(g).iter().map(|&v| f64::from(v))),
            ("roughness", _) => match window {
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
            HeaderValue::from_str(&v).expect("numbers, hex ids and layer names are valid headers"),
        );
    }
    Ok(res)
}

/// Upload a hazard or cost layer for a stored terrain.
///
/// The body is a raster in any terrain format, named by the `format` parameter or
/// else by `Content-Type` (as for `POST /v1/terrains`): a GeoTIFF of any
/// resolution, extent and CRS (reprojected and resampled onto the terrain's cells:
/// each cell centre is carried into the layer's CRS and sampled there), an ESRI
/// ASCII grid (in the terrain's frame), a 16-bit PNG or raw f32 (on the terrain's
/// grid unless `rows`, `cols`, `cell_size`, `x0`, `y0` say otherwise). Values are
/// >= 0; NaN (or a file's nodata) blocks the cell wherever the layer is weighted.
/// `cost.layers: [{"name", "weight", "impassable_above"}]` then names it. A layer
/// belongs to the caller, is listed in `GET /v1/terrains/{id}`, replaced by another
/// `PUT`, and deleted with the terrain.
#[utoipa::path(put, path = "/v1/terrains/{id}/layers/{layer}", tag = "terrains",
    params(
        ("id" = String, Path, description = "Terrain id"),
        ("layer" = String, Path, description = "Layer name: 1 to 64 of a-z, 0-9, _ and -, not a built-in layer's"),
        ("format" = Option<crate::terrain::io::FileFormat>, Query, description = "The file's format, whatever its Content-Type says (a generated client sends every file as application/octet-stream); without it, the Content-Type names it"),
        ("resample" = Option<crate::terrain::io::Resample>, Query, description = "`bilinear` (default) or `nearest` (for class maps), where the upload is not on the terrain's grid"),
        ("outside" = Option<String>, Query, description = "Value of cells the upload does not cover: `nan` (default: blocked where weighted) or a number >= 0"),
        ("crs" = Option<String>, Query, description = "The upload's CRS, overriding a GeoTIFF's keys (EPSG, IAU, PROJ or WKT)"),
        ("rows" = Option<usize>, Query, description = "Raw f32: rows (default the terrain's)"),
        ("cols" = Option<usize>, Query, description = "Raw f32: columns (default the terrain's)"),
        ("cell_size" = Option<f64>, Query, description = "PNG, raw f32, unplaced GeoTIFF: pixel size (default the terrain's cell)"),
        ("x0" = Option<f64>, Query, description = "PNG, raw f32: x of the south-west pixel centre (default the terrain's)"),
        ("y0" = Option<f64>, Query, description = "PNG, raw f32: y of the south-west pixel centre (default the terrain's)"),
        ("z_scale" = Option<f64>, Query, description = "PNG: value per grey level (default 1)"),
        ("z_offset" = Option<f64>, Query, description = "PNG: value of grey level 0 (default 0)"),
        ("nodata" = Option<f64>, Query, description = "PNG: grey level, raw f32: value, that means NaN (blocked)")),
    request_body(description = "The layer raster, in the format `format` names (or else its Content-Type: image/tiff, image/png, text/plain or application/x-esri-ascii-grid; application/octet-stream is raw f32)", content(
        ("application/octet-stream"))),
    responses(
        (status = 201, description = "Created", body = LayerInfo),
        (status = 200, description = "Replaced", body = LayerInfo),
        (status = 400, description = "Malformed or truncated file", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "Missing or wrong API key", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "Unknown terrain", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Over max_terrain_body_bytes or max_cells", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Not a raster format", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Bad name, negative values, no overlap with the terrain, too many layers", body = Problem, content_type = "application/problem+json")),
    security(("bearer" = [])))]
pub async fn put_layer(
    State(state): State<AppState>,
    Extension(owner): Extension<Owner>,
    Path((id, layer)): Path<(String, String)>,
    headers: HeaderMap,
    uri: Uri,
    body: Body,
) -> ApiResult<Response> {
    let mut pairs = query_pairs(&uri)?;
    let format = upload_format(&headers, &mut pairs)?;
    crate::jobs::service::check_layer_name(&layer)
        .map_err(|e| ApiError(Problem::invalid(vec![e])))?;
    let options = LayerOptions::from_pairs(format, &pairs)
        .map_err(|e| ApiError(Problem::invalid(vec![e])))?;
    let body =
        read_body_limited(body, state.max_terrain_body_bytes, "max_terrain_body_bytes").await?;
    let svc = state.service.clone();
    let (info, created) =
        blocking(move || svc.put_layer(&owner.0, &id, &layer, format, &body, &options)).await?;
    let status = if created {
        StatusCode::CREATED
    } else {
        StatusCode::OK
    };
    Ok((status, Json(info)).into_response())
}

/// Delete an uploaded layer.
#[utoipa::path(delete, path = "/v1/terrains/{id}/layers/{layer}", tag = "terrains",
    params(
        ("id" = String, Path, description = "Terrain id"),
        ("layer" = String, Path, description = "Uploaded layer name")),
    responses(
        (status = 204, description = "Deleted"),
        (status = 401, description = "Missing or wrong API key", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "Unknown terrain or layer", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "A built-in layer, which cannot be deleted", body = Problem, content_type = "application/problem+json")),
    security(("bearer" = [])))]
pub async fn delete_layer(
    State(state): State<AppState>,
    Extension(owner): Extension<Owner>,
    Path((id, layer)): Path<(String, String)>,
) -> ApiResult<StatusCode> {
    crate::jobs::service::check_layer_name(&layer)
        .map_err(|e| ApiError(Problem::invalid(vec![e])))?;
    let svc = state.service.clone();
    blocking(move || svc.delete_layer(&owner.0, &id, &layer)).await?;
    Ok(StatusCode::NO_CONTENT)
}
