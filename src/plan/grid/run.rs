//! One grid search (a leg): one-sided or two-sided on the engine, and what it found.

use super::explain::explain;
use super::objective::{Base, Energy, MoveCost, Overlaid, Reference, Time};
use super::setup::{Connectivity, GridSetup};
use super::space::GridSpace;
use crate::plan::error::NoPathReport;
use crate::plan::request::{Algorithm, CostModel, HeuristicKind};
use crate::plan::search::{self, Budget, Outcome, Settings, StopReason};
use crate::terrain::Terrain;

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

#[derive(Debug, Clone, PartialEq)]
pub enum GridFailure {
    NoPath { expanded: u64, report: NoPathReport },
    Stopped { reason: StopReason, expanded: u64 },
}

/// Whether the heuristic is admissible and consistent for this setup.
fn consistent(p: &GridSetup) -> bool {
    // `energy-v1` and `time-v1` use their own bounds (`objective.rs`), whatever
    // `planner.heuristic` says; validation admits only astar and dijkstra for them.
    if p.model != CostModel::ReferenceV1 {
        return true;
    }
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

/// Something to run under a setup's objective, whichever model and overlay it is
/// (a generic closure, which Rust closures cannot be).
pub(super) trait WithObjective {
    type Out;
    fn run<O: MoveCost>(self, obj: O) -> Self::Out;
}

/// Runs `v` under the setup's cost model, wrapped in its overlay when it has one.
pub(super) fn with_objective<V: WithObjective>(terrain: &Terrain, p: &GridSetup, v: V) -> V::Out {
    let grid = &terrain.grid;
    match p.model {
        CostModel::ReferenceV1 => zoned(p, v, Reference),
        CostModel::EnergyV1 => {
            let goal_z =
                (p.goal_tolerance_m == 0.0).then(|| grid.heights()[grid.index(p.goal.0, p.goal.1)]);
            let obj = Energy {
                p: p.costs.params.energy,
                goal_z,
            };
            zoned(p, v, obj)
        }
        CostModel::TimeV1 => {
            let obj = Time {
                p: p.costs.params.time,
                theta_lim_deg: p.constraints.max_slope_deg,
            };
            zoned(p, v, obj)
        }
    }
}

/// The model under the job's overlay when it has one; the plain model otherwise.
fn zoned<V: WithObjective, O: Base>(p: &GridSetup, v: V, obj: O) -> V::Out {
    match p.overlay.as_deref() {
        None => v.run(obj),
        Some(overlay) => v.run(Overlaid {
            inner: obj,
            overlay,
        }),
    }
}

/// Plans on the grid under the setup's cost model. Endpoints must already be
/// validated as passable.
pub fn plan(terrain: &Terrain, p: &GridSetup, budget: &Budget) -> Result<GridPlan, GridFailure> {
    struct Plan<'a> {
        terrain: &'a Terrain,
        p: &'a GridSetup,
        budget: &'a Budget,
    }
    impl WithObjective for Plan<'_> {
        type Out = Result<GridPlan, GridFailure>;
        fn run<O: MoveCost>(self, obj: O) -> Self::Out {
            plan_with(self.terrain, self.p, self.budget, obj)
        }
    }
    with_objective(terrain, p, Plan { terrain, p, budget })
}

fn plan_with<O: MoveCost>(
    terrain: &Terrain,
    p: &GridSetup,
    budget: &Budget,
    obj: O,
) -> Result<GridPlan, GridFailure> {
    let space = GridSpace::with(terrain, p, obj);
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
    // Only `reference-v1`'s two-sided search is benchmarked and tested.
    let two_sided = two_sided_wanted(p.bidirectional, grid.len())
        && p.model == CostModel::ReferenceV1
        && p.overlay.is_none()
        && consistent
        && weight == 1.0
        && p.goal_tolerance_m == 0.0
        && p.start != p.goal;
    let report = if two_sided {
        let mut back = p.clone();
        (back.start, back.goal) = (p.goal, p.start);
        let bspace = GridSpace::with(terrain, &back, obj);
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
            cost: cost
                + obj.offset(
                    grid.heights()[path[0] as usize],
                    grid.heights()[*path.last().expect("a path has a cell") as usize],
                ),
            cells: path.iter().map(|&s| grid.cell_of(s as usize)).collect(),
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
