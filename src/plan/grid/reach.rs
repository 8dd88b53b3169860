//! Cost-distance: the exact cost-to-come of every cell from one source or several,
//! under any cost model with its zones and layers, by the one engine's Dijkstra.
//! The core of "where can the rover get" (reachability maps, isochrones, matrices).
//!
//! Several sources become one search from a virtual state joined to each source.
//! Its edges carry what makes the models' potential work across sources:
//! `energy-v1` searches reduced costs `c + phi(a) - phi(b)` (non-negative even
//! with regeneration), and the true cost from source s is the reduced one plus
//! `phi(v) - phi(s)`. Giving the edge to s the cost `M - (phi(s) - phi(s0))` (with
//! `M` the largest such difference, so every edge is >= 0) makes the search's
//! cost at v equal `min_s true(s, v) + M + phi(s0) - phi(v)`, from which the true
//! minimum is taken back exactly. For `reference-v1` and `time-v1` phi is 0 and the
//! edges cost nothing.

use super::objective::MoveCost;
use super::run::{WithObjective, with_objective};
use super::setup::GridSetup;
use super::space::GridSpace;
use crate::plan::request::Algorithm;
use crate::plan::search::{self, Budget, Outcome, SearchSpace, Settings, StopReason, Visit};
use crate::terrain::Terrain;

/// The cost-to-come of every cell (row 0 = south), `INFINITY` where no source
/// reaches it (or beyond `max_cost`).
#[derive(Debug, Clone)]
pub struct CostRaster {
    pub rows: usize,
    pub cols: usize,
    pub cost: Vec<f64>,
    /// Cells expanded by the search.
    pub expanded: u64,
}

/// The grid joined to a virtual state (index `cells`) with an edge to each source.
struct Sources<'a, O: MoveCost> {
    grid: GridSpace<'a, O>,
    cells: u32,
    /// (source state, edge cost).
    edges: Vec<(u32, f64)>,
}

impl<O: MoveCost> SearchSpace for Sources<'_, O> {
    type Payload = ();

    fn num_states(&self) -> usize {
        self.cells as usize + 1
    }

    fn heuristic(&self, _: u32, _: &()) -> f64 {
        0.0
    }

    fn is_goal(&self, _: u32) -> bool {
        false
    }

    fn expand(&self, state: u32, payload: &(), emit: &mut impl FnMut(u32, f64, ())) {
        if state == self.cells {
            for &(s, c) in &self.edges {
                emit(s, c, ());
            }
        } else {
            self.grid.expand(state, payload, emit);
        }
    }

    #[inline(always)]
    fn expand_into(&self, state: u32, payload: &(), v: &mut impl Visit<()>) {
        if state == self.cells {
            for &(s, c) in &self.edges {
                v.offer(s, c, ());
            }
        } else {
            self.grid.expand_into(state, payload, v);
        }
    }

    #[inline(always)]
    fn prefetch(&self, state: u32) {
        if state != self.cells {
            self.grid.prefetch(state);
        }
    }
}

/// The cost-to-come from `sources` (cells that must be passable) of every cell the
/// setup's model, limits and overlay let the rover reach; cells whose cost exceeds
/// `max_cost` are left unreached.
pub fn cost_to_come(
    terrain: &Terrain,
    p: &GridSetup,
    sources: &[(usize, usize)],
    max_cost: Option<f64>,
    budget: &Budget,
) -> Result<CostRaster, StopReason> {
    struct Reach<'a> {
        terrain: &'a Terrain,
        p: &'a GridSetup,
        sources: &'a [(usize, usize)],
        max_cost: Option<f64>,
        budget: &'a Budget,
    }
    impl WithObjective for Reach<'_> {
        type Out = Result<CostRaster, StopReason>;
        fn run<O: MoveCost>(self, obj: O) -> Self::Out {
            reach_with(
                self.terrain,
                self.p,
                self.sources,
                self.max_cost,
                self.budget,
                obj,
            )
        }
    }
    // Dijkstra: the grid's own heuristic (which `expand_into` hands the engine
    // with each move) is zero.
    let dijkstra = GridSetup {
        algorithm: Algorithm::Dijkstra,
        ..p.clone()
    };
    let p = &dijkstra;
    with_objective(
        terrain,
        p,
        Reach {
            terrain,
            p,
            sources,
            max_cost,
            budget,
        },
    )
}

fn reach_with<O: MoveCost>(
    terrain: &Terrain,
    p: &GridSetup,
    sources: &[(usize, usize)],
    max_cost: Option<f64>,
    budget: &Budget,
    obj: O,
) -> Result<CostRaster, StopReason> {
    let grid = &terrain.grid;
    let z = grid.heights();
    let n = grid.len();
    let ids: Vec<usize> = sources.iter().map(|&(r, c)| grid.index(r, c)).collect();
    let z0 = z[ids[0]];
    // phi(s) - phi(s0) per source, and the largest of them.
    let rel: Vec<f64> = ids.iter().map(|&i| obj.offset(z0, z[i])).collect();
    let m = rel.iter().copied().fold(0.0, f64::max);
    // The engine reads a cost of 0 as "not reached": the smallest positive edge
    // stands in for 0, and is taken back below.
    let edges = ids
        .iter()
        .zip(&rel)
        .map(|(&i, &r)| (i as u32, (m - r).max(f64::MIN_POSITIVE)))
        .collect();
    let space = Sources {
        grid: GridSpace::with(terrain, p, obj),
        cells: n as u32,
        edges,
    };
    let settings = Settings {
        weight: 1.0,
        consistent: true,
    };
    let report = search::best_first(&space, n as u32, (), settings, budget);
    if let Outcome::Stopped(reason) = report.outcome {
        return Err(reason);
    }
    // A source's own cost comes out as 0 up to rounding (it may be below 0 where
    // regeneration brings the rover down to it from another source more cheaply).
    let cost: Vec<f64> = (0..n)
        .map(|v| {
            if !report.closed(v as u32) {
                return f64::INFINITY;
            }
            let g = report.g(v as u32) - m + obj.offset(z0, z[v]);
            if max_cost.is_some_and(|b| g > b) {
                f64::INFINITY
            } else {
                g
            }
        })
        .collect();
    Ok(CostRaster {
        rows: grid.rows(),
        cols: grid.cols(),
        cost,
        expanded: report.expanded,
    })
}
