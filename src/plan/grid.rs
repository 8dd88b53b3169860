//! The 8- or 4-connected grid of `reference-v1` as a [`SearchSpace`], and the grid
//! planners built on the one engine: A*, Dijkstra, weighted A*, the thesis's A*.
//!
//! Memory per cell during a search: one 8 B word of cost and open/closed flag (two
//! for a two-sided search), no parent (paths walk back through the costs: the grid
//! is reversible) and no payload, zero-initialised (only the 4 KiB pages a search
//! writes are ever faulted in or cleared), plus the open list (proportional to the
//! frontier), on top of the terrain's shared heights (8 B) and surface records
//! (`[n_x, n_y, z]`, 24 B); a search reads only the records.

use super::request::{Algorithm, Constraints, HeuristicKind};
use super::search::{self, Budget, EveryMove, Outcome, SearchSpace, Settings, StopReason, Visit};
use crate::terrain::Terrain;
use crate::terrain::layers::{normal_and_z as end, nz_of, slope_deg_of};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// Why a cell may not be entered under the given limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CellVerdict {
    Ok,
    Missing,
    NoNormal,
    TooSteep { slope_deg: f64 },
}

/// Classifies one cell; the planner's passability is exactly `== Ok`.
pub fn cell_verdict(terrain: &Terrain, max_slope_deg: f64, index: usize) -> CellVerdict {
    if terrain.grid.heights()[index].is_nan() {
        return CellVerdict::Missing;
    }
    let slope = terrain.layers.slope_deg(index);
    if slope.is_nan() {
        CellVerdict::NoNormal
    } else if slope > max_slope_deg {
        CellVerdict::TooSteep { slope_deg: slope }
    } else {
        CellVerdict::Ok
    }
}

