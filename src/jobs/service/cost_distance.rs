//! Running the cost-distance tasks on a prepared grid setup: `reachability` (one
//! search from all sources, its raster kept for the store) and `matrix` (one
//! search per source, stopped once its targets are settled).

use crate::jobs::cost_distance::{
    MatrixResult, ReachabilityOut, ReachabilityResult, StoredRaster, matrix_out, summary, unit,
};
use crate::jobs::problem::Problem;
use crate::plan::error::PlanError;
use crate::plan::grid::matrix::matrix;
use crate::plan::grid::reach::{Until, cost_to_come};
use crate::plan::grid::setup::GridSetup;
use crate::plan::output::{PlanStats, endpoint_at};
use crate::plan::request::Algorithm;
use crate::plan::search::{Budget, StopReason};
use crate::terrain::Terrain;
use std::time::Instant;

fn stopped(reason: StopReason) -> Problem {
    PlanError::Stopped {
        reason,
        expanded: 0,
    }
    .into()
}

fn stats(p: &GridSetup, expanded: u64, t0: Instant) -> PlanStats {
    PlanStats {
        expanded,
        plan_ms: t0.elapsed().as_secs_f64() * 1e3,
        algorithm: Algorithm::Dijkstra,
        connectivity: Some(p.connectivity.neighbours()),
        bidirectional: false,
    }
}

/// The sources of a reachability setup: its start, then its `via`.
fn sources(p: &GridSetup) -> Vec<(usize, usize)> {
    std::iter::once(p.start)
        .chain(p.via.iter().copied())
        .collect()
}

/// The cost-to-come of every cell from the setup's sources, as far as `max_cost`.
pub(super) fn reachability(
    terrain: &Terrain,
    p: &GridSetup,
    max_cost: Option<f64>,
    isochrones: &[f64],
    budget: &Budget,
) -> Result<(ReachabilityResult, StoredRaster), Problem> {
    let t0 = Instant::now();
    let from = sources(p);
    let until = Until {
        max_cost,
        ..Until::default()
    };
    let raster = cost_to_come(terrain, p, &from, &until, budget).map_err(stopped)?;
    let g = &terrain.grid;
    let (reached_cells, max_reached_cost, counts) = summary(&raster, isochrones, g.cell_size());
    let out = ReachabilityResult {
        reachability: ReachabilityOut {
            sources: from.iter().map(|&c| endpoint_at(terrain, c)).collect(),
            cost_model: p.model,
            unit: unit(p.model).into(),
            max_cost,
            reached_cells,
            max_reached_cost,
            isochrones: counts,
            rows: g.rows(),
            cols: g.cols(),
            cell_size_m: g.cell_size(),
            origin: g.origin(),
        },
        stats: stats(p, raster.expanded, t0),
        cost_parameters: p.costs.params.clone(),
        crs: g.crs().cloned(),
    };
    Ok((out, StoredRaster::of(raster)))
}

/// The matrix from the setup's first `n_sources` stops (start, then `via`) to the
/// rest of its `via`.
pub(super) fn cost_matrix(
    terrain: &Terrain,
    p: &GridSetup,
    n_sources: usize,
    paths: bool,
    budget: &Budget,
) -> Result<MatrixResult, Problem> {
    let t0 = Instant::now();
    let stops = sources(p);
    let (from, to) = stops.split_at(n_sources.min(stops.len()));
    let m = matrix(terrain, p, from, to, budget).map_err(stopped)?;
    let ends = |cells: &[(usize, usize)]| cells.iter().map(|&c| endpoint_at(terrain, c)).collect();
    Ok(MatrixResult {
        matrix: matrix_out(&m, ends(from), ends(to), paths),
        stats: stats(p, m.expanded, t0),
        cost_parameters: p.costs.params.clone(),
        crs: terrain.grid.crs().cloned(),
    })
}
