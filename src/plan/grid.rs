//! The 8- or 4-connected grid of `reference-v1` as a [`SearchSpace`], and the grid
//! planners built on the one engine: A*, Dijkstra, weighted A*, the thesis's A*.

use super::request::{Algorithm, Constraints, HeuristicKind};
use super::search::{self, Budget, Outcome, SearchSpace, Settings, StopReason};
use crate::terrain::Terrain;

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
    let slope = terrain.layers.slope_deg[index];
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
            CellVerdict::Missing => "has no height (missing or nodata)".into(),
            CellVerdict::NoNormal => {
                "has no surface normal (no neighbour with a height along x or y)".into()
            }
            CellVerdict::TooSteep { slope_deg } => {
                format!("has slope {slope_deg:.1} deg > max_slope_deg {max_slope_deg}")
            }
        }
    }
}

/// A fully validated grid problem (endpoints on the grid, parameters in range).
#[derive(Debug, Clone)]
pub struct GridProblem {
    pub start: (usize, usize),
    pub goal: (usize, usize),
    pub algorithm: Algorithm,
    pub heuristic: HeuristicKind,
    pub connectivity: Connectivity,
    pub weight: f64,
    pub constraints: Constraints,
    /// `k` of the cost model.
    pub normal_weight: f64,
    /// Thesis heuristic weights (alpha, beta, gamma).
    pub thesis_weights: [f64; 3],
    /// Resolved RRT-family parameters; `Some` exactly for sampling algorithms.
    pub sampling: Option<super::sampling::SamplingParams>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Connectivity {
    Four,
    Eight,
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
}

#[derive(Debug, Clone, PartialEq)]
pub enum GridFailure {
    /// The search exhausted the region reachable from the start.
    NoPath {
        expanded: u64,
        reachable_cells: u64,
    },
    Stopped {
        reason: StopReason,
        expanded: u64,
    },
}

#[derive(Clone, Copy)]
struct Move {
    dr: isize,
    dc: isize,
    /// Squared horizontal length of the move.
    d2: f64,
    diagonal: bool,
}

/// The grid as a search space, for one problem.
pub struct GridSpace<'a> {
    terrain: &'a Terrain,
    rows: usize,
    cols: usize,
    passable: Vec<bool>,
    moves: Vec<Move>,
    max_step: f64,
    k: f64,
    goal: usize,
    goal_rc: (f64, f64),
    goal_z: f64,
    heuristic: Heuristic,
}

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
        let passable = (0..grid.len())
            .map(|i| cell_verdict(terrain, p.constraints.max_slope_deg, i) == CellVerdict::Ok)
            .collect();
        let mut moves = vec![
            Move {
                dr: 0,
                dc: 1,
                d2: s * s,
                diagonal: false,
            },
            Move {
                dr: 1,
                dc: 0,
                d2: s * s,
                diagonal: false,
            },
            Move {
                dr: 0,
                dc: -1,
                d2: s * s,
                diagonal: false,
            },
            Move {
                dr: -1,
                dc: 0,
                d2: s * s,
                diagonal: false,
            },
        ];
        if p.connectivity == Connectivity::Eight {
            // d = s * sqrt(2) exactly as the cost model writes it, squared.
            let dd = (s * std::f64::consts::SQRT_2).powi(2);
            for (dr, dc) in [(1, 1), (1, -1), (-1, 1), (-1, -1)] {
                moves.push(Move {
                    dr,
                    dc,
                    d2: dd,
                    diagonal: true,
                });
            }
        }
        let heuristic = match p.algorithm {
            Algorithm::Dijkstra => Heuristic::Zero,
            Algorithm::Astar => Heuristic::Kind(p.heuristic, s),
            Algorithm::ThesisAstar => Heuristic::Thesis {
                alpha: p.thesis_weights[0],
                beta: p.thesis_weights[1],
                gamma: p.thesis_weights[2],
            },
            // Sampling planners never search the grid (`plan::solve` routes them).
            Algorithm::Rrt
            | Algorithm::RrtStar
            | Algorithm::InformedRrtStar
            | Algorithm::ThetaRrt => Heuristic::Kind(p.heuristic, s),
        };
        let goal = grid.index(p.goal.0, p.goal.1);
        Self {
            terrain,
            rows,
            cols,
            passable,
            moves,
            max_step: p.constraints.max_step_m.unwrap_or(f64::INFINITY),
            k: p.normal_weight,
            goal,
            goal_rc: (p.goal.0 as f64, p.goal.1 as f64),
            goal_z: grid.heights()[goal],
            heuristic,
        }
    }

    pub fn passable(&self, index: usize) -> bool {
        self.passable[index]
    }
}