impl CellVerdict {
    /// A sentence fragment for error messages: "has slope 34.1 deg > max_slope_deg 30".
    pub fn describe(&self, max_slope_deg: f64) -> String {
        match self {
            CellVerdict::Ok => "is traversable".into(),
            CellVerdict::Missing => "has no height (missing, nodata or an obstacle)".into(),
            CellVerdict::NoNormal => {
                "has no surface normal (no neighbour with a height along x or y)".into()
            }
            CellVerdict::TooSteep { slope_deg } => {
                format!("has slope {slope_deg:.1} deg > max_slope_deg {max_slope_deg}")
            }
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Connectivity {
    Four,
    Eight,
}

/// A fully validated grid problem (endpoints on the grid, parameters in range).
#[derive(Debug, Clone)]
pub struct GridProblem {
    pub start: (usize, usize),
    pub goal: (usize, usize),
    /// Any cell whose centre lies within this many metres of the goal's ends the search.
    pub goal_tolerance_m: f64,
    pub algorithm: Algorithm,
    pub heuristic: HeuristicKind,
    pub connectivity: Connectivity,
    pub weight: f64,
    pub constraints: Constraints,
    /// `k` of the cost model.
    pub normal_weight: f64,
    /// Thesis heuristic weights (alpha, beta, gamma).
    pub thesis_weights: [f64; 3],
    /// Cells to pass through, in order, between start and goal.
    pub via: Vec<(usize, usize)>,
    /// Any-angle smoothing of the result.
    pub smoothing: Smoothing,
    /// Search from both ends on two threads, where that is exact (see [`plan`]);
    /// `None`, the default, does where the terrain is large ([`two_sided_wanted`]).
    pub bidirectional: Option<bool>,
    /// Resolved RRT-family parameters; `Some` exactly for sampling algorithms.
    pub sampling: Option<super::sampling::SamplingParams>,
    /// The SE(2) problem; `Some` exactly for `hybrid-astar` (`plan::solve` hands it
    /// to `plan::hybrid`; the grid never sees it).
    pub hybrid: Option<super::hybrid::HybridProblem>,
}

/// Post-processing of a grid path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "kebab-case")]
pub enum Smoothing {
    /// The grid path as found (default).
    #[default]
    None,
    /// Line-of-sight shortcuts, each re-validated against every constraint at
    /// sub-cell resolution; kept only where they do not raise the cost.
    AnyAngle,
}

/// What a successful grid search returns.
#[derive(Debug, Clone)]
pub struct GridPlan {
    pub cells: Vec<(usize, usize)>,
    pub cost: f64,
    pub expanded: u64,
    /// Whether the cost is provably optimal on `reference-v1`.
    pub optimal: bool,
    /// Proven bound: cost <= bound x optimal (1 when optimal; absent when unknown).
    pub suboptimality_bound: Option<f64>,
    /// The search ran from both ends.
    pub bidirectional: bool,
}

/// Why the goal could not be reached: what the search saw at the edge of the region
/// it could reach.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct NoPathReport {
    /// Cells reachable from the start under the constraints.
    pub reachable_cells: u64,
    /// The reachable cell nearest to the goal, `[row, col]`.
    pub nearest_cell: [usize; 2],
    /// Horizontal distance from `nearest_cell` to the goal cell, m.
    pub nearest_distance_m: f64,
    /// Moves out of the reachable region refused, by the constraint that refused them.
    pub blocked_by: BlockedBy,
}

/// Counts of refused moves at the frontier of the reachable region.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct BlockedBy {
    /// Target cell steeper than `max_slope_deg`.
    pub slope: u64,
    /// Height change larger than `max_step_m`.
    pub step: u64,
    /// Target cell without a height (nodata, missing or an obstacle).
    pub nodata: u64,
    /// Target cell without a surface normal (isolated height).
    pub no_normal: u64,
    /// Diagonal refused because it would cut a blocked corner.
    pub corner: u64,
}

#[derive(Debug, Clone, PartialEq)]
pub enum GridFailure {
    NoPath { expanded: u64, report: NoPathReport },
    Stopped { reason: StopReason, expanded: u64 },
}

/// The eight moves of `reference-v1`: (dr, dc). The first four are straight.
pub(crate) const MOVES: [(isize, isize); 8] = [
    (0, 1),
    (1, 0),
    (0, -1),
    (-1, 0),
    (1, 1),
    (1, -1),
    (-1, 1),
    (-1, -1),
];

/// The grid as a search space, for one problem. Nothing is precomputed per problem:
/// passability is read off the terrain's shared surface records (a NaN normal for
/// missing cells and cells without a normal, so one comparison covers every cell
/// verdict), so a short search on a large map costs only what it touches.
pub struct GridSpace<'a> {
    /// `[n_x, n_y, z]` per cell: [`crate::terrain::layers::Layers::surface`].
    surf: &'a [[f64; 3]],
    rows: usize,
    cols: usize,
    /// `1 / cols`, so a state's row comes from a multiply instead of a division.
    inv_cols: f64,
    /// Passability as a bound on the normal's z: see [`min_normal_z`].
    min_nz: f64,
    nmoves: usize,
    max_step: f64,
    /// Index offset and squared horizontal length of each move.
    offsets: [isize; 8],
    d2: [f64; 8],
    k: f64,
    goal: usize,
    goal_rc: (f64, f64),
    /// Squared goal tolerance in cells^2 (0 = exact goal cell).
    tol2_cells: f64,
    tol_m: f64,
    goal_z: f64,
    heuristic: Heuristic,
}

/// For each diagonal move, the two straight moves whose cells it must not cut.
const CORNERS: [(usize, usize); 8] = [
    (0, 0),
    (0, 0),
    (0, 0),
    (0, 0),
    (0, 1),
    (2, 1),
    (0, 3),
    (2, 3),
];

#[derive(Clone, Copy)]
enum Heuristic {
    Zero,
    Kind(HeuristicKind, f64),
    Thesis { alpha: f64, beta: f64, gamma: f64 },
}

