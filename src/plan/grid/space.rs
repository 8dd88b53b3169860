//! The grid as a [`SearchSpace`]: passability from the surface records, the eight
//! (or four) moves costed branch-free, and the grid heuristics.

use super::objective::{MoveCost, Reference};
use super::setup::{Connectivity, GridSetup};
use crate::plan::cost::{MOVES, min_normal_z};
use crate::plan::request::{Algorithm, HeuristicKind};
use crate::plan::search::{self, EveryMove, SearchSpace, Visit};
use crate::terrain::Terrain;
use crate::terrain::layers::{normal_and_z as end, nz_of, slope_deg_of};

/// The grid as a search space, for one setup. Nothing is precomputed per setup:
/// passability is read off the terrain's shared surface records (a NaN normal for
/// missing cells and cells without a normal, so one comparison covers every cell
/// verdict), so a short search on a large map costs only what it touches.
pub struct GridSpace<'a, O: MoveCost = Reference> {
    /// What a move costs: `reference-v1` unless the job asks for another model.
    obj: O,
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
    d: [f64; 8],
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

impl<'a> GridSpace<'a, Reference> {
    /// The space of a `reference-v1` setup.
    pub fn new(terrain: &'a Terrain, p: &GridSetup) -> Self {
        Self::with(terrain, p, Reference)
    }
}

impl<'a, O: MoveCost> GridSpace<'a, O> {
    /// The space of a setup under the objective `obj`.
    pub fn with(terrain: &'a Terrain, p: &GridSetup, obj: O) -> Self {
        let grid = &terrain.grid;
        let (rows, cols, s) = (grid.rows(), grid.cols(), grid.cell_size());
        let icols = cols as isize;
        let offsets = MOVES.map(|(dr, dc)| dr * icols + dc);
        // d = s (straight) or s * sqrt(2) (diagonal) exactly as the cost model writes it.
        let diag = s * std::f64::consts::SQRT_2;
        let d = [0, 1, 2, 3, 4, 5, 6, 7].map(|m| if m < 4 { s } else { diag });
        let d2 = d.map(|d| d * d);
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
            obj,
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
            d,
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
        if !O::DISTANCE_HEURISTICS {
            if let Heuristic::Zero = self.heuristic {
                return 0.0;
            }
            let dist = self.d[0] * (dr * dr + dc * dc).sqrt();
            return self
                .obj
                .bound((dist - self.tol_m).max(0.0), end(self.surf[i]).1);
        }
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

    /// A lower bound of every move's search cost (0 where the model has none): the
    /// straight move is the shortest.
    pub fn least_move_cost(&self) -> f64 {
        self.obj.least(self.d[0], self.k)
    }

    /// The states in the rows above and below `state`, whose cost words an
    /// expansion reads besides its own row's (see
    /// [`SearchSpace::prefetch_records`]).
    #[inline(always)]
    pub fn neighbour_rows(&self, state: u32) -> [u32; 2] {
        let c = self.cols as u32;
        [state.wrapping_sub(c), state.wrapping_add(c)]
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

impl<O: MoveCost> SearchSpace for GridSpace<'_, O> {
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
        if !O::DISTANCE_HEURISTICS {
            return None;
        }
        let span = self.d2[7].sqrt() * (2.0 + 2.0 * self.k.max(0.0));
        (span > 0.0 && span.is_finite()).then_some(span)
    }

    /// `reference-v1` is symmetric, and so is its arithmetic here bit for bit: the
    /// reverse move sees `-dz` (same square), the same length and the same products
    /// in the dot (multiplication commutes exactly), and the same cells to pass.
    const REVERSIBLE: bool = O::SYMMETRIC;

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
                step[m] = self
                    .obj
                    .cost(self.d[m], self.d2[m], self.k, a, b, next[m] as usize);
            }
            let pass = u32::from(search::mask8(|m| {
                self.passes(nz[m]) && !self.obj.closed(next[m] as usize)
            }));
            let low = u32::from(search::mask8(|m| (zb[m] - a.1).abs() <= self.max_step));
            // No corner cutting: a diagonal needs both its orthogonal cells passable.
            let b = |k: u32| (pass >> k) & 1;
            let corners =
                (b(0) & b(1)) | (b(2) & b(1)) << 1 | (b(0) & b(3)) << 2 | (b(2) & b(3)) << 3;
            let moves = if self.nmoves == 8 { 0xFF } else { 0x0F };
            let valid = pass & low & (0x0F | corners << 4) & moves;
            let (rf, cf) = (r as f64, c as f64);
            v.offer_eight(
                &next,
                &step,
                valid as u8,
                |_| (),
                |m| {
                    let (dr, dc) = MOVES[m];
                    self.heuristic_at(rf + dr as f64, cf + dc as f64, next[m] as usize)
                },
            );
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
                && self.passable(nr as usize * self.cols + nc as usize)
                && !self.obj.closed(nr as usize * self.cols + nc as usize);
        }
        for m in 0..self.nmoves {
            if !pass[m] || (m >= 4 && !(pass[CORNERS[m].0] && pass[CORNERS[m].1])) {
                continue;
            }
            let j = (i as isize + self.offsets[m]) as usize;
            let b = end(self.surf[j]);
            if (b.1 - a.1).abs() <= self.max_step {
                v.offer(
                    j as u32,
                    self.obj.cost(self.d[m], self.d2[m], self.k, a, b, j),
                    (),
                );
            }
        }
    }
}
