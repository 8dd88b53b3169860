//! The operator console: a page and its plain ES modules, compiled into the binary
//! (`src/api/console/`) so a fresh server serves it offline, with nothing fetched
//! from anywhere but itself. Outside `/v1` and the OpenAPI document: it is a client
//! of the API, not part of it, and the page itself needs no key (it asks the
//! operator for one and sends it on its own calls).

use axum::Router;
use axum::http::{HeaderName, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;

/// What the page may load: its own assets and API, plus `blob:` for the maps and
/// downloads it fetches with the key and hands to `<img>` and `<a download>`.
pub const CONTENT_SECURITY_POLICY: &str = "default-src 'none'; script-src 'self'; \
    style-src 'self'; img-src 'self' blob:; connect-src 'self'; base-uri 'none'; \
    form-action 'none'; frame-ancestors 'none'";

/// Each asset: its URL path, its bytes and its media type.
const ASSETS: &[(&str, &str, &str)] = &[
    (
        "/",
        include_str!("../console/index.html"),
        "text/html; charset=utf-8",
    ),
    (
        "/console/console.css",
        include_str!("../console/console.css"),
        "text/css; charset=utf-8",
    ),
    (
        "/console/console.js",
        include_str!("../console/console.js"),
        "text/javascript; charset=utf-8",
    ),
    (
        "/console/api.js",
        include_str!("../console/api.js"),
        "text/javascript; charset=utf-8",
    ),
    (
        "/console/map.js",
        include_str!("../console/map.js"),
        "text/javascript; charset=utf-8",
    ),
    (
        "/console/results.js",
        include_str!("../console/results.js"),
        "text/javascript; charset=utf-8",
    ),
];

fn asset(body: &'static str, content_type: &'static str) -> Response {
    let mut res = body.into_response();
    let h = res.headers_mut();
    h.insert(header::CONTENT_TYPE, HeaderValue::from_static(content_type));
    h.insert(
        header::CONTENT_SECURITY_POLICY,
        HeaderValue::from_static(CONTENT_SECURITY_POLICY),
    );
    h.insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    h.insert(
        header::REFERRER_POLICY,
        HeaderValue::from_static("no-referrer"),
    );
    // Revalidate each load: a newer binary's page must not meet an older cached script.
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    h.insert(
        HeaderName::from_static("cross-origin-opener-policy"),
        HeaderValue::from_static("same-origin"),
    );
    res
}

/// The console's routes, for any router state. `/favicon.ico`, which browsers ask
/// for unbidden, is an empty 204 rather than a problem+json 404 in their console.
pub fn router<S: Clone + Send + Sync + 'static>() -> Router<S> {
    ASSETS
        .iter()
        .fold(Router::new(), |r, &(path, body, content_type)| {
            r.route(path, get(move || async move { asset(body, content_type) }))
        })
        .route("/favicon.ico", get(|| async { StatusCode::NO_CONTENT }))
}