impl<'a> GridSpace<'a> {
    pub fn new(terrain: &'a Terrain, p: &GridProblem) -> Self {
        let grid = &terrain.grid;
        let (rows, cols, s) = (grid.rows(), grid.cols(), grid.cell_size());
        let icols = cols as isize;
        let offsets = MOVES.map(|(dr, dc)| dr * icols + dc);
        // d = s (straight) or s * sqrt(2) (diagonal) exactly as the cost model writes it.
        let diag = s * std::f64::consts::SQRT_2;
        let d2 = [0, 1, 2, 3, 4, 5, 6, 7].map(|m| if m < 4 { s * s } else { diag * diag });
        let heuristic = match p.algorithm {
            Algorithm::Dijkstra => Heuristic::Zero,
            Algorithm::Astar => Heuristic::Kind(p.heuristic, s),
            Algorithm::ThesisAstar => Heuristic::Thesis {
                alpha: p.thesis_weights[0],
                beta: p.thesis_weights[1],
                gamma: p.thesis_weights[2],
            },
            // Sampling planners and hybrid-astar never search the grid (`plan::solve`
            // routes them).
            Algorithm::Rrt
            | Algorithm::RrtStar
            | Algorithm::InformedRrtStar
            | Algorithm::ThetaRrt
            | Algorithm::HybridAstar => Heuristic::Kind(p.heuristic, s),
        };
        let goal = grid.index(p.goal.0, p.goal.1);
        let tol_cells = p.goal_tolerance_m / s;
        Self {
            surf: terrain.layers.surface(),
            rows,
            cols,
            inv_cols: 1.0 / cols as f64,
            min_nz: min_normal_z(p.constraints.max_slope_deg),
            nmoves: if p.connectivity == Connectivity::Eight {
                8
            } else {
                4
            },
            max_step: p.constraints.max_step_m.unwrap_or(f64::INFINITY),
            offsets,
            d2,
            k: p.normal_weight,
            goal,
            goal_rc: (p.goal.0 as f64, p.goal.1 as f64),
            tol2_cells: tol_cells * tol_cells,
            tol_m: p.goal_tolerance_m,
            goal_z: grid.heights()[goal],
            heuristic,
        }
    }

    /// Exactly `slope_deg <= max_slope_deg` (see [`min_normal_z`]) for a cell whose
    /// normal's z is `nz`; false for NaN: missing cells and cells without a normal.
    #[inline(always)]
    fn passes(&self, nz: f64) -> bool {
        nz >= self.min_nz
    }

    #[inline(always)]
    fn passable(&self, j: usize) -> bool {
        self.passes(end(self.surf[j]).0[2])
    }

    /// The heuristic of cell `i` at row `r`, column `c`.
    #[inline(always)]
    fn heuristic_at(&self, r: f64, c: f64, i: usize) -> f64 {
        let (dr, dc) = ((r - self.goal_rc.0).abs(), (c - self.goal_rc.1).abs());
        let h = match self.heuristic {
            Heuristic::Zero => return 0.0,
            Heuristic::Kind(kind, s) => match kind {
                HeuristicKind::Euclidean => s * (dr * dr + dc * dc).sqrt(),
                HeuristicKind::Octile => {
                    s * (dr.max(dc) + (std::f64::consts::SQRT_2 - 1.0) * dr.min(dc))
                }
                HeuristicKind::Manhattan => s * (dr + dc),
                HeuristicKind::Chebyshev => s * dr.max(dc),
            },
            Heuristic::Thesis { alpha, beta, gamma } => {
                let s = (self.d2[0]).sqrt();
                let h_dist = s * (dr * dr + dc * dc).sqrt();
                // The cell's slope angle, as `Layers::slope_deg` gives it.
                let (n, z) = end(self.surf[i]);
                let h_normal = slope_deg_of(n[2]).to_radians();
                let h_elev = (z - self.goal_z).abs();
                return alpha * (h_dist - self.tol_m).max(0.0) + beta * h_normal + gamma * h_elev;
            }
        };
        // With a goal tolerance, any goal cell is up to tol closer: h - tol stays
        // admissible and consistent (it is a distance minus a constant, floored at 0).
        (h - self.tol_m).max(0.0)
    }

    /// Row and column of a state. `(i + 0.5) / cols` lies at least `0.5 / cols`
    /// inside its row's interval, far beyond f64 rounding for any u32 state, so the
    /// truncated product is the exact row.
    #[inline(always)]
    fn rc(&self, i: usize) -> (usize, usize) {
        let r = ((i as f64 + 0.5) * self.inv_cols) as usize;
        (r, i - r * self.cols)
    }
}

