//! `rover-planner serve`: the HTTP service on its settings.

use super::common::Limits;
use crate::api::Application;
use crate::config::{DEFAULT_MAX_BODY_BYTES, DEFAULT_MAX_TERRAIN_BODY_BYTES, Settings};
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

#[derive(Args)]
pub struct ServeArgs {
    /// Address to listen on (port 0 picks a free port).
    #[arg(long, env = "ROVER_PLANNER_ADDR", default_value = "127.0.0.1:8080")]
    addr: String,
    /// Directory for durable state (the SQLite job store and stored terrains and
    /// layers, unless --database-url is given).
    #[arg(long, env = "ROVER_PLANNER_DATA_DIR", default_value = "./data")]
    data_dir: PathBuf,
    /// PostgreSQL URL (`postgres://user[:password]@host[:port]/db`): keep jobs,
    /// results, idempotency keys, stored terrains, their owners and layers there
    /// instead of under --data-dir, so that any number of replicas can share
    /// them. Missing migrations are applied at start. See docs/scaling.md.
    #[arg(long, env = "ROVER_PLANNER_DATABASE_URL", hide_env_values = true)]
    database_url: Option<String>,
    /// This replica's name in job views (`node`) and on its leases (default: the
    /// host name and the port it listens on).
    #[arg(long, env = "ROVER_PLANNER_NODE_NAME")]
    node_name: Option<String>,
    /// With --database-url: how long a claimed job's lease lasts, milliseconds.
    /// It is renewed every third of that while the job runs; a job whose replica
    /// died runs again on another this long after the last renewal.
    #[arg(long, env = "ROVER_PLANNER_LEASE_MS", default_value_t = 10_000, value_parser = clap::value_parser!(u64).range(300..))]
    lease_ms: u64,
    /// Planner worker threads (default: number of cores).
    #[arg(long, env = "ROVER_PLANNER_WORKERS")]
    workers: Option<usize>,
    /// Jobs that may wait in the queue before new ones get 429.
    #[arg(long, env = "ROVER_PLANNER_QUEUE_CAPACITY", default_value_t = 64)]
    queue_capacity: usize,
    /// Largest request body in bytes.
    #[arg(long, env = "ROVER_PLANNER_MAX_BODY_BYTES", default_value_t = DEFAULT_MAX_BODY_BYTES)]
    max_body_bytes: usize,
    /// File of API keys, one `name:key` (or bare key) per line; without keys (and
    /// without ROVER_PLANNER_API_KEYS) the service is open.
    #[arg(long, env = "ROVER_PLANNER_API_KEYS_FILE")]
    api_keys_file: Option<PathBuf>,
    /// API keys inline, comma-separated `name:key` entries.
    #[arg(long, env = "ROVER_PLANNER_API_KEYS", hide_env_values = true)]
    api_keys: Option<String>,
    /// Log format: `text` or `json`.
    #[arg(long, env = "ROVER_PLANNER_LOG_FORMAT", default_value = "text")]
    log_format: String,
    /// How long running jobs may take to finish at shutdown, milliseconds.
    #[arg(long, env = "ROVER_PLANNER_DRAIN_TIMEOUT_MS", default_value_t = 30_000)]
    drain_timeout_ms: u64,
    /// Longest time a request body may take to arrive, milliseconds (then 408).
    #[arg(long, env = "ROVER_PLANNER_BODY_TIMEOUT_MS", default_value_t = 30_000)]
    body_timeout_ms: u64,
    /// How long finished jobs are kept, seconds.
    #[arg(long, env = "ROVER_PLANNER_RESULT_TTL_S", default_value_t = 86_400)]
    result_ttl_s: u64,
    /// Cap on a job's `deadline_ms`.
    #[arg(
        long,
        env = "ROVER_PLANNER_MAX_DEADLINE_MS",
        default_value_t = 3_600_000
    )]
    max_deadline_ms: u64,
    /// Largest terrain upload in bytes (text formats of a 4096 x 4096 grid need ~300 MiB).
    #[arg(long, env = "ROVER_PLANNER_MAX_TERRAIN_BODY_BYTES", default_value_t = DEFAULT_MAX_TERRAIN_BODY_BYTES)]
    max_terrain_body_bytes: usize,
    /// Requests served at once; more get 429 with `Retry-After` (health, readiness
    /// and metrics are exempt).
    #[arg(long, env = "ROVER_PLANNER_MAX_CONCURRENT_REQUESTS", default_value_t = crate::config::DEFAULT_MAX_CONCURRENT_REQUESTS, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
    max_concurrent_requests: usize,
    /// Memory budget of the terrain cache in bytes (heights plus layers); least
    /// recently used terrains are evicted beyond it and reloaded from the data dir.
    #[arg(long, env = "ROVER_PLANNER_MAX_TERRAIN_CACHE_BYTES", default_value_t = crate::jobs::terrains::DEFAULT_CACHE_BYTES)]
    max_terrain_cache_bytes: usize,
    /// Bound on the job store's write-ahead log in bytes: it starts over whenever
    /// writes pause, and at this size at the latest (holding writes for a few ms).
    #[arg(long, env = "ROVER_PLANNER_MAX_WAL_BYTES", default_value_t = crate::jobs::store::DEFAULT_MAX_WAL_BYTES)]
    max_wal_bytes: u64,
    /// Uploaded layers one API key may keep on one terrain (then 422).
    #[arg(
        long,
        env = "ROVER_PLANNER_MAX_LAYERS_PER_TERRAIN",
        default_value_t = 16
    )]
    max_layers_per_terrain: usize,
    #[command(flatten)]
    limits: Limits,
}

