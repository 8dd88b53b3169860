//! The command line: `serve`, `plan`, `terrain`, `openapi`.

use crate::api::{Application, openapi_json};
use crate::config::{DEFAULT_MAX_BODY_BYTES, DEFAULT_MAX_TERRAIN_BODY_BYTES, Settings};
use crate::jobs::{DecodeError, JobRequest, Problem, ServiceConfig, run_once_with};
use crate::plan::search::Budget;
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
    /// Read a terrain file, print its stats and id, and optionally convert it.
    Import(ImportArgs),
    /// Print the terrain's stats (as `GET /v1/terrains/{id}` shows them) as JSON.
    Info(TerrainArgs),
    /// Write a PNG map: hillshade with slope colouring, or classes at a limit.
    Render(RenderArgs),
}

#[derive(Args)]
struct TerrainArgs {
    /// Terrain file in any format `POST /v1/terrains` takes, or `-` for JSON on
    /// standard input.
    #[arg(long)]
    terrain: String,
    #[command(flatten)]
    file: FileOptions,
    #[command(flatten)]
    limits: Limits,
}

/// How to read a terrain file: what an upload's Content-Type and query say.
#[derive(Args, Default)]
struct FileOptions {
    /// File format; by default from the extension (.json, .asc, .tif/.tiff, .png,
    /// .f32/.bin/.raw).
    #[arg(long, value_enum)]
    terrain_format: Option<FileKind>,
    /// Metres per cell (PNG, raw f32; GeoTIFF without georeferencing; the target
    /// cell with --resample).
    #[arg(long)]
    cell_size: Option<f64>,
    /// Raw f32: rows.
    #[arg(long)]
    rows: Option<usize>,
    /// Raw f32: columns.
    #[arg(long)]
    cols: Option<usize>,
    /// x of the south-west cell centre, metres.
    #[arg(long)]
    x0: Option<f64>,
    /// y of the south-west cell centre, metres.
    #[arg(long)]
    y0: Option<f64>,
    /// PNG: metres per grey level.
    #[arg(long)]
    z_scale: Option<f64>,
    /// PNG: height of grey level 0, metres.
    #[arg(long)]
    z_offset: Option<f64>,
    /// PNG: a grey level, raw f32: a height, that means missing.
    #[arg(long)]
    nodata: Option<f64>,
    /// GeoTIFF: `bilinear` or `nearest` to resample non-square pixels.
    #[arg(long)]
    resample: Option<String>,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum FileKind {
    Json,
    Asc,
    Geotiff,
    Png16,
    F32,
}

impl FileKind {
    fn of_path(path: &str) -> Option<FileKind> {
        if path == "-" {
            return Some(FileKind::Json);
        }
        let ext = std::path::Path::new(path)
            .extension()?
            .to_str()?
            .to_ascii_lowercase();
        Some(match ext.as_str() {
            "json" | "geojson" => FileKind::Json,
            "asc" | "txt" => FileKind::Asc,
            "tif" | "tiff" => FileKind::Geotiff,
            "png" => FileKind::Png16,
            "f32" | "bin" | "raw" => FileKind::F32,
            _ => return None,
        })
    }
}

impl FileOptions {
    /// The file as a job's `terrain` value: JSON as it is, any other format inline as
    /// `{"format", "data_base64", ...}`, so the CLI and the API share one decoder.
    fn terrain_value(&self, path: &str) -> Result<serde_json::Value, ExitCode> {
        use base64::Engine;
        let Some(kind) = self.terrain_format.or_else(|| FileKind::of_path(path)) else {
            let p = Problem::invalid(vec![crate::field::FieldError::new(
                "terrain-format",
                format!("cannot tell the format of {path} from its name: pass --terrain-format"),
            )]);
            return Err(problem_exit(&p, 2));
        };
        let body = read_input(path)?;
        let format = match kind {
            FileKind::Json => {
                return crate::field::from_slice(&body)
                    .map_err(|f| problem_exit(&Problem::malformed(f), 2));
            }
            FileKind::Asc => "asc",
            FileKind::Geotiff => "geotiff",
            FileKind::Png16 => "png16",
            FileKind::F32 => "f32",
        };
        let mut v = serde_json::json!({
            "format": format,
            "data_base64": base64::engine::general_purpose::STANDARD.encode(&body),
        });
        let numbers = [
            ("cell_size", self.cell_size),
            ("x0", self.x0),
            ("y0", self.y0),
            ("z_scale", self.z_scale),
            ("z_offset", self.z_offset),
            ("nodata", self.nodata),
        ];
        for (k, x) in numbers {
            if let Some(x) = x {
                v[k] = serde_json::json!(x);
            }
        }
        for (k, n) in [("rows", self.rows), ("cols", self.cols)] {
            if let Some(n) = n {
                v[k] = serde_json::json!(n);
            }
        }
        if let Some(r) = &self.resample {
            v["resample"] = serde_json::json!(r);
        }
        Ok(v)
    }
}

#[derive(Args)]
struct ImportArgs {
    #[command(flatten)]
    terrain: TerrainArgs,
    /// Write the heights here, in the format its extension names: .json (a grid),
    /// .asc (ESRI ASCII, centre convention) or .f32 (raw, row 0 = south first).
    #[arg(long)]
    out: Option<PathBuf>,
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

/// When `plan` shows its progress on standard error.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum ProgressMode {
    /// Only when standard error is a terminal.
    Auto,
    Always,
    Never,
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
    /// Largest estimated planning memory of one job, bytes (search arrays per cell,
    /// sampling trees per iteration); jobs over it get 413.
    #[arg(long, env = "ROVER_PLANNER_MAX_JOB_MEMORY", default_value_t = crate::jobs::service::DEFAULT_MAX_JOB_MEMORY)]
    max_job_memory: u64,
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
    /// Plan on this terrain file instead of the request's `terrain` (any format
    /// `POST /v1/terrains` takes; see `terrain import --help` for its options).
    #[arg(long)]
    terrain: Option<String>,
    #[command(flatten)]
    file: FileOptions,
    /// A progress line (expansions, rate, time) on standard error while planning.
    #[arg(long, value_enum, default_value = "auto")]
    progress: ProgressMode,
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
            max_job_memory: self.max_job_memory,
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
    service.max_wal_bytes = args.max_wal_bytes;
    service.data_dir = Some(args.data_dir.clone());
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
        TerrainCommand::Import(i) => &i.terrain,
        TerrainCommand::Info(a) => a,
        TerrainCommand::Render(r) => &r.terrain,
    };
    let value = match args.file.terrain_value(&args.terrain) {
        Ok(v) => v,
        Err(code) => return code,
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
    let info_json = |t: &crate::terrain::Terrain| {
        let info = crate::jobs::terrains::TerrainInfo::of(t);
        let mut s = serde_json::to_string_pretty(&info).expect("stats serialize");
        s.push('\n');
        s
    };
    match cmd {
        TerrainCommand::Import(i) => {
            if let Some(out) = &i.out {
                let g = &t.grid;
                let ext = out
                    .extension()
                    .and_then(|e| e.to_str())
                    .map(str::to_ascii_lowercase);
                let bytes = match ext.as_deref() {
                    Some("asc") => crate::terrain::io::asc::write(
                        g.rows(),
                        g.cols(),
                        g.cell_size(),
                        g.origin(),
                        g.heights(),
                        -9999.0,
                    )
                    .into_bytes(),
                    Some("f32") | Some("bin") | Some("raw") => {
                        crate::terrain::io::f32::write(g.heights().iter().copied())
                    }
                    Some("json") => {
                        let grid = crate::terrain::GridJson {
                            rows: g.rows(),
                            cols: g.cols(),
                            cell_size: g.cell_size(),
                            heights: g
                                .heights()
                                .iter()
                                .map(|z| (!z.is_nan()).then_some(*z))
                                .collect(),
                            origin: Some(g.origin()),
                            nodata: None,
                            obstacles: None,
                        };
                        serde_json::to_vec(&grid).expect("grids serialize")
                    }
                    _ => {
                        eprintln!("--out must end in .asc, .f32 or .json");
                        return ExitCode::from(2);
                    }
                };
                let code = write_output(Some(out), &bytes);
                if code != ExitCode::SUCCESS {
                    return code;
                }
            }
            write_output(None, info_json(&t).as_bytes())
        }
        TerrainCommand::Info(_) => write_output(None, info_json(&t).as_bytes()),
        TerrainCommand::Render(r) => {
            let opts = crate::render::MapOptions {
                max_slope_deg: r.max_slope_deg,
            };
            let png = crate::render::map_png(&t, None, &opts);
            write_output(Some(&r.out), &png)
        }
    }
}

/// Shows the search's expansion count while `work` runs: a live spinner on a
/// terminal, or (with `--progress always` into a file or pipe) a plain line a second
/// and a last one when the plan is done, for logs.
fn with_progress<T>(mode: ProgressMode, budget: &Budget, work: impl FnOnce() -> T) -> T {
    use std::io::IsTerminal;
    use std::sync::atomic::{AtomicBool, Ordering};
    let terminal = std::io::stderr().is_terminal();
    let show = match mode {
        ProgressMode::Auto => terminal,
        ProgressMode::Always => true,
        ProgressMode::Never => false,
    };
    if !show {
        return work();
    }
    let bar = terminal.then(|| {
        let bar = indicatif::ProgressBar::new_spinner();
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} planning {elapsed_precise}  {human_pos} expanded ({per_sec})",
            )
            .expect("the template is valid"),
        );
        bar
    });
    let t0 = std::time::Instant::now();
    let line = || {
        format!(
            "planning: {} expanded after {:.1} s",
            budget.progress.get(),
            t0.elapsed().as_secs_f64()
        )
    };
    let done = AtomicBool::new(false);
    let out = std::thread::scope(|s| {
        s.spawn(|| {
            let mut ticks = 0u32;
            while !done.load(Ordering::Relaxed) {
                std::thread::sleep(Duration::from_millis(100));
                ticks += 1;
                match &bar {
                    Some(bar) => bar.set_position(budget.progress.get()),
                    None if ticks.is_multiple_of(10) => eprintln!("{}", line()),
                    None => {}
                }
            }
        });
        let out = work();
        done.store(true, Ordering::Relaxed);
        out
    });
    match bar {
        Some(bar) => {
            bar.set_position(budget.progress.get());
            bar.finish();
        }
        None if budget.progress.get() > 0 => eprintln!("{} (done)", line()),
        None => {}
    }
    out
}

