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
    /// Largest terrain upload (`POST /v1/terrains`), bytes.
    pub max_terrain_body_bytes: usize,
    pub service: ServiceConfig,
}

/// Default body limit: a 4096 x 4096 f32 grid (64 MiB) plus headroom.
pub const DEFAULT_MAX_BODY_BYTES: usize = 80 * 1024 * 1024;

/// Default terrain upload limit: a 4096 x 4096 grid in any accepted format, text
/// ones included (an ESRI ASCII or JSON grid of f32 values printed in full runs to
/// about 19 bytes a cell, 300 MiB).
pub const DEFAULT_MAX_TERRAIN_BODY_BYTES: usize = 384 * 1024 * 1024;

impl Default for Settings {
    fn default() -> Self {
        Self {
            addr: "127.0.0.1:8080".into(),
            data_dir: PathBuf::from("./data"),
            max_body_bytes: DEFAULT_MAX_BODY_BYTES,
            max_terrain_body_bytes: DEFAULT_MAX_TERRAIN_BODY_BYTES,
            service: ServiceConfig::default(),
        }
    }
}

impl Settings {
    /// Settings for tests: a free port on loopback and a fresh data directory under
    /// the system's temporary directory, so tests never share or leave state in
    /// the working tree.
    pub fn for_tests() -> Self {
        use std::sync::atomic::{AtomicUsize, Ordering};
        static NEXT: AtomicUsize = AtomicUsize::new(0);
        let data_dir = std::env::temp_dir().join(format!(
            "rover-planner-test-{}-{}",
            std::process::id(),
            NEXT.fetch_add(1, Ordering::Relaxed)
        ));
        Self {
            addr: "127.0.0.1:0".into(),
            data_dir,
            ..Self::default()
        }
    }
}
