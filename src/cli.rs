//! The command line: `serve`, `plan`, `terrain`, `openapi`.

use crate::api::{Application, openapi_json};
use crate::config::{DEFAULT_MAX_BODY_BYTES, DEFAULT_MAX_TERRAIN_BODY_BYTES, Settings};
use crate::jobs::{DecodeError, JobRequest, Problem, ServiceConfig, run_once};
use clap::{Args, Parser, Subcommand};
use std::io::Read;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

#[derive(Parser)]
#[command(
    name = "rover-planner",
    version,
    about = "Terrain-aware path planning for wheeled rovers"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the HTTP service.
    Serve(ServeArgs),
    /// Run one job request without a server and print its result JSON.
    Plan(PlanArgs),
    /// Inspect or render a terrain file offline.
    #[command(subcommand)]
    Terrain(TerrainCommand),
    /// Print the OpenAPI document.
    Openapi,
}

#[derive(Subcommand)]
enum TerrainCommand {
    /// Print the terrain's stats (as `GET /v1/terrains/{id}` shows them) as JSON.
    Info(TerrainArgs),
    /// Write a PNG map: hillshade with slope colouring, or classes at a limit.
    Render(RenderArgs),
}

#[derive(Args)]
struct TerrainArgs {
    /// Terrain JSON file (a grid or a generator, as `POST /v1/terrains` takes), or `-`.
    #[arg(long)]
    terrain: String,
    #[command(flatten)]
    limits: Limits,
}

#[derive(Args)]
struct RenderArgs {
    #[command(flatten)]
    terrain: TerrainArgs,
    /// Where to write the PNG.
    #[arg(long)]
    out: PathBuf,
    /// Draw cells as traversable or not at this slope, degrees.
    #[arg(long)]
    max_slope_deg: Option<f64>,
}

/// What `plan` writes.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum OutFormat {
    Json,
    Geojson,
    Csv,
    Png,
}

#[derive(Args)]
struct Limits {
    /// Largest terrain in cells.
    #[arg(long, env = "ROVER_PLANNER_MAX_CELLS", default_value_t = 4096 * 4096)]
    max_cells: usize,
    /// Server cap on one job's planning time, milliseconds.
    #[arg(long, env = "ROVER_PLANNER_MAX_PLAN_TIME_MS", default_value_t = 60_000)]
    max_plan_time_ms: u64,
}

#[derive(Args)]
struct ServeArgs {
    /// Address to listen on (port 0 picks a free port).
    #[arg(long, env = "ROVER_PLANNER_ADDR", default_value = "127.0.0.1:8080")]
    addr: String,
    /// Directory for durable state.
    #[arg(long, env = "ROVER_PLANNER_DATA_DIR", default_value = "./data")]
    data_dir: PathBuf,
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
    /// Memory budget of the terrain cache in bytes (heights plus layers); least
    /// recently used terrains are evicted beyond it and reloaded from the data dir.
    #[arg(long, env = "ROVER_PLANNER_MAX_TERRAIN_CACHE_BYTES", default_value_t = crate::jobs::terrains::DEFAULT_CACHE_BYTES)]
    max_terrain_cache_bytes: usize,
    #[command(flatten)]
    limits: Limits,
}

#[derive(Args)]
struct PlanArgs {
    /// Job request JSON file, or `-` for standard input.
    #[arg(long)]
    request: String,
    /// Output form: the result JSON, GeoJSON, the waypoint CSV or a PNG map.
    #[arg(long, value_enum, default_value = "json")]
    format: OutFormat,
    /// Write the output to this file instead of standard output.
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    limits: Limits,
}

impl Limits {
    fn service(&self, workers: Option<usize>, queue_capacity: usize) -> ServiceConfig {
        let d = ServiceConfig::default();
        ServiceConfig {
            workers: workers.unwrap_or(d.workers),
            queue_capacity,
            max_cells: self.max_cells,
            max_plan_time: Duration::from_millis(self.max_plan_time_ms),
            ..d
        }
    }
}

/// Entry point of the binary.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Serve(args) => serve(args),
        Command::Plan(args) => plan(args),
        Command::Terrain(cmd) => terrain(cmd),
        Command::Openapi => {
            print!("{}", openapi_json());
            ExitCode::SUCCESS
        }
    }
}

