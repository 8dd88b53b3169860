//! The source cell of the cost-distance figures, shared by `reach_timing` and
//! `benches/reach.rs` (each includes this file with `#[path]`), so both time the
//! same search.

use rover_planner::terrain::Terrain;

/// The traversable cell (slope no steeper than `max_slope_deg`) nearest the
/// terrain's centre, the first in row-major order among equally near ones.
pub fn source(t: &Terrain, max_slope_deg: f64) -> (usize, usize) {
    let (rows, cols) = (t.grid.rows(), t.grid.cols());
    let (cr, cc) = (rows as i64 / 2, cols as i64 / 2);
    (0..rows * cols)
        .filter(|&i| t.layers.slope_deg(i) <= max_slope_deg)
        .min_by_key(|&i| {
            let (dr, dc) = ((i / cols) as i64 - cr, (i % cols) as i64 - cc);
            (dr * dr + dc * dc, i)
        })
        .map(|i| (i / cols, i % cols))
        .expect("a traversable cell")
}
