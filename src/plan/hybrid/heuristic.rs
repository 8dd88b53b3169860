//! The terrain-aware half of the heuristic: `reference-v1` shortest distances on the
//! 8-connected grid from the goal region, cached per terrain, goal, limits and start
//! cell.
//!
//! It is the project's one engine ([`crate::plan::search::best_first`]) over
//! [`Reverse`], a grid node type that starts from every cell of the goal region (a
//! virtual source joined to them at cost 0) and heads for the SE(2) start's cell with
//! the straight-line distance as its heuristic (consistent, since every move costs at
//! least its horizontal length), like Nav2's obstacle heuristic: it settles the
//! cells between goal and start instead of every cell closer to the goal than the
//! start. Having settled the start at C*, it goes on to settle every cell whose
//! d + h is at most F = (1 + [`SLACK`]) C*, and expands none beyond. Those cells'
//! distances are exact. Every other cell has d + h > F, so d > F - h (and d >= 0):
//! the bound it is given (`Dist2d::query`).
//! SE(2) poses near the straight line rarely stray that far; a bound of C* - h
//! instead, as the search had when it stopped at the start, left the SE(2) search
//! twice the expansions on the lidar DEM at 25 degrees (85.8 k, 42.9 k with every
//! cell exact). When the start is not reachable the search runs dry, and every cell
//! it did not settle is unreachable (infinite).
//!
//! A settled distance's last bits depend on the order cells were settled in, which
//! depends on the start; keying the cache by the start cell too keeps a repeated
//! request bit for bit the same whether it finds the cache cold or warm.
//!
//! Zones: cells the job's overlay closes are left out (they are in the ground's
//! mask), and the cache key holds the closed cells, so jobs with different zones
//! never share a search. Penalty factors and layer sums are *not* in these
//! distances: they only raise SE(2) costs (factors >= 1, sums >= 0), so the plain
//! distances stay a lower bound, whereas charging them here would not be one (an
//! SE(2) path pays a zone's factor for the length it runs there, which can be less
//! than the whole grid move into each of its cells). With a footprint, cells too
//! near a closed one for a rover's nearest cell are left out too
//! ([`super::footprint::core`]).
//!
//! Its moves are those SE(2) motion can make: a diagonal needs its four cells open
//! (no corner cutting, as on the plain grid), and an orthogonal move an open square
//! of four cells on one side of it ([`Reverse::square_beside`]), so a corridor one
//! cell wide is closed here as it is to SE(2).

use super::ground::{Ground, Limits};
use crate::plan::search::{self, Budget, Outcome, Report, SearchSpace, Settings, StopReason};
use crate::plan::zones::Overlay;
use std::sync::Arc;
use std::sync::Mutex;

/// What a cached search depends on besides the grid itself (the terrain id is a
/// hash of the grid's content). Floats are kept as bits so that keys compare exactly.
#[derive(Debug, Clone, PartialEq)]
pub struct Key {
    pub terrain: String,
    /// Goal x, y and the radius of the goal region, metres.
    pub goal: [u64; 3],
    /// max_slope_deg, max_step_m (NaN bits for none), normal_weight.
    pub limits: [u64; 3],
    /// The cell the search heads for (the SE(2) start's).
    pub start: u32,
    /// The job's zones, compared by content (all of it, though only the closed cells
    /// matter: jobs whose zones differ only in factors recompute, a missed reuse).
    pub zones: Option<Arc<Overlay>>,
    /// With a footprint: the radius of its core in cells (bits;
    /// [`super::footprint::core`], none when <= 0) and its clear reach
    /// ([`super::footprint::clear`]).
    pub footprint: Option<[u64; 2]>,
}

impl Key {
    pub fn new(terrain: &str, goal: [f64; 2], radius: f64, l: &Limits, k: f64, start: u32) -> Self {
        Self {
            start,
            zones: None,
            footprint: None,
            terrain: terrain.to_string(),
            goal: [goal[0].to_bits(), goal[1].to_bits(), radius.to_bits()],
            limits: [
                l.max_slope_deg.to_bits(),
                l.max_step_m.unwrap_or(f64::NAN).to_bits(),
                k.to_bits(),
            ],
        }
    }
}

/// The 2-D grid as a node type for the engine: cells `0..n` plus the virtual source
/// `n`, whose successors are the goal region's cells at cost 0. Moves are those of
/// `reference-v1` (symmetric, so distances from the goal are distances to it).
pub struct Reverse<'g, 'a> {
    ground: &'g Ground<'a>,
    /// With a footprint: the cells a move may enter (corners are still checked on
    /// the ground's mask, as `Ground::transition_ok` checks them).
    core: Option<Vec<bool>>,
    k: f64,
    seeds: Vec<u32>,
    target: u32,
    start: (f64, f64),
    /// F once the start is settled (infinite before): states above it are pruned.
    limit: std::cell::Cell<f64>,
}

