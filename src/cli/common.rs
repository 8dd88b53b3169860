//! What the commands share: terrain-file options, service limits, reading input,
//! writing output, and a problem as an exit code.

use crate::jobs::{Problem, ServiceConfig};
use clap::Args;
use std::io::Read;
use std::process::ExitCode;
use std::time::Duration;

/// How to read a terrain file: what an upload's Content-Type and query say.
#[derive(Args, Default)]
pub struct FileOptions {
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
    /// Coordinate system of the file's x/y: EPSG:n, an IAU code, a PROJ string or
    /// WKT (overrides a GeoTIFF's keys; degrees are resampled onto metres).
    #[arg(long)]
    crs: Option<String>,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FileKind {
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
    pub fn terrain_value(&self, path: &str) -> Result<serde_json::Value, ExitCode> {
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
                let mut v: serde_json::Value = crate::field::from_slice(&body)
                    .map_err(|f| problem_exit(&Problem::malformed(f), 2))?;
                if let (Some(c), Some(o)) = (&self.crs, v.as_object_mut()) {
                    o.insert("crs".into(), serde_json::json!(c));
                }
                return Ok(v);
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
        if let Some(c) = &self.crs {
            v["crs"] = serde_json::json!(c);
        }
        Ok(v)
    }
}

#[derive(Args)]
pub struct Limits {
    /// Largest terrain in cells.
    #[arg(long, env = "ROVER_PLANNER_MAX_CELLS", default_value_t = 4096 * 4096)]
    pub max_cells: usize,
    /// Server cap on one job's planning time, milliseconds.
    #[arg(long, env = "ROVER_PLANNER_MAX_PLAN_TIME_MS", default_value_t = 60_000)]
    max_plan_time_ms: u64,
    /// Largest estimated planning memory of one job, bytes (search arrays per cell,
    /// sampling trees per iteration); jobs over it get 413.
    #[arg(long, env = "ROVER_PLANNER_MAX_JOB_MEMORY", default_value_t = crate::jobs::service::DEFAULT_MAX_JOB_MEMORY)]
    max_job_memory: u64,
    /// Most runs (planners x seeds) of one benchmark job; more get 422
    /// `benchmark-too-large`.
    #[arg(long, env = "ROVER_PLANNER_MAX_BENCHMARK_RUNS", default_value_t = crate::jobs::service::DEFAULT_MAX_BENCHMARK_RUNS)]
    max_benchmark_runs: u64,
}

impl Limits {
    pub fn service(&self, workers: Option<usize>, queue_capacity: usize) -> ServiceConfig {
        let d = ServiceConfig::default();
        ServiceConfig {
            workers: workers.unwrap_or(d.workers),
            queue_capacity,
            max_cells: self.max_cells,
            max_plan_time: Duration::from_millis(self.max_plan_time_ms),
            max_job_memory: self.max_job_memory,
            max_benchmark_runs: self.max_benchmark_runs,
            ..d
        }
    }
}

pub fn problem_exit(p: &Problem, code: u8) -> ExitCode {
    eprintln!("{}", serde_json::to_string_pretty(p).unwrap_or_default());
    ExitCode::from(code)
}

/// Reads a file, or standard input for `-`; a failure is a problem with exit code 2.
pub fn read_input(path: &str) -> Result<Vec<u8>, ExitCode> {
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
pub fn write_output(out: Option<&std::path::Path>, bytes: &[u8]) -> ExitCode {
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

#[cfg(test)]
mod tests {
    use super::*;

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
