//! Server settings: one struct, filled from flags and `ROVER_PLANNER_*` variables
//! by the CLI, or built directly by tests.

use crate::jobs::ServiceConfig;
use std::path::PathBuf;

#[derive(Debug, Clone)]
pub struct Settings {
    /// Address to listen on, `HOST:PORT` (port 0 picks a free one).
    pub addr: String,
    /// Directory for durable state.
    pub data_dir: PathBuf,
    /// Largest request body, bytes.
    pub max_body_bytes: usize,
    /// API keys; empty means the service is open.
    pub api_keys: crate::api::auth::ApiKeys,
    /// How long running jobs may take to finish at shutdown.
    pub drain_timeout: std::time::Duration,
    /// Longest time a request body may take to arrive.
    pub body_timeout: std::time::Duration,
    /// Largest terrain upload (`POST /v1/terrains`), bytes.
    pub max_terrain_body_bytes: usize,
    /// Requests served at once; more get 429 (health, readiness, metrics exempt).
    pub max_concurrent_requests: usize,
    pub service: ServiceConfig,
}

/// Default body limit: a 4096 x 4096 f32 grid (64 MiB) plus headroom.
pub const DEFAULT_MAX_BODY_BYTES: usize = 80 * 1024 * 1024;

/// Default terrain upload limit: a 4096 x 4096 grid in any accepted format, text
/// ones included (an ESRI ASCII or JSON grid of f32 values printed in full runs to
/// about 19 bytes a cell, 300 MiB).
pub const DEFAULT_MAX_TERRAIN_BODY_BYTES: usize = 384 * 1024 * 1024;

/// Default bound on requests in flight: far above what the load test keeps open
/// at 1,500 jobs/s (tens), low enough that their responses fit in memory.
pub const DEFAULT_MAX_CONCURRENT_REQUESTS: usize = 512;

impl Default for Settings {
    fn default() -> Self {
        Self {
            addr: "127.0.0.1:8080".into(),
            data_dir: PathBuf::from("./data"),
            max_body_bytes: DEFAULT_MAX_BODY_BYTES,
            api_keys: Default::default(),
            drain_timeout: std::time::Duration::from_secs(30),
            body_timeout: std::time::Duration::from_secs(30),
            max_terrain_body_bytes: DEFAULT_MAX_TERRAIN_BODY_BYTES,
            max_concurrent_requests: DEFAULT_MAX_CONCURRENT_REQUESTS,
            service: ServiceConfig::default(),
        }
    }
}

impl Settings {
    /// Settings for tests: a free port on loopback and a fresh data dir under the
    /// system temp dir.
    pub fn for_tests() -> Self {
        let dir = std::env::temp_dir().join(format!("rover-planner-test-{}", uuid::Uuid::new_v4()));
        Self {
            addr: "127.0.0.1:0".into(),
            data_dir: dir,
            ..Self::default()
        }
    }
}