impl SearchSpace for GridSpace<'_> {
    type Payload = ();

    fn num_states(&self) -> usize {
        self.surf.len()
    }

    #[inline(always)]
    fn heuristic(&self, state: u32, _: &()) -> f64 {
        let i = state as usize;
        let (r, c) = self.rc(i);
        self.heuristic_at(r as f64, c as f64, i)
    }

    #[inline]
    fn is_goal(&self, state: u32) -> bool {
        let i = state as usize;
        if i == self.goal {
            return true;
        }
        if self.tol2_cells == 0.0 {
            return false;
        }
        let (r, c) = self.rc(i);
        let (dr, dc) = (r as f64 - self.goal_rc.0, c as f64 - self.goal_rc.1);
        dr * dr + dc * dc <= self.tol2_cells
    }

    /// A diagonal move's length times 2 + 2k: its cost on level ground (the
    /// normals' `1 - dot` is at most 2) plus the heuristic's drop across it (at most
    /// the move's length for every distance heuristic). Steep moves cost more and
    /// overflow the ring now and then.
    fn key_span(&self) -> Option<f64> {
        let span = self.d2[7].sqrt() * (2.0 + 2.0 * self.k.max(0.0));
        (span > 0.0 && span.is_finite()).then_some(span)
    }

    /// `reference-v1` is symmetric, and so is its arithmetic here bit for bit: the
    /// reverse move sees `-dz` (same square), the same length and the same products
    /// in the dot (multiplication commutes exactly), and the same cells to pass.
    const REVERSIBLE: bool = true;

    /// The surface records of the three rows around `state` (72 B a row: never
    /// more than two cache lines, since records start 8-byte aligned).
    #[inline(always)]
    fn prefetch(&self, state: u32) {
        let i = state as usize;
        for j in [
            i.wrapping_sub(self.cols + 1),
            i.wrapping_sub(1),
            (i + self.cols).wrapping_sub(1),
        ] {
            search::prefetch(self.surf, j);
            search::prefetch(self.surf, j.wrapping_add(2));
        }
    }

    #[inline]
    fn expand(&self, state: u32, _: &(), emit: &mut impl FnMut(u32, f64, ())) {
        self.expand_into(state, &(), &mut EveryMove(emit));
    }

    /// Interior cells (all but the border) take a branch-free path: all eight
    /// moves' costs are computed at once and handed over with a mask of the moves
    /// that exist, so the visitor can test them all against its records without a
    /// branch per neighbour. Which neighbours are open, closed or passable is what
    /// a branch per move mispredicts (512^2: ~10 % faster, see the README). The
    /// border takes the plain path, with the same `move_cost`, so every move costs
    /// the same bits both ways.
    #[inline]
    fn expand_into(&self, state: u32, _: &(), v: &mut impl Visit<()>) {
        let i = state as usize;
        let (r, c) = self.rc(i);
        let a = end(self.surf[i]);
        if r > 0 && c > 0 && r + 1 < self.rows && c + 1 < self.cols {
            // Gathered into lanes first, so the arithmetic below runs two moves per
            // instruction (the square roots most).
            let mut next = [0u32; 8];
            let (mut nx, mut ny, mut zb) = ([0.0f64; 8], [0.0f64; 8], [0.0f64; 8]);
            for m in 0..8 {
                let j = (i as isize + self.offsets[m]) as usize;
                next[m] = j as u32;
                [nx[m], ny[m], zb[m]] = self.surf[j];
            }
            let mut step = [0.0f64; 8];
            let mut nz = [0.0f64; 8];
            for m in 0..8 {
                nz[m] = nz_of(nx[m], ny[m]);
                let b = ([nx[m], ny[m], nz[m]], zb[m]);
                step[m] = move_cost(self.d2[m], self.k, a, b);
            }
            let pass = u32::from(search::mask8(|m| self.passes(nz[m])));
            let low = u32::from(search::mask8(|m| (zb[m] - a.1).abs() <= self.max_step));
            // No corner cutting: a diagonal needs both its orthogonal cells passable.
            let b = |k: u32| (pass >> k) & 1;
            let corners =
                (b(0) & b(1)) | (b(2) & b(1)) << 1 | (b(0) & b(3)) << 2 | (b(2) & b(3)) << 3;
            let moves = if self.nmoves == 8 { 0xFF } else { 0x0F };
            let valid = pass & low & (0x0F | corners << 4) & moves;
            let (rf, cf) = (r as f64, c as f64);
            v.offer_eight(&next, &step, valid as u8, (), |m| {
                let (dr, dc) = MOVES[m];
                self.heuristic_at(rf + dr as f64, cf + dc as f64, next[m] as usize)
            });
            return;
        }
        let mut pass = [false; 8];
        for (m, ok) in pass.iter_mut().enumerate().take(self.nmoves) {
            let (dr, dc) = MOVES[m];
            let (nr, nc) = (r as isize + dr, c as isize + dc);
            *ok = nr >= 0
                && nc >= 0
                && (nr as usize) < self.rows
                && (nc as usize) < self.cols
                && self.passable(nr as usize * self.cols + nc as usize);
        }
        for m in 0..self.nmoves {
            if !pass[m] || (m >= 4 && !(pass[CORNERS[m].0] && pass[CORNERS[m].1])) {
                continue;
            }
            let j = (i as isize + self.offsets[m]) as usize;
            let b = end(self.surf[j]);
            if (b.1 - a.1).abs() <= self.max_step {
                v.offer(j as u32, move_cost(self.d2[m], self.k, a, b), ());
            }
        }
    }
}

