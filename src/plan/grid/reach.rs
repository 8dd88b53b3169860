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
use crate::plan::cost::MOVES;
use crate::plan::request::Algorithm;
use crate::plan::search::{self, Budget, Outcome, SearchSpace, Settings, StopReason, Visit};
use crate::terrain::Terrain;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The cost-to-come of every cell (row 0 = south), `INFINITY` where no source
/// reaches it (or beyond `max_cost`), and per cell the move its cheapest path
/// arrives by, so the path to any cell needs no new search ([`path_to`]).
#[derive(Debug, Clone, PartialEq)]
pub struct CostRaster {
    pub rows: usize,
    pub cols: usize,
    pub cost: Vec<f64>,
    /// Per cell, where its cheapest path comes from: [`from_code`] of the
    /// predecessor's offset, [`SOURCE`] at a source, [`UNREACHED`] elsewhere.
    pub from: Vec<u8>,
    /// Cells expanded by the search.
    pub expanded: u64,
}

/// [`CostRaster::from`] of a source cell.
pub const SOURCE: u8 = 254;
/// [`CostRaster::from`] of a cell no path reaches.
pub const UNREACHED: u8 = 255;

/// The code of a predecessor at row and column offsets `(dr, dc)`, each in -2..=2.
pub fn from_code(dr: isize, dc: isize) -> u8 {
    ((dr + 2) * 5 + (dc + 2)) as u8
}

/// The offsets a predecessor code stands for (`None` for [`SOURCE`] and
/// [`UNREACHED`]).
pub fn from_offset(code: u8) -> Option<(isize, isize)> {
    (code < 25).then(|| (code as isize / 5 - 2, code as isize % 5 - 2))
}

/// When a cost-distance search may stop before it has settled every cell.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Until {
    /// Cells costing more are left unreached, and the search stops once every
    /// cell still open must cost more. A cell is reached only along paths that
    /// stay within the bound all the way (with `energy-v1`'s regeneration a path
    /// may cost less at its end than half way).
    pub max_cost: Option<f64>,
    /// Stop once all of these are settled (a matrix's targets); empty: never.
    pub settled: Vec<(usize, usize)>,
    /// Threads a search without targets under a symmetric model (`reference-v1`,
    /// `time-v1`, no zones) settles each bucket on
    /// ([`search::parallel`]); 0: [`search::default_threads`]. The result is the
    /// same on any number. Other searches run on the calling thread alone.
    pub threads: usize,
}

/// The grid joined to a virtual state (index `cells`) with an edge to each source
/// and back, of the same cost, so the space is reversible where the grid is. A
/// state's payload is the [`CostRaster::from`] code of the move its cost came by.
struct Sources<'a, O: MoveCost> {
    grid: GridSpace<'a, O>,
    cells: u32,
    cols: usize,
    /// (source state, edge cost).
    edges: Vec<(u32, f64)>,
    /// Per cell, whether it is a target still to settle (empty without targets).
    targets: Vec<bool>,
    /// Targets not yet settled: the search is over at 0 (atomic only so that the
    /// space may be shared by the parallel settle, which has no targets).
    left: AtomicUsize,
    /// No cell whose search cost is above this is wanted.
    cutoff: f64,
    /// With a bound under a model with a potential (`energy-v1`): per cell, the
    /// search cost above which its true cost is over the bound (empty otherwise,
    /// where the cutoff alone does it, costs never falling along a path).
    bound: Vec<f64>,
    /// A lower bound of the grid's move costs (0 where the model has none).
    least: f64,
}

/// The code a cell reached by grid move `m` (`MOVES[m]`) keeps: its
/// predecessor lies the opposite way.
const ARRIVED_BY: [u8; 8] = {
    let mut codes = [0; 8];
    let mut m = 0;
    while m < 8 {
        let (dr, dc) = MOVES[m];
        codes[m] = ((2 - dr) * 5 + (2 - dc)) as u8;
        m += 1;
    }
    codes
};

impl<O: MoveCost> Sources<'_, O> {
    /// The code of a move from `state` to its grid neighbour `next`.
    fn code(&self, state: u32, next: u32) -> u8 {
        let (a, b) = (state as usize, next as usize);
        let dr = (a / self.cols) as isize - (b / self.cols) as isize;
        let dc = (a % self.cols) as isize - (b % self.cols) as isize;
        from_code(dr, dc)
    }
}