impl SearchSpace for GridSpace<'_> {
    type Payload = ();

    fn num_states(&self) -> usize {
        self.rows * self.cols
    }

    #[inline]
    fn heuristic(&self, state: u32, _: &()) -> f64 {
        let i = state as usize;
        let (r, c) = ((i / self.cols) as f64, (i % self.cols) as f64);
        let (dr, dc) = ((r - self.goal_rc.0).abs(), (c - self.goal_rc.1).abs());
        match self.heuristic {
            Heuristic::Zero => 0.0,
            Heuristic::Kind(kind, s) => match kind {
                HeuristicKind::Euclidean => s * (dr * dr + dc * dc).sqrt(),
                HeuristicKind::Octile => {
                    s * (dr.max(dc) + (std::f64::consts::SQRT_2 - 1.0) * dr.min(dc))
                }
                HeuristicKind::Manhattan => s * (dr + dc),
                HeuristicKind::Chebyshev => s * dr.max(dc),
            },
            Heuristic::Thesis { alpha, beta, gamma } => {
                let s = self.terrain.grid.cell_size();
                let h_dist = s * (dr * dr + dc * dc).sqrt();
                let h_normal = self.terrain.layers.slope_deg[i].to_radians();
                let h_elev = (self.terrain.grid.heights()[i] - self.goal_z).abs();
                alpha * h_dist + beta * h_normal + gamma * h_elev
            }
        }
    }

    #[inline]
    fn is_goal(&self, state: u32) -> bool {
        state as usize == self.goal
    }

    #[inline]
    fn expand(&self, state: u32, _: &(), emit: &mut impl FnMut(u32, f64, ())) {
        let i = state as usize;
        let (r, c) = ((i / self.cols) as isize, (i % self.cols) as isize);
        let z = self.terrain.grid.heights();
        let normals = &self.terrain.layers.normals;
        let (za, na) = (z[i], normals[i]);
        let cols = self.cols as isize;
        for m in &self.moves {
            let (nr, nc) = (r + m.dr, c + m.dc);
            if nr < 0 || nc < 0 || nr as usize >= self.rows || nc >= cols {
                continue;
            }
            let j = (nr * cols + nc) as usize;
            if !self.passable[j] {
                continue;
            }
            // No corner cutting: both orthogonal cells of a diagonal must be passable.
            if m.diagonal
                && !(self.passable[(r * cols + nc) as usize]
                    && self.passable[(nr * cols + c) as usize])
            {
                continue;
            }
            let dz = z[j] - za;
            if dz.abs() > self.max_step {
                continue;
            }
            let nb = normals[j];
            let dot = na[0] * nb[0] + na[1] * nb[1] + na[2] * nb[2];
            let cost = (m.d2 + dz * dz).sqrt() * (1.0 + self.k * (1.0 - dot));
            emit(j as u32, cost, ());
        }
    }
}

/// Whether the heuristic is admissible for this problem (so A* is optimal).
fn admissible(p: &GridProblem) -> bool {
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
        Algorithm::Rrt | Algorithm::RrtStar | Algorithm::InformedRrtStar | Algorithm::ThetaRrt => {
            false
        }
    }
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
    let report = search::best_first(&space, start, (), Settings { weight }, budget);
    match report.outcome {
        Outcome::Found { path, cost } => {
            let admissible = admissible(p);
            let optimal = admissible && weight == 1.0;
            Ok(GridPlan {
                cells: path.iter().map(|&s| grid.cell_of(s as usize)).collect(),
                cost,
                expanded: report.expanded,
                optimal,
                suboptimality_bound: admissible.then_some(weight),
            })
        }
        Outcome::Exhausted => Err(GridFailure::NoPath {
            expanded: report.expanded,
            reachable_cells: report.g.iter().filter(|g| g.is_finite()).count() as u64,
        }),
        Outcome::Stopped(reason) => Err(GridFailure::Stopped {
            reason,
            expanded: report.expanded,
        }),
    }
}