/// `reference-v1`'s cost of a move of squared horizontal length `d2` from `a` to `b`
/// (normal and height of each, [`crate::terrain::layers::normal_and_z`]): `sqrt(d^2 + dz^2) * (1 + k (1 - n_a.n_b))`.
/// Symmetric bit for bit: the reverse move squares `-dz` and multiplies the same
/// pairs (multiplication commutes exactly), summed in the same order.
#[inline(always)]
pub(crate) fn move_cost(d2: f64, k: f64, a: ([f64; 3], f64), b: ([f64; 3], f64)) -> f64 {
    let ((na, za), (nb, zb)) = (a, b);
    let dz = zb - za;
    let dot = na[0] * nb[0] + na[1] * nb[1] + na[2] * nb[2];
    (d2 + dz * dz).sqrt() * (1.0 + k * (1.0 - dot))
}

/// The smallest normal z whose slope passes: `nz >= min_normal_z(max)` holds exactly
/// when `acos(nz).to_degrees() <= max`, the cost model's test, because that slope is
/// a non-increasing function of nz (acos is monotone and correctly rounded, and so
/// is the scaling to degrees). Found by bisection over the bit patterns of [0, 1],
/// which order like the values; infinity when no slope passes.
pub(crate) fn min_normal_z(max_slope_deg: f64) -> f64 {
    let passes = |nz: f64| slope_deg_of(nz) <= max_slope_deg;
    if !passes(1.0) {
        return f64::INFINITY;
    }
    let (mut lo, mut hi) = (0u64, 1.0f64.to_bits());
    if passes(0.0) {
        return 0.0;
    }
    // Invariant: `lo` fails, `hi` passes.
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        if passes(f64::from_bits(mid)) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    f64::from_bits(hi)
}

/// Whether the heuristic is admissible and consistent for this problem.
fn consistent(p: &GridProblem) -> bool {
    match p.algorithm {
        Algorithm::Dijkstra => true,
        Algorithm::Astar => match p.heuristic {
            HeuristicKind::Manhattan => p.connectivity == Connectivity::Four,
            _ => true,
        },
        // With beta = gamma = 0 and alpha <= 1 the thesis heuristic is a scaled
        // Euclidean distance, hence admissible and consistent.
        Algorithm::ThesisAstar => {
            let [a, b, g] = p.thesis_weights;
            a <= 1.0 && b == 0.0 && g == 0.0
        }
        Algorithm::Rrt
        | Algorithm::RrtStar
        | Algorithm::InformedRrtStar
        | Algorithm::ThetaRrt
        | Algorithm::HybridAstar => false,
    }
}

