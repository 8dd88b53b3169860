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
    pub service: ServiceConfig,
}

/// Default body limit: a 4096 x 4096 f32 grid (64 MiB) plus headroom.
pub const DEFAULT_MAX_BODY_BYTES: usize = 80 * 1024 * 1024;

impl Default for Settings {
    fn default() -> Self {
        Self {
            addr: "127.0.0.1:8080".into(),
            data_dir: PathBuf::from("./data"),
            max_body_bytes: DEFAULT_MAX_BODY_BYTES,
            service: ServiceConfig::default(),
        }
    }
}

impl Settings {
    /// Settings for tests: a free port on loopback.
    pub fn for_tests() -> Self {
        Self {
            addr: "127.0.0.1:0".into(),
            ..Self::default()
        }
    }
}