fn serve(args: ServeArgs) -> ExitCode {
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
    service.data_dir = Some(args.data_dir.clone());
    let settings = Settings {
        addr: args.addr.clone(),
        data_dir: args.data_dir.clone(),
        max_body_bytes: args.max_body_bytes,
        max_terrain_body_bytes: args.max_terrain_body_bytes,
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

fn problem_exit(p: &Problem, code: u8) -> ExitCode {
    eprintln!("{}", serde_json::to_string_pretty(p).unwrap_or_default());
    ExitCode::from(code)
}

/// Reads a file, or standard input for `-`; a failure is a problem with exit code 2.
fn read_input(path: &str) -> Result<Vec<u8>, ExitCode> {
    let mut body = Vec::new();
    let read = if path == "-" {
        std::io::stdin().read_to_end(&mut body).map(|_| ())
    } else {
        std::fs::read(path).map(|b| body = b)
    };
    read.map(|_| body).map_err(|e| {
        let p = Problem::new(
            "unreadable-request",
            "Cannot read the input",
            400,
            format!("{path}: {e}"),
        );
        problem_exit(&p, 2)
    })
}

/// Writes bytes to `--out` or standard output (binary-safe).
fn write_output(out: Option<&std::path::Path>, bytes: &[u8]) -> ExitCode {
    use std::io::Write;
    let written = match out {
        Some(path) => std::fs::write(path, bytes).map_err(|e| format!("{}: {e}", path.display())),
        None => {
            let mut so = std::io::stdout().lock();
            so.write_all(bytes)
                .and_then(|_| so.flush())
                .map_err(|e| format!("stdout: {e}"))
        }
    };
    match written {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("cannot write output: {e}");
            ExitCode::from(1)
        }
    }
}

fn terrain(cmd: TerrainCommand) -> ExitCode {
    let args = match &cmd {
        TerrainCommand::Info(a) => a,
        TerrainCommand::Render(r) => &r.terrain,
    };
    let body = match read_input(&args.terrain) {
        Ok(b) => b,
        Err(code) => return code,
    };
    let value: serde_json::Value = match crate::field::from_slice(&body) {
        Ok(v) => v,
        Err(f) => return problem_exit(&Problem::malformed(f), 2),
    };
    let spec = match crate::terrain::TerrainSpec::from_value(value) {
        Ok(s) => s,
        Err(f) => return problem_exit(&Problem::invalid(vec![f]), 2),
    };
    let grid = match spec.build(args.limits.max_cells) {
        Ok(g) => g,
        Err(e) => {
            let p = Problem::invalid(vec![crate::field::FieldError::new(
                "terrain",
                e.to_string(),
            )]);
            return problem_exit(&p, 2);
        }
    };
    let t = crate::terrain::Terrain::new(grid);
    match cmd {
        TerrainCommand::Info(_) => {
            let info = crate::jobs::terrains::TerrainInfo::of(&t);
            let mut s = serde_json::to_string_pretty(&info).expect("stats serialize");
            s.push('\n');
            write_output(None, s.as_bytes())
        }
        TerrainCommand::Render(r) => {
            let opts = crate::render::MapOptions {
                max_slope_deg: r.max_slope_deg,
            };
            let png = crate::render::map_png(&t, None, &opts);
            write_output(Some(&r.out), &png)
        }
    }
}

fn plan(args: PlanArgs) -> ExitCode {
    let body = match read_input(&args.request) {
        Ok(b) => b,
        Err(code) => return code,
    };
    let req = match JobRequest::from_json(&body) {
        Ok(r) => r,
        Err(DecodeError::Syntax(f)) => return problem_exit(&Problem::malformed(f), 2),
        Err(DecodeError::Invalid(errs)) => return problem_exit(&Problem::invalid(errs), 2),
    };
    match run_once(&req, &args.limits.service(Some(1), 1)) {
        Ok(out) => {
            let bytes = match args.format {
                OutFormat::Json => {
                    let mut s = serde_json::to_string_pretty(&out).expect("results serialize");
                    s.push('\n');
                    s.into_bytes()
                }
                OutFormat::Geojson => {
                    let mut s = crate::render::geojson::plan_feature_collection(&out.plan, None)
                        .to_string();
                    s.push('\n');
                    s.into_bytes()
                }
                OutFormat::Csv => {
                    crate::plan::trajectory::waypoints_csv(&out.plan.waypoints).into_bytes()
                }
                OutFormat::Png => {
                    // run_once owns its terrain; rebuilding it (it built once already) is
                    // cheaper than widening the service API for one CLI path.
                    let grid = match req.terrain.build(args.limits.max_cells) {
                        Ok(g) => g,
                        Err(e) => {
                            eprintln!("cannot rebuild the terrain: {e}");
                            return ExitCode::from(1);
                        }
                    };
                    let t = crate::terrain::Terrain::new(grid);
                    let overlay = crate::render::Overlay::of(&out.plan);
                    crate::render::map_png(&t, Some(&overlay), &Default::default())
                }
            };
            write_output(args.out.as_deref(), &bytes)
        }
        Err(p) if p.kind() == "no-path" => problem_exit(&p, 3),
        Err(p) if p.status >= 500 => problem_exit(&p, 1),
        Err(p)
            if matches!(
                p.kind(),
                "invalid-request" | "malformed-request" | "not-found"
            ) =>
        {
            problem_exit(&p, 2)
        }
        Err(p) => problem_exit(&p, 1),
    }
}