/// How far past the start's distance C* the search settles cells (F = (1 + SLACK)
/// C*): about the SE(2) path's cost over the grid's (turn penalties included) in the
/// cases measured. Each cell settled costs as well: `benches/hybrid_lidar.rs` at 30
/// and 25 degrees took 117 / 478 ms with 0, 129 / 277 ms with 0.05 and 242 / 316-422
/// ms with 0.25 (the same 46.6 k SE(2) expansions at 25 with 0.05 as with 0.25).
pub const SLACK: f64 = 0.05;

impl Reverse<'_, '_> {
    /// Straight-line distance from cell `i` to the target (start) cell, metres.
    #[inline]
    fn to_start(&self, i: usize) -> f64 {
        let cols = self.ground.cols;
        let (r, c) = ((i / cols) as f64, (i % cols) as f64);
        self.ground.s * (r - self.start.0).hypot(c - self.start.1)
    }

    fn source(&self) -> u32 {
        (self.ground.rows * self.ground.cols) as u32
    }

    /// Whether the orthogonal move from (r, c) by (dr, dc) has an open square of four
    /// cells on one side or the other. A pose off the cell-centre lines is read
    /// ([`Ground::probe`]) from the four cells around it, all of which must be open,
    /// so SE(2) motion between two cells crosses such a square, and its nearest cell
    /// changes only between two corners of one. A corridor one cell wide, which the
    /// plain grid threads, is closed to it: without this rule the heuristic led the
    /// SE(2) search into such corridors, where it flooded every heading of every cell
    /// before it (the lidar DEM at 25 degrees: 1.18 M expansions instead of ~25 k).
    #[inline]
    fn square_beside(&self, r: isize, c: isize, dr: isize, dc: isize) -> bool {
        let g = self.ground;
        let (rows, cols) = (g.rows as isize, g.cols as isize);
        let open = |r: isize, c: isize| {
            r >= 0 && c >= 0 && r < rows && c < cols && g.passable((r * cols + c) as usize)
        };
        // The two cells beside the move on each side (across it: (dc, dr) rotated).
        let (sr, sc) = (dc, dr);
        [1, -1]
            .into_iter()
            .any(|k| open(r + k * sr, c + k * sc) && open(r + dr + k * sr, c + dc + k * sc))
    }

    /// Whether a move may end in cell `j`.
    #[inline]
    fn enters(&self, j: usize) -> bool {
        match &self.core {
            None => self.ground.passable(j),
            Some(core) => core[j],
        }
    }
}

impl SearchSpace for Reverse<'_, '_> {
    type Payload = ();

    fn num_states(&self) -> usize {
        self.ground.rows * self.ground.cols + 1
    }

    fn heuristic(&self, state: u32, _: &()) -> f64 {
        if state == self.source() {
            // Below every seed's straight line: consistent.
            0.0
        } else {
            self.to_start(state as usize)
        }
    }

    fn is_goal(&self, _: u32) -> bool {
        false
    }

    const PRUNES: bool = true;

    /// Settling the start sets F; beyond that, a state whose d + h exceeds F is
    /// settled (its distance is exact) but not expanded, and the open list drains.
    fn pruned(&self, state: u32, g: f64) -> bool {
        if state == self.target {
            self.limit.set(g * (1.0 + SLACK));
            return false;
        }
        state != self.source() && g + self.to_start(state as usize) > self.limit.get()
    }

    fn expand(&self, state: u32, _: &(), emit: &mut impl FnMut(u32, f64, ())) {
        if state == self.source() {
            for &c in &self.seeds {
                emit(c, 0.0, ());
            }
            return;
        }
        use crate::plan::cost::{MOVES, move_cost};
        use crate::terrain::layers::normal_and_z as end;
        let ground = self.ground;
        let i = state as usize;
        let (rows, cols) = (ground.rows as isize, ground.cols as isize);
        let (r, c) = ((i / ground.cols) as isize, (i % ground.cols) as isize);
        let interior = r > 0 && c > 0 && r + 1 < rows && c + 1 < cols;
        let surf = ground.terrain.layers.surface();
        let s = ground.s;
        let (straight, diag) = (s * s, (s * std::f64::consts::SQRT_2).powi(2));
        let a = end(surf[i]);
        for (dr, dc) in MOVES {
            if !interior {
                let (nr, nc) = (r + dr, c + dc);
                if nr < 0 || nc < 0 || nr >= rows || nc >= cols {
                    continue;
                }
            }
            let j = (i as isize + dr * cols + dc) as usize;
            if !self.enters(j) {
                continue;
            }
            let diagonal = dr != 0 && dc != 0;
            // No corner cutting: both orthogonal cells of a diagonal traversable.
            if diagonal
                && !(ground.passable((i as isize + dc) as usize)
                    && ground.passable((i as isize + dr * cols) as usize))
            {
                continue;
            }
            if !diagonal && !self.square_beside(r, c, dr, dc) {
                continue;
            }
            let b = end(surf[j]);
            if (b.1 - a.1).abs() > ground.max_step {
                continue;
            }
            let d2 = if diagonal { diag } else { straight };
            emit(j as u32, move_cost(d2, self.k, a, b), ());
        }
    }
}

