//! A bound on requests in flight (`--max-concurrent-requests`). Each request holds
//! a permit until its response body has been sent, not merely built, so the memory
//! held by responses still on their way out is bounded too: a burst of thousands of
//! result fetches once took the server to 2 GB. Past the bound the answer is 429
//! problem+json with `Retry-After`, at once, rather than a queue. Health, readiness
//! and metrics are exempt: a saturated server must still say how it is.

use super::error::ApiError;
use super::state::AppState;
use crate::jobs::Problem;
use axum::body::Body;
use axum::extract::{Request, State};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use http_body::{Body as HttpBody, Frame, SizeHint};
use std::pin::Pin;
use std::task::{Context, Poll};
use tokio::sync::OwnedSemaphorePermit;

/// Paths that never count against the bound.
const EXEMPT: [&str; 3] = ["/healthz", "/readyz", "/metrics"];

pub async fn concurrency(State(state): State<AppState>, req: Request, next: Next) -> Response {
    if EXEMPT.contains(&req.uri().path()) {
        return next.run(req).await;
    }
    let Ok(permit) = state.in_flight.clone().try_acquire_owned() else {
        let p = Problem {
            retry_after_s: Some(1),
            ..Problem::new(
                "too-many-requests",
                "Too many requests in flight",
                429,
                format!(
                    "{} requests are already being served (max_concurrent_requests); retry after 1 s",
                    state.max_concurrent_requests
                ),
            )
        };
        return ApiError(p).into_response();
    };
    let res = next.run(req).await;
    res.map(|body| {
        Body::new(Held {
            body,
            _permit: permit,
        })
    })
}

/// A response body that keeps its request's permit until it is dropped (sent, or
/// abandoned by a client that went away).
struct Held {
    body: Body,
    _permit: OwnedSemaphorePermit,
}

impl HttpBody for Held {
    type Data = <Body as HttpBody>::Data;
    type Error = <Body as HttpBody>::Error;

    fn poll_frame(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
    ) -> Poll<Option<Result<Frame<Self::Data>, Self::Error>>> {
        Pin::new(&mut self.get_mut().body).poll_frame(cx)
    }

    fn is_end_stream(&self) -> bool {
        self.body.is_end_stream()
    }

    fn size_hint(&self) -> SizeHint {
        self.body.size_hint()
    }
}
