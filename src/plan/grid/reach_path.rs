//! The path result of a cell of a cost-distance raster: the cells walked back
//! through its predecessors ([`super::reach::path_in`]) made into the same body a
//! path job returns, waypoint table, statistics and energy and time included.

use super::setup::Connectivity;
use crate::plan::objective::PathCosts;
use crate::plan::output::{Draft, Extras, PlanOutput, endpoint_at};
use crate::plan::request::Algorithm;
use crate::terrain::Terrain;
use std::time::Instant;

/// The search a raster came from, as its path results report it.
#[derive(Debug, Clone)]
pub struct RasterSearch {
    pub algorithm: Algorithm,
    pub connectivity: Connectivity,
    pub costs: PathCosts,
}

/// The result body of the path `cells` (source first) whose cost the raster gives
/// as `cost`: optimal, since the raster is the exact cost-to-come.
pub fn path_output(
    terrain: &Terrain,
    search: &RasterSearch,
    cells: &[(usize, usize)],
    cost: f64,
    waypoints: usize,
) -> PlanOutput {
    let t0 = Instant::now();
    let grid = &terrain.grid;
    let points: Vec<[f64; 3]> = cells
        .iter()
        .map(|&(r, c)| {
            let (x, y) = grid.xy(r, c);
            [x, y, grid.heights()[grid.index(r, c)]]
        })
        .collect();
    let first = cells[0];
    let last = *cells.last().unwrap_or(&first);
    let mut out = Draft {
        points,
        cells: Some(cells.iter().map(|&(r, c)| [r, c]).collect()),
        cost,
        optimal: true,
        suboptimality_bound: Some(1.0),
        start: endpoint_at(terrain, first),
        goal: endpoint_at(terrain, last),
        expanded: 0,
        algorithm: search.algorithm,
        connectivity: Some(search.connectivity.neighbours()),
        bidirectional: false,
        extras: Extras::default(),
    }
    .assemble(terrain, waypoints, t0);
    (out.path.energy_wh, out.path.time_s) = search.costs.of_path(&out.path.points);
    out.cost_parameters = search.costs.params.clone();
    out
}
