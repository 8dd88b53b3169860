//! `/v1/terrains`: store a terrain once, plan on it many times.

use super::{blocking, read_body, require_json};
use crate::api::AppState;
use crate::api::error::{ApiError, ApiResult};
use crate::field;
use crate::jobs::Problem;
use crate::jobs::terrains::TerrainInfo;
use crate::terrain::TerrainSpec;
use axum::Json;
use axum::body::Body;
use axum::extract::{Path, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};

/// Store a terrain (a JSON grid or a generator description).
///
/// The id is derived from the content: uploading the same terrain again returns the
/// same id (201 the first time, 200 after).
#[utoipa::path(post, path = "/v1/terrains", tag = "terrains",
    request_body(content = TerrainSpec, content_type = "application/json"),
    responses(
        (status = 201, body = TerrainInfo, headers(("Location" = String))),
        (status = 200, description = "Already stored", body = TerrainInfo),
        (status = 400, body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "Missing or wrong API key", body = Problem, content_type = "application/problem+json"),
        (status = 408, description = "Body too slow", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body too large", body = Problem, content_type = "application/problem+json"),
        (status = 415, body = Problem, content_type = "application/problem+json"),
        (status = 422, body = Problem, content_type = "application/problem+json")))]
pub async fn create_terrain(
    State(state): State<AppState>,
    headers: HeaderMap,
    body: Body,
) -> ApiResult<Response> {
    let body = read_body(&state, body).await?;
    require_json(&headers)?;
    let value: serde_json::Value =
        field::from_slice(&body).map_err(|e| ApiError(Problem::malformed(e)))?;
    let spec = TerrainSpec::from_value(value).map_err(|e| ApiError(Problem::invalid(vec![e])))?;
    if let TerrainSpec::Stored(_) = spec {
        return Err(ApiError(Problem::invalid(vec![
            crate::field::FieldError::new(
                "id",
                "a terrain upload is a grid or a generator, not a reference to a stored terrain",
            ),
        ])));
    }
    let svc = state.service.clone();
    let (info, created) = blocking(move || svc.add_terrain(&spec)).await?;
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

/// Describe a stored terrain.
#[utoipa::path(get, path = "/v1/terrains/{id}", tag = "terrains",
    params(("id" = String, Path, description = "Terrain id")),
    responses((status = 200, body = TerrainInfo), (status = 404, body = Problem, content_type = "application/problem+json")))]
pub async fn get_terrain(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> ApiResult<Json<TerrainInfo>> {
    state
        .service
        .terrain(&id)
        .map(Json)
        .ok_or_else(|| ApiError(Problem::not_found("terrain", &id)))
}