/// A finished A* from every cell whose centre lies within the goal region towards
/// the start cell, and what it tells about every other cell.
pub struct Dist2d {
    pub key: Key,
    /// The traversability mask it was computed with (same key), for reuse.
    pub mask: Arc<[bool]>,
    /// With a footprint, the cells where a pose needs no footprint test (same key;
    /// [`super::ground::Ground::with_clear`]); empty without one.
    pub clear: Arc<[bool]>,
    report: Report<()>,
    /// The start cell's distance (infinite when it is not reachable).
    bound: f64,
    /// F: every cell not settled has d + h > F (infinite when the start is not
    /// reachable).
    limit: f64,
    /// Cells settled.
    pub settled: u64,
    /// Start cell (row, col) and cell size, for the straight-line bound.
    start: (f64, f64),
    cols: usize,
    s: f64,
    cells: usize,
}

impl Dist2d {
    /// Runs the search from the traversable cells whose centres are within `radius`
    /// of `goal` (at least the goal's own cell, when it is traversable) to the start
    /// cell `key.start`. The engine polls the budget; a stopped search is an error.
    pub fn new(
        key: Key,
        ground: &Ground,
        goal: [f64; 2],
        radius: f64,
        k: f64,
        budget: &Budget,
    ) -> Result<Self, StopReason> {
        let start = key.start as usize;
        let g = &ground.terrain.grid;
        let (fr, fc) = g.fractional_cell(goal[0], goal[1]);
        // Never wider than the grid (a huge tolerance must not overflow the bounds).
        let span = (radius / ground.s)
            .ceil()
            .min((ground.rows + ground.cols) as f64) as isize
            + 1;
        let (rc, cc) = (fr.round() as isize, fc.round() as isize);
        let (rows, cols) = (ground.rows, ground.cols);
        let (core, clear) = match key.footprint {
            None => (None, Vec::new()),
            Some([radius, reach]) => {
                let owned: Vec<bool>;
                let open = match &ground.mask()[..] {
                    [] => {
                        owned = (0..rows * cols).map(|i| ground.passable(i)).collect();
                        &owned[..]
                    }
                    mask => mask,
                };
                let radius = f64::from_bits(radius);
                (
                    (radius > 0.0).then(|| super::footprint::core(open, rows, cols, radius)),
                    super::footprint::clear(open, rows, cols, reach as usize),
                )
            }
        };
        let enters = |i: usize| core.as_ref().map_or_else(|| ground.passable(i), |c| c[i]);
        let mut seeds = Vec::new();
        for r in (rc - span).max(0)..=(rc + span).min(ground.rows as isize - 1) {
            for c in (cc - span).max(0)..=(cc + span).min(ground.cols as isize - 1) {
                let (r, c) = (r as usize, c as usize);
                let (x, y) = g.xy(r, c);
                let own = (r as isize, c as isize) == (rc, cc);
                let i = r * ground.cols + c;
                if enters(i) && (own || (x - goal[0]).hypot(y - goal[1]) <= radius) {
                    seeds.push(i as u32);
                }
            }
        }
        let space = Reverse {
            ground,
            core,
            k,
            seeds,
            target: key.start,
            start: ((start / ground.cols) as f64, (start % ground.cols) as f64),
            limit: std::cell::Cell::new(f64::INFINITY),
        };
        let source = space.source();
        // A budget of its own, so the engine's published progress stays the SE(2)
        // search's; cancellation and the deadline are shared.
        let own = Budget {
            max_expansions: None,
            deadline: budget.deadline,
            cancel: budget.cancel.clone(),
            progress: Default::default(),
        };
        let report = search::best_first(&space, source, (), Settings::default(), &own);
        let bound = match &report.outcome {
            Outcome::Stopped(reason) => return Err(*reason),
            _ if report.closed(key.start) => report.g(key.start),
            _ => f64::INFINITY,
        };
        // The virtual source is closed too; it is no cell.
        let settled = report.closed_count().saturating_sub(1) as u64;
        Ok(Self {
            clear: Arc::from(clear),
            start: space.start,
            cols: ground.cols,
            s: ground.s,
            cells: ground.rows * ground.cols,
            key,
            mask: ground.mask().clone(),
            report,
            bound,
            limit: space.limit.get(),
            settled,
        })
    }

