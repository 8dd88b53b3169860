//! The corner-to-corner problem the speed figures use, shared by `plan_timing`,
//! `peer_weights` and `benches/grid_planners.rs` (each includes this file with
//! `#[path]`), so all three plan between the same two cells.

use rover_planner::terrain::Terrain;

/// The first and the last `i` whose diagonal cell `(i, i)` is no steeper than
/// `max_slope_deg`: the traversable cells nearest the two corners along the
/// diagonal (a fractal's corner cell itself may be too steep).
pub fn endpoints(t: &Terrain, max_slope_deg: f64) -> (usize, usize) {
    let n = t.grid.rows().min(t.grid.cols());
    let ok = |i: usize| t.layers.slope_deg(t.grid.index(i, i)) <= max_slope_deg;
    let first = (0..n).find(|&i| ok(i));
    let last = (0..n).rev().find(|&i| ok(i));
    first.zip(last).expect("a traversable cell on the diagonal")
}
