//! What a plan will allocate, estimated before the job is accepted, so that a request
//! the server cannot afford is refused up front (413) instead of taking the process
//! down half-way through.
//!
//! The figures are upper-bound-ish per-unit costs of the structures each planner
//! allocates (see `search::best_first`, `sampling`), not measurements; they are kept
//! deliberately on the high side.

use super::PlanRequest;
use super::request::Algorithm;
use super::sampling::SamplingParams;

/// Bytes per terrain cell of the grid search: cost and open/closed flag in one word
/// (8; no parent, the grid is reversible), and an allowance of one open-list entry
/// (key and state, 16 with padding) per cell for the queue at its largest.
pub const GRID_SEARCH_BYTES_PER_CELL: u64 = 8 + 16;
/// Bytes per cell of Theta*-RRT's any-angle guide search (cost, parent, closed flag).
pub const GUIDE_BYTES_PER_CELL: u64 = 8 + 4 + 1;
/// Bytes per cell of `hybrid-astar`: its 2-D heuristic is the same engine over the
/// grid (as [`GRID_SEARCH_BYTES_PER_CELL`], plus a parent (4): that reversed space
/// keeps them) plus a traversability mask byte. The SE(2)
/// states live in the engine's sparse layout and grow with the states reached
/// (bounded by the time limit), not with the cells; they are not counted here.
pub const HYBRID_BYTES_PER_CELL: u64 = GRID_SEARCH_BYTES_PER_CELL + 4 + 1;
/// Bytes per tree vertex of the RRT family: position and height (24), parent and cost
/// (12), the k-d tree's copy (24), children lists and the rewiring scratch (~68).
pub const TREE_BYTES_PER_VERTEX: u64 = 128;

/// Bytes per cell of a cost-distance search (reachability, matrix, tour): the grid
/// search's, plus a parent (4: the virtual source makes the space one-way), the
/// cost raster (8), the predecessor codes (1) and the target mask (1).
pub const COST_DISTANCE_BYTES_PER_CELL: u64 = GRID_SEARCH_BYTES_PER_CELL + 4 + 8 + 1 + 1;

/// What a job is estimated to need, and which input drives most of it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MemoryEstimate {
    pub bytes: u64,
    /// Bytes that grow with the terrain's cells.
    pub per_cell_bytes: u64,
    /// Bytes that grow with the iteration cap (sampling planners).
    pub per_iteration_bytes: u64,
    /// The request field to change to need less: `terrain` or `planner.max_iterations`.
    pub driven_by: &'static str,
}

/// Estimates the planning memory of `req` on a terrain of `cells` cells (the terrain
/// itself is not counted: stored terrains live in the bounded cache, inline ones
/// are bounded by the body and cell limits). Call after validation.
pub fn estimate(cells: usize, req: &PlanRequest) -> MemoryEstimate {
    let cells = cells as u64;
    let (per_cell_bytes, per_iteration_bytes) = match SamplingParams::resolve(req) {
        None if req.planner.algorithm == Algorithm::HybridAstar => {
            (cells.saturating_mul(HYBRID_BYTES_PER_CELL), 0)
        }
        // A two-sided search keeps a cost word (and an open list) per side.
        None if super::grid::two_sided_wanted(req.planner.bidirectional, cells as usize) => {
            (cells.saturating_mul(2 * GRID_SEARCH_BYTES_PER_CELL), 0)
        }
        None => (cells.saturating_mul(GRID_SEARCH_BYTES_PER_CELL), 0),
        Some(p) => {
            let guide = if p.algorithm == Algorithm::ThetaRrt {
                cells.saturating_mul(GUIDE_BYTES_PER_CELL)
            } else {
                0
            };
            // One vertex per iteration at most, plus the start.
            (
                guide,
                (p.max_iterations.saturating_add(1)).saturating_mul(TREE_BYTES_PER_VERTEX),
            )
        }
    };
    MemoryEstimate {
        bytes: per_cell_bytes.saturating_add(per_iteration_bytes),
        per_cell_bytes,
        per_iteration_bytes,
        driven_by: if per_iteration_bytes > per_cell_bytes {
            "planner.max_iterations"
        } else {
            "terrain"
        },
    }
}

/// [`estimate`] for the cost-distance tasks (the searches run one at a time).
pub fn estimate_cost_distance(cells: usize) -> MemoryEstimate {
    let per_cell_bytes = (cells as u64).saturating_mul(COST_DISTANCE_BYTES_PER_CELL);
    MemoryEstimate {
        bytes: per_cell_bytes,
        per_cell_bytes,
        per_iteration_bytes: 0,
        driven_by: "terrain",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grids_grow_with_cells_and_trees_with_iterations() {
        let mut grid = PlanRequest::default();
        grid.planner.bidirectional = Some(false);
        let small = estimate(100, &grid);
        let large = estimate(1_000_000, &grid);
        assert_eq!(large.bytes, 10_000 * small.bytes);
        assert_eq!(large.driven_by, "terrain");
        assert_eq!(large.per_iteration_bytes, 0);
        let mut two = PlanRequest::default();
        two.planner.bidirectional = Some(true);
        assert_eq!(estimate(100, &two).bytes, 2 * small.bytes);
        // By default, large terrains are searched from both ends, small ones not.
        two.planner.bidirectional = None;
        assert_eq!(estimate(1_000_000, &two).bytes, 2 * large.bytes);
        assert_eq!(estimate(100, &two).bytes, small.bytes);

        let mut rrt = PlanRequest::default();
        rrt.planner.algorithm = Algorithm::RrtStar;
        rrt.planner.max_iterations = Some(1_000_000);
        let e = estimate(100, &rrt);
        assert_eq!(e.per_cell_bytes, 0);
        assert_eq!(e.per_iteration_bytes, 1_000_001 * TREE_BYTES_PER_VERTEX);
        assert_eq!(e.driven_by, "planner.max_iterations");
        rrt.planner.max_iterations = Some(10);
        assert!(estimate(100, &rrt).bytes < e.bytes);

        // Theta*-RRT pays for its guide search over the grid as well.
        rrt.planner.algorithm = Algorithm::ThetaRrt;
        let t = estimate(1_000_000, &rrt);
        assert_eq!(t.per_cell_bytes, 1_000_000 * GUIDE_BYTES_PER_CELL);

        let mut hybrid = PlanRequest::default();
        hybrid.planner.algorithm = Algorithm::HybridAstar;
        let h = estimate(1_000_000, &hybrid);
        assert_eq!(h.per_cell_bytes, 1_000_000 * HYBRID_BYTES_PER_CELL);
        assert_eq!(h.driven_by, "terrain");
    }
}
