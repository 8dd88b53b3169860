//! Cost matrices: the optimal path between every source and every target, with
//! its cost under the job's model and the `energy_wh`, `time_s` and length every
//! path result reports. One cost-distance search per source ([`super::reach`]),
//! stopped once its targets are settled; each target's path is then walked back through that search's costs.

use super::reach::{Until, cost_to_come, path_to};
use super::setup::GridSetup;
use crate::plan::search::{Budget, StopReason};
use crate::terrain::Terrain;

/// One source-target pair's optimal path.
#[derive(Debug, Clone, PartialEq)]
pub struct MatrixEntry {
    /// Under the job's cost model (exact: the cost-distance search's).
    pub cost: f64,
    /// Horizontal length of the cell path, m.
    pub length_m: f64,
    pub energy_wh: f64,
    pub time_s: f64,
    /// The path's cells, source first.
    pub cells: Vec<(usize, usize)>,
    /// Their centres `[x, y, z]`, m.
    pub points: Vec<[f64; 3]>,
}

/// `entries[i][j]`: from `sources[i]` to `targets[j]`, `None` where unreachable.
#[derive(Debug, Clone, PartialEq)]
pub struct Matrix {
    pub entries: Vec<Vec<Option<MatrixEntry>>>,
    /// Cells expanded over all the searches.
    pub expanded: u64,
}

/// The matrix of `sources` x `targets` (all passable cells) under the setup.
pub fn matrix(
    terrain: &Terrain,
    p: &GridSetup,
    sources: &[(usize, usize)],
    targets: &[(usize, usize)],
    budget: &Budget,
) -> Result<Matrix, StopReason> {
    let grid = &terrain.grid;
    let mut expanded = 0;
    let mut entries = Vec::with_capacity(sources.len());
    // Each search stops once its targets are settled.
    let until = Until {
        max_cost: None,
        settled: targets.to_vec(),
        ..Until::default()
    };
    for &s in sources {
        let raster = cost_to_come(terrain, p, &[s], &until, budget)?;
        expanded += raster.expanded;
        let row = targets
            .iter()
            .map(|&t| {
                let cells = path_to(&raster, t)?;
                let points: Vec<[f64; 3]> = cells
                    .iter()
                    .map(|&(r, c)| {
                        let (x, y) = grid.xy(r, c);
                        [x, y, grid.heights()[grid.index(r, c)]]
                    })
                    .collect();
                let length_m = points
                    .windows(2)
                    .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
                    .sum();
                let (energy_wh, time_s) = p.costs.of_path(&points);
                Some(MatrixEntry {
                    cost: raster.cost[grid.index(t.0, t.1)],
                    length_m,
                    energy_wh,
                    time_s,
                    cells,
                    points,
                })
            })
            .collect();
        entries.push(row);
    }
    Ok(Matrix { entries, expanded })
}