    /// The exact grid distance from `cell` to the goal region, where the search
    /// settled it (or it is the start cell).
    pub fn exact(&self, cell: u32) -> Option<f64> {
        if cell == self.key.start || self.settled_exactly(cell) {
            let g = self.report.g(cell);
            return g.is_finite().then_some(g);
        }
        None
    }

    /// Closed with d + h <= F. A state taken off the list above F is closed too but
    /// not expanded ([`Reverse::pruned`]), and its cost may have come the long way
    /// round, a neighbour on its shortest path having been pruned; such a cell has
    /// d + h > F all the same (were it at most F, every cell on its shortest path
    /// would have been expanded and it would have come off the list at d).
    #[inline]
    fn settled_exactly(&self, cell: u32) -> bool {
        self.report.closed(cell) && self.report.g(cell) + self.to_start(cell as usize) <= self.limit
    }

    /// The grid distance from `cell` to the goal region where it is known, a lower
    /// bound of it otherwise, infinite where there is no grid path.
    #[inline]
    pub fn query(&self, cell: u32) -> f64 {
        if self.settled_exactly(cell) {
            return self.report.g(cell);
        }
        if cell == self.key.start || !self.bound.is_finite() {
            // The start's own distance, or not reachable from the goal region.
            return self.bound;
        }
        (self.limit - self.to_start(cell as usize)).max(0.0)
    }

    /// Straight-line distance from cell `i` to the start cell, metres.
    #[inline]
    fn to_start(&self, i: usize) -> f64 {
        let (r, c) = ((i / self.cols) as f64, (i % self.cols) as f64);
        self.s * (r - self.start.0).hypot(c - self.start.1)
    }

    fn cells(&self) -> usize {
        self.cells
    }
}

/// Most searches kept, and most cells over all of them (about 9 bytes a cell).
const CACHE_ENTRIES: usize = 8;
const CACHE_CELLS: usize = 1 << 24;

/// Recently used searches, most recent last.
static CACHE: Mutex<Vec<Dist2d>> = Mutex::new(Vec::new());

fn cache() -> std::sync::MutexGuard<'static, Vec<Dist2d>> {
    // A panic elsewhere while holding the lock leaves plain data behind: keep using it.
    CACHE.lock().unwrap_or_else(|e| e.into_inner())
}

/// Takes the cached search for `key` out of the cache (a concurrent plan with the
/// same key then starts its own; both are correct, the last one back stays).
pub fn take(key: &Key) -> Option<Dist2d> {
    let mut c = cache();
    let i = c.iter().position(|d| &d.key == key)?;
    Some(c.remove(i))
}

/// Returns a search to the cache, evicting the least recently used beyond the limits.
pub fn put(d: Dist2d) {
    if d.cells() > CACHE_CELLS {
        return;
    }
    let mut c = cache();
    c.retain(|e| e.key != d.key);
    c.push(d);
    while c.len() > CACHE_ENTRIES || c.iter().map(Dist2d::cells).sum::<usize>() > CACHE_CELLS {
        c.remove(0);
    }
}