pub fn serve(args: ServeArgs) -> ExitCode {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| "info,tower_http=info".into());
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr);
    match args.log_format.as_str() {
        "json" => builder.json().init(),
        "text" => builder.init(),
        other => {
            eprintln!("--log-format must be `text` or `json` (got {other:?})");
            return ExitCode::from(2);
        }
    }
    let mut keys_text = args.api_keys.clone().unwrap_or_default();
    if let Some(path) = &args.api_keys_file {
        match std::fs::read_to_string(path) {
            Ok(t) => {
                keys_text.push('\n');
                keys_text.push_str(&t);
            }
            Err(e) => {
                eprintln!("cannot read --api-keys-file {}: {e}", path.display());
                return ExitCode::from(2);
            }
        }
    }
    let api_keys = crate::api::auth::ApiKeys::parse(&keys_text);
    let mut service = args.limits.service(args.workers, args.queue_capacity);
    service.result_ttl = Duration::from_secs(args.result_ttl_s);
    service.max_deadline = Duration::from_millis(args.max_deadline_ms);
    service.terrain_cache_bytes = args.max_terrain_cache_bytes;
    service.max_wal_bytes = args.max_wal_bytes;
    service.max_layers_per_terrain = args.max_layers_per_terrain;
    service.data_dir = Some(args.data_dir.clone());
    service.database_url = args.database_url.clone();
    service.node_name = args.node_name.clone().unwrap_or_default();
    service.lease = Duration::from_millis(args.lease_ms);
    let settings = Settings {
        addr: args.addr.clone(),
        data_dir: args.data_dir.clone(),
        max_body_bytes: args.max_body_bytes,
        max_terrain_body_bytes: args.max_terrain_body_bytes,
        max_concurrent_requests: args.max_concurrent_requests,
        api_keys,
        drain_timeout: Duration::from_millis(args.drain_timeout_ms),
        body_timeout: Duration::from_millis(args.body_timeout_ms),
        service,
    };
    if settings.api_keys.is_empty() {
        tracing::warn!("no API keys configured: the service is open to anyone who can reach it");
    } else {
        tracing::info!(keys = settings.api_keys.len(), "API keys required");
    }
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .expect("the async runtime starts");
    rt.block_on(async move {
        let app = match Application::build(&settings).await {
            Ok(app) => app,
            Err(e) => {
                eprintln!("cannot listen on {}: {e}", settings.addr);
                return ExitCode::from(1);
            }
        };
        tracing::info!(
            workers = settings.service.workers,
            queue_capacity = settings.service.queue_capacity,
            "service configured"
        );
        println!("listening on http://{}", app.local_addr());
        let shutdown = async {
            #[cfg(unix)]
            {
                use tokio::signal::unix::{SignalKind, signal};
                let mut term = signal(SignalKind::terminate()).expect("SIGTERM handler installs");
                tokio::select! {
                    _ = tokio::signal::ctrl_c() => {},
                    _ = term.recv() => {},
                }
            }
            #[cfg(not(unix))]
            let _ = tokio::signal::ctrl_c().await;
        };
        match app.run(shutdown).await {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("server error: {e}");
                ExitCode::from(1)
            }
        }
    })
}
