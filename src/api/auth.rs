//! Optional API keys: `Authorization: Bearer <key>`. With keys configured, every
//! `/v1` request needs one and a key sees only its own jobs (another key's job is a
//! 404, not a 403, so ids cannot be probed); without keys the service is open and
//! says so at start.

use super::error::ApiError;
use crate::jobs::{ANONYMOUS, Problem};
use axum::extract::{Request, State};
use axum::http::{HeaderValue, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use sha2::{Digest, Sha256};
use std::collections::HashMap;
use std::sync::Arc;

/// Who is asking: the key's name, or `anonymous` when the service is open.
#[derive(Debug, Clone)]
pub struct Owner(pub String);

/// Keys by their SHA-256, so a key is never kept or compared in the clear.
#[derive(Debug, Clone, Default)]
pub struct ApiKeys(Arc<HashMap<[u8; 32], String>>);

impl ApiKeys {
    /// Parses `name:key` or bare `key` entries (one per line or comma-separated);
    /// a bare key is named by the first 8 hex digits of its hash.
    pub fn parse(text: &str) -> Self {
        let mut map = HashMap::new();
        for entry in text
            .split([',', '\n'])
            .map(str::trim)
            .filter(|e| !e.is_empty() && !e.starts_with('#'))
        {
            let (name, key) = match entry.split_once(':') {
                Some((n, k)) => (n.trim().to_string(), k.trim()),
                None => (String::new(), entry),
            };
            let digest: [u8; 32] = Sha256::digest(key.as_bytes()).into();
            let name = if name.is_empty() {
                format!("key-{}", &hex::encode(digest)[..8])
            } else {
                name
            };
            map.insert(digest, name);
        }
        Self(Arc::new(map))
    }

    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    pub fn len(&self) -> usize {
        self.0.len()
    }

    fn owner_of(&self, key: &str) -> Option<&String> {
        let digest: [u8; 32] = Sha256::digest(key.as_bytes()).into();
        self.0.get(&digest)
    }
}

fn unauthorized(detail: &str) -> Response {
    let mut res =
        ApiError(Problem::new("unauthorized", "Unauthorized", 401, detail)).into_response();
    res.headers_mut().insert(
        header::WWW_AUTHENTICATE,
        HeaderValue::from_static("Bearer realm=\"rover-planner\""),
    );
    res
}

/// Resolves the caller into an [`Owner`] extension, or answers 401.
pub async fn authenticate(State(keys): State<ApiKeys>, mut req: Request, next: Next) -> Response {
    let owner = if keys.is_empty() {
        ANONYMOUS.to_string()
    } else {
        let Some(value) = req
            .headers()
            .get(header::AUTHORIZATION)
            .and_then(|v| v.to_str().ok())
        else {
            return unauthorized("this service needs an API key: send Authorization: Bearer <key>");
        };
        let Some(key) = value.strip_prefix("Bearer ").map(str::trim) else {
            return unauthorized("the Authorization header must be `Bearer <key>`");
        };
        match keys.owner_of(key) {
            Some(name) => name.clone(),
            None => return unauthorized("the API key is not valid"),
        }
    };
    req.extensions_mut().insert(Owner(owner));
    next.run(req).await
}