/// Classifies the moves out of the reachable region that the constraints refused.
fn explain(terrain: &Terrain, p: &GridProblem, closed: impl Fn(usize) -> bool) -> NoPathReport {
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
    let ok = |j: usize| cell_verdict(terrain, max_slope, j) == CellVerdict::Ok;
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

/// Terrains of at least this many cells are searched from both ends unless the
/// request says otherwise. The two sides together expand more than one side alone
/// on small terrains (+29 % at 256^2, +7 % at 512^2, -2 % at 2048^2 on `fractal`),
/// so below this the second core would buy little time for much more work.
pub const TWO_SIDED_AUTO_CELLS: usize = 1 << 18;

/// Whether a request's `planner.bidirectional` asks for the two-sided search on a
/// terrain of `cells` cells (it runs only where it is exact, see [`plan`]).
pub fn two_sided_wanted(asked: Option<bool>, cells: usize) -> bool {
    asked.unwrap_or(cells >= TWO_SIDED_AUTO_CELLS)
}

/// Plans on the grid. Endpoints must already be validated as passable.
pub fn plan(terrain: &Terrain, p: &GridProblem, budget: &Budget) -> Result<GridPlan, GridFailure> {
    let space = GridSpace::new(terrain, p);
    let grid = &terrain.grid;
    let start = grid.index(p.start.0, p.start.1) as u32;
    let weight = if p.algorithm == Algorithm::Dijkstra {
        1.0
    } else {
        p.weight
    };
    let consistent = consistent(p);
    let settings = Settings { weight, consistent };
    // Both ends at once where the one-sided search would be exact: the pruning
    // needs consistent heuristics both ways and one goal cell.
    let two_sided = two_sided_wanted(p.bidirectional, grid.len())
        && consistent
        && weight == 1.0
        && p.goal_tolerance_m == 0.0
        && p.start != p.goal;
    let report = if two_sided {
        let mut back = p.clone();
        (back.start, back.goal) = (p.goal, p.start);
        let bspace = GridSpace::new(terrain, &back);
        let goal = grid.index(p.goal.0, p.goal.1) as u32;
        let r = search::bidir::bidirectional(&space, &bspace, start, goal, budget);
        if r.outcome == Outcome::Exhausted {
            // No path. The report explains from the start's side: search that alone.
            search::best_first(&space, start, (), settings, budget)
        } else {
            r
        }
    } else {
        search::best_first(&space, start, (), settings, budget)
    };
    match report.outcome {
        Outcome::Found { path, cost } => Ok(GridPlan {
            cells: path.iter().map(|&s| grid.cell_of(s as usize)).collect(),
            cost,
            expanded: report.expanded,
            optimal: consistent && weight == 1.0,
            suboptimality_bound: consistent.then_some(weight),
            bidirectional: two_sided,
        }),
        Outcome::Exhausted => Err(GridFailure::NoPath {
            expanded: report.expanded,
            report: explain(terrain, p, |i| report.closed(i as u32)),
        }),
        Outcome::Stopped(reason) => Err(GridFailure::Stopped {
            reason,
            expanded: report.expanded,
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn passes(nz: f64, max: f64) -> bool {
        nz.acos().to_degrees() <= max
    }

    /// Every nz within 5,000 representable values of the threshold, both sides.
    fn check_around(max: f64) {
        let t = min_normal_z(max);
        if t.is_infinite() {
            assert!(!passes(1.0, max), "max {max}: 1.0 passes but bound is inf");
            return;
        }
        let b = t.to_bits() as i64;
        for d in -5000i64..=5000 {
            let bits = b + d;
            if bits < 0 || bits > 1.0f64.to_bits() as i64 {
                continue;
            }
            let nz = f64::from_bits(bits as u64);
            assert_eq!(
                nz >= t,
                passes(nz, max),
                "max {max}, nz {nz:e}, bound {t:e}"
            );
        }
    }

    #[test]
    fn normal_z_bound_is_the_slope_test_at_the_edges() {
        for max in [
            0.0,
            1e-9,
            1.0,
            29.999_999_999,
            30.0,
            30.000_000_001,
            45.0,
            89.999,
            90.0,
            180.0,
            -1.0,
        ] {
            check_around(max);
        }
        assert_eq!(min_normal_z(-1.0), f64::INFINITY);
        assert_eq!(min_normal_z(90.0), 0.0);
        // A missing cell's NaN normal never passes.
        let nan_nz = [f64::NAN; 3][2];
        assert_eq!(nan_nz.partial_cmp(&min_normal_z(30.0)), None);
    }

    proptest! {
        /// Random limits and random normals: the bound and the slope test agree.
        #[test]
        fn normal_z_bound_is_the_slope_test(max in 0.0f64..90.0, nz in prop::collection::vec(0.0f64..=1.0, 64)) {
            let t = min_normal_z(max);
            for z in nz {
                prop_assert_eq!(z >= t, passes(z, max));
            }
            check_around(max);
        }
    }
}
