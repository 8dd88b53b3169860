//! `rover-planner plan`: one job request run in-process, its result written as
//! JSON, GeoJSON, CSV or PNG.

use super::common::{FileOptions, Limits, problem_exit, read_input, write_output};
use crate::jobs::Problem;
use crate::jobs::{DecodeError, JobRequest, run_once_with};
use crate::plan::search::Budget;
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

/// When `plan` shows its progress on standard error.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ProgressMode {
    /// Only when standard error is a terminal.
    Auto,
    Always,
    Never,
}

/// What `plan` writes.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum OutFormat {
    Json,
    Geojson,
    Csv,
    Png,
    Svg,
}

#[derive(Args)]
pub struct PlanArgs {
    /// Job request JSON file, or `-` for standard input.
    #[arg(long)]
    request: String,
    /// Output form: the result JSON, GeoJSON, the waypoint CSV, or the result
    /// figure (map, legend, profile, simulation traces) as PNG or SVG; a
    /// benchmark's: JSON, its records as CSV, its box plots as PNG or SVG.
    #[arg(long, value_enum, default_value = "json")]
    format: OutFormat,
    /// GeoJSON in the terrain's own CRS (with a `crs` member) instead of WGS 84.
    #[arg(long)]
    native: bool,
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

pub fn plan(args: PlanArgs) -> ExitCode {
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
        Ok(output) => {
            use crate::api::routes::benchmarks::{self, Form};
            use crate::jobs::job::JobOutput;
            let out = match (&output, args.format) {
                (_, OutFormat::Json) => None,
                (JobOutput::Path(p), _) => Some(p),
                (
                    JobOutput::Benchmark(b),
                    f @ (OutFormat::Csv | OutFormat::Png | OutFormat::Svg),
                ) => {
                    let form = match f {
                        OutFormat::Csv => Form::Csv,
                        OutFormat::Png => Form::Png,
                        _ => Form::Svg,
                    };
                    return write_output(args.out.as_deref(), &benchmarks::bytes(b, form).0);
                }
                _ => {
                    eprintln!(
                        "a `task: {}` job's result is JSON only here; the server gives its other forms",
                        req.task.as_str()
                    );
                    return ExitCode::from(2);
                }
            };
            let bytes = match (args.format, out) {
                (OutFormat::Json, _) | (_, None) => {
                    let out = &output;
                    let mut s = serde_json::to_string_pretty(&out).expect("results serialize");
                    s.push('\n');
                    s.into_bytes()
                }
                (OutFormat::Geojson, Some(out)) => {
                    let fc = crate::render::geojson::plan_feature_collection(
                        &out.plan,
                        None,
                        out.crs.as_ref(),
                        args.native,
                    );
                    let mut s = match fc {
                        Ok(fc) => fc.to_string(),
                        Err(m) => {
                            eprintln!("cannot write GeoJSON: {m}");
                            return ExitCode::from(2);
                        }
                    };
                    s.push('\n');
                    s.into_bytes()
                }
                (OutFormat::Csv, Some(out)) => {
                    crate::plan::trajectory::waypoints_csv(&out.plan.waypoints).into_bytes()
                }
                (OutFormat::Png | OutFormat::Svg, Some(out)) => {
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
                    let plan_req = req.plan_request();
                    let (keep_out, zones) = crate::plan::zones::drawn_shapes(&t, &plan_req);
                    let overlay = crate::render::Overlay {
                        keep_out: &keep_out,
                        zones: &zones,
                        slope_limit: Some(plan_req.constraints.max_slope_deg),
                        simulation: out.simulation.as_ref(),
                        ..crate::render::Overlay::of(&out.plan)
                    };
                    let opts = Default::default();
                    if args.format == OutFormat::Png {
                        crate::render::map_png(&t, Some(&overlay), &opts)
                    } else {
                        crate::render::map_svg(&t, Some(&overlay), &opts).into_bytes()
                    }
                }
            };
            write_output(args.out.as_deref(), &bytes)
        }
        // No path found: none exists, or a sampling planner's budget ran out first.
        Err(p) if matches!(p.kind(), "no-path" | "budget-exhausted") => problem_exit(&p, 3),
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
