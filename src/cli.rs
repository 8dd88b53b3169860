//! The command line: `serve`, `plan`, `openapi`.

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
    /// Print the OpenAPI document.
    Openapi,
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
        Command::Openapi => {
            print!("{}", openapi_json());
            ExitCode::SUCCESS
        }
    }
}

fn serve(args: ServeArgs) -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| "info,tower_http=info".into()),
        )
        .with_writer(std::io::stderr)
        .init();
    let settings = Settings {
        addr: args.addr.clone(),
        data_dir: args.data_dir.clone(),
        max_body_bytes: args.max_body_bytes,
        max_terrain_body_bytes: args.max_terrain_body_bytes,
        service: crate::jobs::ServiceConfig {
            terrain_cache_bytes: args.max_terrain_cache_bytes,
            data_dir: Some(args.data_dir.clone()),
            ..args.limits.service(args.workers, args.queue_capacity)
        },
    };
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

fn plan(args: PlanArgs) -> ExitCode {
    let mut body = Vec::new();
    let read = if args.request == "-" {
        std::io::stdin().read_to_end(&mut body).map(|_| ())
    } else {
        std::fs::read(&args.request).map(|b| body = b)
    };
    if let Err(e) = read {
        let p = Problem::new(
            "unreadable-request",
            "Cannot read the request",
            400,
            format!("{}: {e}", args.request),
        );
        return problem_exit(&p, 2);
    }
    let req = match JobRequest::from_json(&body) {
        Ok(r) => r,
        Err(DecodeError::Syntax(f)) => return problem_exit(&Problem::malformed(f), 2),
        Err(DecodeError::Invalid(errs)) => return problem_exit(&Problem::invalid(errs), 2),
    };
    match run_once(&req, &args.limits.service(Some(1), 1)) {
        Ok(out) => {
            println!(
                "{}",
                serde_json::to_string_pretty(&out).expect("results serialize")
            );
            ExitCode::SUCCESS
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