/// Empties the cache (benchmarks measure cold plans with it).
pub fn clear() {
    cache().clear();
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::{Algorithm, Location, PlanRequest, PlannerSpec, grid, prepare};
    use crate::terrain::{Grid, Terrain};

    #[test]
    fn distances_are_the_grid_dijkstra_costs_to_the_goal() {
        let mut g = Grid::from_fn(25, 30, 0.4, [0.0, 0.0], |x, y| {
            0.6 * (0.5 * x).sin() + 0.4 * (0.7 * y).cos() + 0.05 * x * y
        })
        .unwrap();
        for i in [200, 201, 202, 230, 231, 260, 500, 501] {
            g.set_missing(i);
        }
        let t = Terrain::new(g);
        let limits = Limits {
            max_slope_deg: 45.0,
            max_step_m: Some(0.3),
            max_pitch_deg: 30.0,
            max_roll_deg: 25.0,
        };
        let ground = Ground::with_mask(
            &t,
            limits,
            crate::plan::hybrid::ground::mask(&t, 45.0, None),
        );
        let goal_cell = (20usize, 25usize);
        let (gx, gy) = t.grid.xy(goal_cell.0, goal_cell.1);
        // A region smaller than a cell: the goal's own cell only. One search headed
        // for (0, 0), asked about cells on every side (a lower bound where it did not
        // settle them), and one headed for each cell (exact there).
        let key = |start: u32| Key::new(&t.id, [gx, gy], 0.1, &limits, 1.0, start);
        let budget = Budget::default();
        let d0 = Dist2d::new(key(0), &ground, [gx, gy], 0.1, 1.0, &budget).unwrap();
        let (mut compared, mut exact_elsewhere) = (0, 0);
        for (r, c) in [
            (0, 0),
            (3, 17),
            (12, 5),
            (24, 29),
            (8, 8),
            (20, 25),
            (6, 21),
        ] {
            let cell = t.grid.index(r, c) as u32;
            let d = Dist2d::new(key(cell), &ground, [gx, gy], 0.1, 1.0, &budget).unwrap();
            let got = d.query(cell);
            let req = PlanRequest {
                start: Some(Location::cell(r as i64, c as i64)),
                goal: Some(Location::cell(goal_cell.0 as i64, goal_cell.1 as i64)),
                planner: PlannerSpec {
                    algorithm: Algorithm::Dijkstra,
                    ..PlannerSpec::default()
                },
                constraints: crate::plan::Constraints {
                    max_slope_deg: 45.0,
                    max_step_m: Some(0.3),
                    ..Default::default()
                },
                waypoints: 2,
                ..PlanRequest::default()
            };
            let p = match prepare(&t, &req) {
                Ok(p) => p,
                Err(e) => {
                    assert!(!ground.passable(t.grid.index(r, c)), "{r},{c}: {e:?}");
                    continue;
                }
            };
            match grid::plan(&t, p.as_grid().unwrap(), &budget) {
                Ok(plan) => {
                    let close = |v: f64| (v - plan.cost).abs() <= 1e-9 * plan.cost.max(1.0);
                    assert!(close(got), "{r},{c}: {got} vs {}", plan.cost);
                    let far = d0.query(cell);
                    assert!(
                        far <= plan.cost * (1.0 + 1e-9),
                        "{r},{c}: bound {far} above {}",
                        plan.cost
                    );
                    if let Some(e) = d0.exact(cell) {
                        assert!(close(e), "{r},{c}: settled {e} vs {}", plan.cost);
                        exact_elsewhere += 1;
                    }
                    compared += 1;
                }
                Err(_) => assert!(got.is_infinite(), "{r},{c}: {got}"),
            }
        }
        assert!(exact_elsewhere >= 2, "{exact_elsewhere}");
        assert!(compared >= 5);
    }

    /// A wall three cells thick across flat ground, pierced by a corridor `width`
    /// cells wide (the wall given as the ground's mask): the heuristic's distance
    /// from one side to the other, along the corridor's first row.
    fn through_corridor(width: usize) -> f64 {
        let t = Terrain::new(Grid::from_fn(9, 11, 1.0, [0.0, 0.0], |_, _| 0.0).unwrap());
        let mask: Vec<bool> = (0..9 * 11)
            .map(|i| {
                let (r, c) = (i / 11, i % 11);
                !(4..7).contains(&c) || (4..4 + width).contains(&r)
            })
            .collect();
        let limits = Limits {
            max_slope_deg: 30.0,
            max_step_m: None,
            max_pitch_deg: 30.0,
            max_roll_deg: 25.0,
        };
        let ground = Ground::with_mask(&t, limits, mask.into());
        let (gx, gy) = t.grid.xy(4, 9);
        let start = t.grid.index(4, 1) as u32;
        let key = Key::new(&t.id, [gx, gy], 0.1, &limits, 1.0, start);
        let d = Dist2d::new(key, &ground, [gx, gy], 0.1, 1.0, &Budget::default()).unwrap();
        d.query(start)
    }

    #[test]
    fn a_corridor_one_cell_wide_is_closed_and_two_wide_is_open() {
        // One cell wide: the plain grid threads it along the row's centres, SE(2)
        // cannot (a pose off the centre line reads the wall), nor may the heuristic.
        let h = through_corridor(1);
        assert!(h.is_infinite(), "{h}");
        // Two wide: an open square beside every move along the first row; on flat
        // ground a move costs its length, so 8 moves of 1 m.
        let h = through_corridor(2);
        assert!((h - 8.0).abs() <= 1e-9, "{h}");
    }
}