fn plan(args: PlanArgs) -> ExitCode {
    let body = match read_input(&args.request) {
        Ok(b) => b,
        Err(code) => return code,
    };
    let body = match &args.terrain {
        None => body,
        Some(path) => {
            // The file takes the place of the request's `terrain`, so it goes through
            // exactly the decoding and checks a job's inline terrain does.
            let mut req: serde_json::Value = match crate::field::from_slice(&body) {
                Ok(v) => v,
                Err(f) => return problem_exit(&Problem::malformed(f), 2),
            };
            let terrain = match args.file.terrain_value(path) {
                Ok(v) => v,
                Err(code) => return code,
            };
            match req.as_object_mut() {
                Some(obj) => obj.insert("terrain".into(), terrain),
                None => {
                    let p = Problem::invalid(vec![crate::field::FieldError::new(
                        "",
                        "the request must be a JSON object",
                    )]);
                    return problem_exit(&p, 2);
                }
            };
            serde_json::to_vec(&req).expect("values serialize")
        }
    };
    let req = match JobRequest::from_json(&body) {
        Ok(r) => r,
        Err(DecodeError::Syntax(f)) => return problem_exit(&Problem::malformed(f), 2),
        Err(DecodeError::Invalid(errs)) => return problem_exit(&Problem::invalid(errs), 2),
    };
    let budget = Budget::default();
    let result = with_progress(args.progress, &budget, || {
        run_once_with(&req, &args.limits.service(Some(1), 1), &budget)
    });
    match result {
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Clap checks argument names only when a command is parsed; this checks them all.
    #[test]
    fn the_command_line_is_well_formed() {
        use clap::CommandFactory;
        Cli::command().debug_assert();
    }

    #[test]
    fn formats_follow_the_extension() {
        assert!(FileKind::of_path("dem.TIF") == Some(FileKind::Geotiff));
        assert!(FileKind::of_path("a/b.asc") == Some(FileKind::Asc));
        assert!(FileKind::of_path("h.png") == Some(FileKind::Png16));
        assert!(FileKind::of_path("h.f32") == Some(FileKind::F32));
        assert!(FileKind::of_path("-") == Some(FileKind::Json));
        assert!(FileKind::of_path("terrain").is_none());
    }
}
