//! `rover-planner terrain`: import, inspect and render a terrain file offline.

use super::common::{FileOptions, Limits, problem_exit, write_output};
use crate::jobs::Problem;
use clap::{Args, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Subcommand)]
pub enum TerrainCommand {
    /// Read a terrain file, print its stats and id, and optionally convert it.
    Import(ImportArgs),
    /// Print the terrain's stats (as `GET /v1/terrains/{id}` shows them) as JSON.
    Info(TerrainArgs),
    /// Write a map figure (PNG, or SVG for `.svg`): hillshaded elevation with its
    /// colour bar, or slope classes at a limit.
    Render(RenderArgs),
}

#[derive(Args)]
pub struct TerrainArgs {
    /// Terrain file in any format `POST /v1/terrains` takes, or `-` for JSON on
    /// standard input.
    #[arg(long)]
    terrain: String,
    #[command(flatten)]
    file: FileOptions,
    #[command(flatten)]
    limits: Limits,
}

#[derive(Args)]
pub struct ImportArgs {
    #[command(flatten)]
    terrain: TerrainArgs,
    /// Write the heights here, in the format its extension names: .json (a grid,
    /// with its crs), .tif (GeoTIFF with georeference and CRS), .asc (ESRI ASCII,
    /// centre convention) or .f32 (raw, row 0 = south first).
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(Args)]
pub struct RenderArgs {
    #[command(flatten)]
    terrain: TerrainArgs,
    /// Where to write the map: SVG when the name ends in `.svg`, else PNG.
    #[arg(long)]
    out: PathBuf,
    /// Draw cells as traversable or not at this slope, degrees.
    #[arg(long)]
    max_slope_deg: Option<f64>,
}

pub fn terrain(cmd: TerrainCommand) -> ExitCode {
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
                    Some("tif") | Some("tiff") => match crate::terrain::io::geotiff_write::write(
                        g.rows(),
                        g.cols(),
                        g.cell_size(),
                        g.origin(),
                        g.heights(),
                        g.crs(),
                    ) {
                        Ok(b) => b,
                        Err(m) => {
                            let p = Problem::invalid(vec![crate::field::FieldError::new("out", m)]);
                            return problem_exit(&p, 2);
                        }
                    },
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
                            crs: g
                                .crs()
                                .map(|c| c.code.clone().unwrap_or_else(|| c.proj.clone())),
                        };
                        serde_json::to_vec(&grid).expect("grids serialize")
                    }
                    _ => {
                        eprintln!("--out must end in .asc, .f32, .tif or .json");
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
                ..Default::default()
            };
            let bytes = if r.out.extension().is_some_and(|e| e == "svg") {
                crate::render::map_svg(&t, None, &opts).into_bytes()
            } else {
                crate::render::map_png(&t, None, &opts)
            };
            write_output(Some(&r.out), &bytes)
        }
    }
}
