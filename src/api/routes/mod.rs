//! One controller per resource.

pub mod benchmarks;
pub mod console;
pub mod downloads;
pub mod health;
pub mod jobs;
pub mod layers;
pub mod metrics;
pub mod reach;
pub mod results;
pub mod simulate;
pub mod terrains;
pub mod validate;

use crate::api::error::{ApiError, ApiResult};
use crate::jobs::Problem;
use axum::extract::{FromRequestParts, Query};
use axum::http::request::Parts;
use axum::http::{HeaderMap, header};
use serde::de::DeserializeOwned;

/// A query value of one of a closed set (a serde enum, as the OpenAPI document
/// lists it), or a 422 naming `field` and what it takes.
pub fn closed_value<T: DeserializeOwned>(field: &str, v: &str, takes: &str) -> ApiResult<T> {
    serde_json::from_value(serde_json::Value::String(v.to_string())).map_err(|_| {
        ApiError(Problem::invalid(vec![crate::field::FieldError::new(
            field,
            format!("`{v}` is not one of {takes}"),
        )]))
    })
}

/// The query string as `T`, like axum's `Query`, but a string that does not decode
/// (a bad number, a parameter given twice) is a problem+json 422 naming the
/// parameter instead of a plain-text 400.
pub struct Params<T>(pub T);

impl<T: DeserializeOwned, S: Send + Sync> FromRequestParts<S> for Params<T> {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, _: &S) -> Result<Self, ApiError> {
        let Query(q) = Query::<T>::try_from_uri(&parts.uri).map_err(|e| {
            let text = e.body_text();
            let field = text
                .split('`')
                .nth(1)
                .filter(|_| text.contains("field"))
                .unwrap_or("query")
                .to_string();
            ApiError(Problem::invalid(vec![crate::field::FieldError::new(
                field, text,
            )]))
        })?;
        Ok(Params(q))
    }
}

/// Requires a JSON body (415 otherwise): a curl without `-H` sends a form type.
pub fn require_json(headers: &HeaderMap) -> ApiResult<()> {
    let ct = headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .unwrap_or("");
    let essence = ct
        .split(';')
        .next()
        .unwrap_or("")
        .trim()
        .to_ascii_lowercase();
    if essence == "application/json" || essence.ends_with("+json") {
        Ok(())
    } else {
        Err(ApiError(Problem::new(
            "unsupported-media-type",
            "Unsupported media type",
            415,
            format!("Content-Type must be application/json (got {:?})", ct),
        )))
    }
}

/// A JSON request body decoded by `decode`: read under the body limit, required
/// to be JSON, every decode error a problem naming its field (400 syntax, 422 values).
pub async fn json_body<T>(
    state: &crate::api::state::AppState,
    headers: &HeaderMap,
    body: axum::body::Body,
    decode: impl FnOnce(&[u8]) -> Result<T, crate::jobs::DecodeError>,
) -> ApiResult<T> {
    let body = read_body(state, body).await?;
    require_json(headers)?;
    decode(&body).map_err(|e| {
        ApiError(match e {
            crate::jobs::DecodeError::Syntax(f) => Problem::malformed(f),
            crate::jobs::DecodeError::Invalid(errs) => Problem::invalid(errs),
        })
    })
}

/// Runs blocking work (terrain generation, layers) off the async runtime.
pub async fn blocking<T: Send + 'static>(
    f: impl FnOnce() -> Result<T, Problem> + Send + 'static,
) -> ApiResult<T> {
    tokio::task::spawn_blocking(f)
        .await
        .map_err(|e| ApiError(Problem::internal(format!("worker task failed: {e}"))))?
        .map_err(ApiError)
}

/// Reads a whole body up to the configured limit: over it is a 413, a body that
/// drips slower than `--body-timeout-ms` a 408, any other read failure a 400.
pub async fn read_body(
    state: &crate::api::state::AppState,
    body: axum::body::Body,
) -> ApiResult<axum::body::Bytes> {
    read_body_limited(body, state.max_body_bytes, "max_body_bytes").await
}

/// Reads a whole body up to `limit` bytes (named `setting` in the 413 problem).
pub async fn read_body_limited(
    body: axum::body::Body,
    limit: usize,
    setting: &str,
) -> ApiResult<axum::body::Bytes> {
    axum::body::to_bytes(body, limit).await.map_err(|e| {
        let mut timed_out = false;
        let mut source: Option<&(dyn std::error::Error + 'static)> = std::error::Error::source(&e);
        while let Some(s) = source {
            timed_out |= s.is::<tower_http::timeout::TimeoutError>();
            source = s.source();
        }
        let text = e.to_string();
        ApiError(if timed_out {
            Problem::new(
                "body-timeout",
                "The request body arrived too slowly",
                408,
                format!("the body was not received within the body timeout ({text})"),
            )
        } else if text.contains("length limit") {
            Problem::new(
                "payload-too-large",
                "The request body is too large",
                413,
                format!("the body exceeds {setting} = {limit} bytes"),
            )
        } else {
            Problem::new(
                "unreadable-body",
                "The request body could not be read",
                400,
                text,
            )
        })
    })
}
