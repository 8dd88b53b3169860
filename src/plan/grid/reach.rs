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
/// reaches it (or beyond `max_cost`), and what finds the path to any cell without
/// a new search ([`path_to`]).
#[derive(Debug, Clone)]
pub struct CostRaster {
    pub rows: usize,
    pub cols: usize,
    pub cost: Vec<f64>,
    /// Cells expanded by the search.
    pub expanded: u64,
    /// The search's own (reduced) cost per cell, `INFINITY` where not settled: a
    /// cell's predecessor is a neighbour whose cost plus the move's is exactly it.
    reduced: Vec<f64>,
    /// Per source cell, the cost of its edge from the virtual state.
    sources: Vec<(usize, f64)>,
}

/// When a cost-distance search may stop before it has settled every cell.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Until {
    /// Cells costing more are left unreached (the search itself does not stop
    /// early for it yet).
    pub max_cost: Option<f64>,
    /// Stop once all of these are settled (a matrix's targets); empty: never.
    pub settled: Vec<(usize, usize)>,
}

/// The grid joined to a virtual state (index `cells`) with an edge to each source.
struct Sources<'a, O: MoveCost> {
    grid: GridSpace<'a, O>,
    cells: u32,
    /// (source state, edge cost).
    edges: Vec<(u32, f64)>,
    /// Per cell, whether it is a target still to settle (empty without targets).
    targets: Vec<bool>,
    /// Targets not yet settled: the search is over at 0.
    left: std::cell::Cell<usize>,
}

impl<O: MoveCost> SearchSpace for Sources<'_, O> {
    type Payload = ();

    fn num_states(&self) -> usize {
        self.cells as usize + 1
    }

    fn heuristic(&self, _: u32, _: &()) -> f64 {
        0.0
    }

    /// Called once per settled state: counts the targets down.
    fn is_goal(&self, state: u32) -> bool {
        if self.targets.get(state as usize) == Some(&true) {
            self.left.set(self.left.get() - 1);
            return self.left.get() == 0;
        }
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
/// setup's model, limits and overlay let the rover reach, as far as `until` says
/// (cells not settled are left unreached).
pub fn cost_to_come(
    terrain: &Terrain,
    p: &GridSetup,
    sources: &[(usize, usize)],
    until: &Until,
    budget: &Budget,
) -> Result<CostRaster, StopReason> {
    struct Reach<'a> {
        terrain: &'a Terrain,
        p: &'a GridSetup,
        sources: &'a [(usize, usize)],
        until: &'a Until,
        budget: &'a Budget,
    }
    impl WithObjective for Reach<'_> {
        type Out = Result<CostRaster, StopReason>;
        fn run<O: MoveCost>(self, obj: O) -> Self::Out {
            reach_with(
                self.terrain,
                self.p,
                self.sources,
                self.until,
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
            until,
            budget,
        },
    )
}

fn reach_with<O: MoveCost>(
    terrain: &Terrain,
    p: &GridSetup,
    sources: &[(usize, usize)],
    until: &Until,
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
    let edges: Vec<(u32, f64)> = ids
        .iter()
        .zip(&rel)
        .map(|(&i, &r)| (i as u32, (m - r).max(f64::MIN_POSITIVE)))
        .collect();
    let mut targets = Vec::new();
    if !until.settled.is_empty() {
        targets = vec![false; n];
        for &(r, c) in &until.settled {
            targets[grid.index(r, c)] = true;
        }
    }
    let left = targets.iter().filter(|&&t| t).count();
    let space = Sources {
        grid: GridSpace::with(terrain, p, obj),
        cells: n as u32,
        edges: edges.clone(),
        targets,
        left: std::cell::Cell::new(left),
    };
    let settings = Settings {
        weight: 1.0,
        consistent: true,
    };
    let report = search::best_first(&space, n as u32, (), settings, budget);
    // The last target to settle ends the search before it is marked closed.
    let last = match &report.outcome {
        Outcome::Stopped(reason) => return Err(*reason),
        Outcome::Found { path, .. } => path.last().copied(),
        Outcome::Exhausted => None,
    };
    let settled = |v: u32| report.closed(v) || Some(v) == last;
    // A source's own cost comes out as 0 up to rounding (it may be below 0 where
    // regeneration brings the rover down to it from another source more cheaply).
    let cost: Vec<f64> = (0..n)
        .map(|v| {
            if !settled(v as u32) {
                return f64::INFINITY;
            }
            let g = report.g(v as u32) - m + obj.offset(z0, z[v]);
            if until.max_cost.is_some_and(|b| g > b) {
                f64::INFINITY
            } else {
                g
            }
        })
        .collect();
    let reduced = (0..n as u32)
        .map(|v| {
            if settled(v) {
                report.g(v)
            } else {
                f64::INFINITY
            }
        })
        .collect();
    Ok(CostRaster {
        rows: grid.rows(),
        cols: grid.cols(),
        cost,
        expanded: report.expanded,
        reduced,
        sources: edges.iter().map(|&(s, c)| (s as usize, c)).collect(),
    })
}

