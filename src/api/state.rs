//! [`AppState`], what every handler and middleware gets: in a file of its own so
//! that they import it from here, not through `api/mod.rs`, whose re-exports
//! depend on them.

use super::auth::ApiKeys;
use crate::jobs::Service;

/// What every handler gets.
#[derive(Clone)]
pub struct AppState {
    pub service: Service,
    /// Largest request body accepted, bytes.
    pub max_body_bytes: usize,
    /// Configured API keys (empty: the service is open).
    pub api_keys: ApiKeys,
    /// A body that takes longer than this to arrive is refused with 408.
    pub body_timeout: std::time::Duration,
    /// Largest terrain upload accepted, bytes.
    pub max_terrain_body_bytes: usize,
    /// Permits for requests in flight (`limit.rs`), `max_concurrent_requests` of them.
    pub in_flight: std::sync::Arc<tokio::sync::Semaphore>,
    pub max_concurrent_requests: usize,
}
