//! Why a grid search found no path: the refused moves at the edge of the region it
//! could reach, by the constraint that refused them.

use super::setup::{Connectivity, GridSetup};
use crate::plan::cost::{CellVerdict, MOVES, cell_verdict};
use crate::plan::error::{BlockedBy, NoPathReport};
use crate::plan::zones;
use crate::terrain::Terrain;

/// Classifies the moves out of the reachable region that the constraints refused.
pub(super) fn explain(
    terrain: &Terrain,
    p: &GridSetup,
    closed: impl Fn(usize) -> bool,
) -> NoPathReport {
    let grid = &terrain.grid;
    let (rows, cols, s) = (grid.rows(), grid.cols(), grid.cell_size());
    let z = grid.heights();
    let max_slope = p.constraints.max_slope_deg;
    let max_step = p.constraints.max_step_m.unwrap_or(f64::INFINITY);
    let nmoves = if p.connectivity == Connectivity::Eight {
        8
    } else {
        4
    };
    let overlay = p.overlay.as_deref();
    let open = |j: usize| overlay.is_none_or(|o| !o.is_closed(j));
    let ok = |j: usize| cell_verdict(terrain, max_slope, j) == CellVerdict::Ok && open(j);
    let mut blocked = BlockedBy::default();
    let mut reachable = 0u64;
    let mut nearest = (f64::INFINITY, p.start);
    for i in (0..grid.len()).filter(|&i| closed(i)) {
        reachable += 1;
        let (r, c) = (i / cols, i % cols);
        let d = s
            * (((r as f64 - p.goal.0 as f64).powi(2)) + (c as f64 - p.goal.1 as f64).powi(2))
                .sqrt();
        if d < nearest.0 {
            nearest = (d, (r, c));
        }
        for (m, &(dr, dc)) in MOVES.iter().enumerate().take(nmoves) {
            let (nr, nc) = (r as isize + dr, c as isize + dc);
            if nr < 0 || nc < 0 || nr as usize >= rows || nc as usize >= cols {
                continue;
            }
            let j = nr as usize * cols + nc as usize;
            if closed(j) {
                continue;
            }
            match cell_verdict(terrain, max_slope, j) {
                CellVerdict::Missing => blocked.nodata += 1,
                CellVerdict::NoNormal => blocked.no_normal += 1,
                CellVerdict::TooSteep { .. } => blocked.slope += 1,
                CellVerdict::Ok if !open(j) => match overlay.map_or(0, |o| o.closed[j]) {
                    zones::KEEP_OUT => blocked.keep_out += 1,
                    zones::CLEARANCE => blocked.clearance += 1,
                    _ => blocked.layer += 1,
                },
                CellVerdict::Ok => {
                    if m >= 4 && !(ok(r * cols + nc as usize) && ok(nr as usize * cols + c)) {
                        blocked.corner += 1;
                    } else if (z[j] - z[i]).abs() > max_step {
                        blocked.step += 1;
                    }
                }
            }
        }
    }
    NoPathReport {
        reachable_cells: reachable,
        nearest_cell: [nearest.1.0, nearest.1.1],
        nearest_distance_m: nearest.0,
        blocked_by: blocked,
    }
}