/// The cells of a cheapest path from a source to `target` (source first), or
/// `None` where the raster has no cost: walked back through the settled costs,
/// each step to a neighbour whose cost plus the move's equals the current cost
/// exactly, as the search computed it (a cost of 0 being the smallest positive
/// step, such neighbours may cost the same). `p` must be the setup the raster came from.
pub fn path_to(
    terrain: &Terrain,
    p: &GridSetup,
    raster: &CostRaster,
    target: (usize, usize),
) -> Option<Vec<(usize, usize)>> {
    struct Walk<'a> {
        terrain: &'a Terrain,
        p: &'a GridSetup,
        raster: &'a CostRaster,
        target: (usize, usize),
    }
    impl WithObjective for Walk<'_> {
        type Out = Option<Vec<(usize, usize)>>;
        fn run<O: MoveCost>(self, obj: O) -> Self::Out {
            walk(self.terrain, self.p, self.raster, self.target, obj)
        }
    }
    // Only move costs are read here, which no heuristic touches: the setup as is.
    with_objective(
        terrain,
        p,
        Walk {
            terrain,
            p,
            raster,
            target,
        },
    )
}

fn walk<O: MoveCost>(
    terrain: &Terrain,
    p: &GridSetup,
    raster: &CostRaster,
    target: (usize, usize),
    obj: O,
) -> Option<Vec<(usize, usize)>> {
    let grid = &terrain.grid;
    let v = grid.index(target.0, target.1);
    if !raster.cost.get(v)?.is_finite() {
        return None;
    }
    let space = GridSpace::with(terrain, p, obj);
    let g = &raster.reduced;
    let (rows, cols) = (grid.rows() as isize, grid.cols() as isize);
    let mut path = vec![v];
    let mut cur = v;
    loop {
        if raster.sources.iter().any(|&(s, c)| s == cur && c == g[cur]) {
            break;
        }
        let (r, c) = grid.cell_of(cur);
        let mut prev = None;
        'scan: for dr in -1isize..=1 {
            for dc in -1isize..=1 {
                let (nr, nc) = (r as isize + dr, c as isize + dc);
                if (dr, dc) == (0, 0) || nr < 0 || nc < 0 || nr >= rows || nc >= cols {
                    continue;
                }
                let u = grid.index(nr as usize, nc as usize);
                // Equal costs too: a move of no energy (a descent steep enough
                // to roll down) costs the smallest positive step, lost in the sum.
                if g[u].is_nan() || g[u] > g[cur] {
                    continue;
                }
                space.expand(u as u32, &(), &mut |j, step, ()| {
                    if prev.is_none() && j as usize == cur && g[u] + step == g[cur] {
                        prev = Some(u);
                    }
                });
                if prev.is_some() {
                    break 'scan;
                }
            }
        }
        // Every settled cell but a source has such a neighbour: its cost was set
        // as one's cost plus a move. Costs never rise along the walk, and a level
        // stretch is a strict descent in height (a move of no energy), so the walk
        // cannot cycle; the length cap only guards against a broken invariant.
        cur = prev?;
        path.push(cur);
        if path.len() > g.len() {
            return None;
        }
    }
    path.reverse();
    Some(path.into_iter().map(|i| grid.cell_of(i)).collect())
}
