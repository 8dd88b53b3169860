//! The grid family's setup: a request with its endpoints resolved to
//! cells and its parameters checked, ready for any number of searches.

use crate::plan::objective::PathCosts;
use crate::plan::request::{
    Algorithm, Constraints, CostModel, HeuristicKind, PlanRequest, Smoothing,
};
use crate::plan::zones::Overlay;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Connectivity {
    Four,
    Eight,
}

impl Connectivity {
    /// As the request and the result spell it.
    pub fn neighbours(self) -> u8 {
        match self {
            Connectivity::Four => 4,
            Connectivity::Eight => 8,
        }
    }
}

/// A fully validated grid setup (endpoints on the grid, parameters in range).
#[derive(Debug, Clone)]
pub struct GridSetup {
    pub start: (usize, usize),
    pub goal: (usize, usize),
    /// Any cell whose centre lies within this many metres of the goal's ends the search.
    pub goal_tolerance_m: f64,
    pub algorithm: Algorithm,
    pub heuristic: HeuristicKind,
    pub connectivity: Connectivity,
    pub weight: f64,
    pub constraints: Constraints,
    /// What the search minimises.
    pub model: CostModel,
    /// `k` of `reference-v1`.
    pub normal_weight: f64,
    /// The parameters of `energy-v1` and `time-v1`, and what the result's energy
    /// and time are measured with.
    pub costs: PathCosts,
    /// Thesis heuristic weights (alpha, beta, gamma).
    pub thesis_weights: [f64; 3],
    /// Cells to pass through, in order, between start and goal.
    pub via: Vec<(usize, usize)>,
    /// Any-angle smoothing of the result.
    pub smoothing: Smoothing,
    /// The job's keep-outs, clearance, penalty zones and layers, when it has any.
    pub overlay: Option<std::sync::Arc<Overlay>>,
    /// Search from both ends on two threads, where that is exact (see
    /// [`super::plan`]); `None`, the default, does where the terrain is large
    /// ([`super::two_sided_wanted`]).
    pub bidirectional: Option<bool>,
}

impl GridSetup {
    /// The grid setup of a request whose parameters passed validation, between
    /// endpoint cells already checked passable.
    pub fn new(
        req: &PlanRequest,
        start: (usize, usize),
        goal: (usize, usize),
        via: Vec<(usize, usize)>,
        overlay: Option<Overlay>,
    ) -> Self {
        let p = &req.planner;
        Self {
            start,
            goal,
            algorithm: p.algorithm,
            heuristic: p.heuristic,
            connectivity: if p.connectivity == 4 {
                Connectivity::Four
            } else {
                Connectivity::Eight
            },
            weight: p.weight,
            constraints: req.constraints.clone(),
            model: req.cost.model,
            normal_weight: req.cost.normal_weight,
            costs: req.path_costs(),
            thesis_weights: [p.alpha, p.beta, p.gamma],
            goal_tolerance_m: p.goal_tolerance_m.unwrap_or(0.0),
            via,
            smoothing: p.smoothing_or(Smoothing::None),
            bidirectional: p.bidirectional,
            overlay: overlay.map(std::sync::Arc::new),
        }
    }
}