/// Hands a grid expansion of `from` on with each move's code as its payload.
struct Coded<'v, 's, V, O: MoveCost> {
    v: &'v mut V,
    from: u32,
    space: &'s Sources<'s, O>,
}

impl<V: Visit<u8>, O: MoveCost> Visit<()> for Coded<'_, '_, V, O> {
    #[inline(always)]
    fn offer(&mut self, next: u32, step: f64, (): ()) {
        self.v.offer(next, step, self.space.code(self.from, next));
    }

    #[inline(always)]
    fn offer_eight(
        &mut self,
        next: &[u32; 8],
        step: &[f64; 8],
        valid: u8,
        _: impl Fn(usize),
        h: impl Fn(usize) -> f64,
    ) {
        self.v.offer_eight(next, step, valid, |m| ARRIVED_BY[m], h);
    }
}

impl<O: MoveCost> SearchSpace for Sources<'_, O> {
    type Payload = u8;

    fn num_states(&self) -> usize {
        self.cells as usize + 1
    }

    fn heuristic(&self, _: u32, _: &u8) -> f64 {
        0.0
    }

    fn cost_cutoff(&self) -> f64 {
        self.cutoff
    }

    const PRUNES: bool = true;

    /// A cell whose cheapest cost from sources through cells within the bound is
    /// over the bound is not expanded: the rover cannot be there on the budget, so
    /// nothing is reached through it (regeneration downhill cannot pay for it).
    #[inline(always)]
    fn pruned(&self, state: u32, g: f64) -> bool {
        self.bound.get(state as usize).is_some_and(|&b| g > b)
    }

    /// Called once per settled state: counts the targets down.
    fn is_goal(&self, state: u32) -> bool {
        if self.targets.get(state as usize) == Some(&true) {
            return self.left.fetch_sub(1, Ordering::Relaxed) == 1;
        }
        false
    }

    /// With the move back to the virtual state from a source (which a path walked
    /// back from the costs takes).
    fn expand(&self, state: u32, _: &u8, emit: &mut impl FnMut(u32, f64, u8)) {
        if state == self.cells {
            for &(s, c) in &self.edges {
                emit(s, c, SOURCE);
            }
            return;
        }
        self.grid
            .expand(state, &(), &mut |j, c, ()| emit(j, c, self.code(state, j)));
        for &(s, c) in &self.edges {
            if s == state {
                emit(self.cells, c, SOURCE);
            }
        }
    }

    /// As [`SearchSpace::expand`] but for the moves back to the virtual state,
    /// which is expanded first and closed whenever another state is.
    #[inline(always)]
    fn expand_into(&self, state: u32, _: &u8, v: &mut impl Visit<u8>) {
        if state == self.cells {
            for &(s, c) in &self.edges {
                v.offer(s, c, SOURCE);
            }
        } else {
            let mut coded = Coded {
                v,
                from: state,
                space: self,
            };
            self.grid.expand_into(state, &(), &mut coded);
        }
    }

    /// The grid's: the virtual state's moves cost the same both ways.
    const REVERSIBLE: bool = O::SYMMETRIC;

    /// The grid's span: the virtual state's edges may land further above, and
    /// wait in the ring's overflow, ordered exactly all the same.
    fn key_span(&self) -> Option<f64> {
        self.grid.key_span()
    }

    /// Half the least move cost, where the model has one: the whole raster is then
    /// settled a bucket at a time (the virtual state's edges are the start's, which
    /// may cost less). Not with targets, whose search stops at the last of them:
    /// the other cells settled by then are an ordered search's.
    fn settle_width(&self) -> Option<f64> {
        let w = 0.5 * self.least;
        (self.targets.is_empty() && w > 0.0 && w.is_finite()).then_some(w)
    }

    /// A grid move's code seen from its other end: the opposite offset.
    #[inline(always)]
    fn reversed(&self, code: u8) -> u8 {
        if code < 25 { 24 - code } else { code }
    }

    #[inline(always)]
    fn prefetch(&self, state: u32) {
        if state != self.cells {
            self.grid.prefetch(state);
        }
    }

    /// The cost words of the rows above and below: a raster-wide search misses
    /// them about as often as its own.
    #[inline(always)]
    fn prefetch_records(&self, state: u32, mut f: impl FnMut(u32)) {
        for s in self.grid.neighbour_rows(state) {
            f(s);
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
    // A cell's true cost is its search cost - m + offset(z0, z): none whose search
    // cost is above max_cost + m - (the least offset) can be within max_cost.
    let cutoff = until.max_cost.map_or(f64::INFINITY, |b| {
        let least = z
            .iter()
            .filter(|h| !h.is_nan())
            .map(|&h| obj.offset(z0, h))
            .fold(f64::INFINITY, f64::min);
        b + m - least.min(0.0)
    });
    let bound = match until.max_cost {
        Some(b) if z.iter().any(|&h| obj.offset(z0, h) != 0.0) => {
            z.iter().map(|&h| b + m - obj.offset(z0, h)).collect()
        }
        _ => Vec::new(),
    };
    let grid_space = GridSpace::with(terrain, p, obj);
    let space = Sources {
        least: grid_space.least_move_cost(),
        grid: grid_space,
        cells: n as u32,
        edges,
        targets,
        left: AtomicUsize::new(left),
        cutoff,
        bound,
        cols: grid.cols(),
    };
    let settings = Settings {
        weight: 1.0,
        consistent: true,
    };
    // Bucket by bucket on several threads where the space allows (see `Until`).
    let parallel = O::SYMMETRIC && space.settle_width().is_some();
    let report = if parallel {
        let threads = match until.threads {
            0 => search::default_threads(),
            t => t,
        };
        search::settle_all(&space, n as u32, SOURCE, threads, budget)
    } else {
        search::best_first(&space, n as u32, SOURCE, settings, budget)
    };
    // The last target to settle ends the search before it is marked closed.
    let last = match &report.outcome {
        Outcome::Stopped(reason) => return Err(*reason),
        Outcome::Found { path, .. } => path.last().copied(),
        Outcome::Exhausted => None,
    };
    // A source reached from the virtual state costs 0: exactly, not the stand-in
    // edge's rounding (it may cost below 0, reached from another source more
    // cheaply where regeneration brings the rover down to it).
    let states = report
        .dense_expanded()
        .expect("the cost-distance space is dense");
    let (mut cost, mut from) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for (v, (g, code)) in states.take(n).enumerate() {
        let g = g.or_else(|| (Some(v as u32) == last).then(|| report.g(v as u32)));
        let c = g.map_or(f64::INFINITY, |g| {
            if code == SOURCE {
                return 0.0;
            }
            let c = g - m + obj.offset(z0, z[v]);
            if until.max_cost.is_some_and(|b| c > b) {
                f64::INFINITY
            } else {
                c
            }
        });
        cost.push(c);
        from.push(if c.is_finite() { code } else { UNREACHED });
    }
    Ok(CostRaster {
        rows: grid.rows(),
        cols: grid.cols(),
        cost,
        from,
        expanded: report.expanded,
    })
}

/// The cells of a cheapest path from a source to `target` (source first), or
/// `None` where the raster has no cost there: the predecessors walked back.
pub fn path_to(raster: &CostRaster, target: (usize, usize)) -> Option<Vec<(usize, usize)>> {
    path_in(raster.rows, raster.cols, &raster.from, target)
}

/// [`path_to`] over a raster's predecessor codes alone, as stored with a result.
pub fn path_in(
    rows: usize,
    cols: usize,
    from: &[u8],
    (r, c): (usize, usize),
) -> Option<Vec<(usize, usize)>> {
    if r >= rows || c >= cols || from.len() != rows * cols {
        return None;
    }
    let mut cur = (r, c);
    let mut path = vec![cur];
    loop {
        match from[cur.0 * cols + cur.1] {
            SOURCE => break,
            code => {
                let (dr, dc) = from_offset(code)?;
                let (nr, nc) = (cur.0 as isize + dr, cur.1 as isize + dc);
                if nr < 0 || nc < 0 || nr as usize >= rows || nc as usize >= cols {
                    return None;
                }
                cur = (nr as usize, nc as usize);
            }
        }
        path.push(cur);
        // Parents form a tree; the cap guards against codes that were tampered with.
        if path.len() > from.len() {
            return None;
        }
    }
    path.reverse();
    Some(path)
}
