//! Why planning did not produce a path, in terms a caller can act on.

use super::request::Constraints;
use super::search::StopReason;
use crate::field::FieldError;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// Why planning did not produce a path.
#[derive(Debug, Clone, PartialEq)]
pub enum PlanError {
    /// The request does not fit the terrain or its parameters are out of range.
    Invalid(Vec<FieldError>),
    /// No path exists under the constraints.
    NoPath {
        detail: String,
        expanded: u64,
        /// What the grid search saw at the edge of the reachable region (grid
        /// planners; sampling planners explain themselves in `detail`).
        report: Option<Box<NoPathReport>>,
    },
    /// A sampling planner used its whole iteration budget without reaching the
    /// goal: not a proof that no path exists, which only a complete search gives.
    BudgetExhausted { detail: String, iterations: u64 },
    /// The search stopped before it finished.
    Stopped { reason: StopReason, expanded: u64 },
}

impl std::fmt::Display for PlanError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PlanError::Invalid(errs) => {
                let all: Vec<String> = errs.iter().map(ToString::to_string).collect();
                write!(f, "invalid request: {}", all.join("; "))
            }
            PlanError::NoPath { detail, .. } | PlanError::BudgetExhausted { detail, .. } => {
                f.write_str(detail)
            }
            PlanError::Stopped { reason, expanded } => {
                write!(f, "stopped ({reason:?}) after {expanded} expansions")
            }
        }
    }
}

impl std::error::Error for PlanError {}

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
    /// Target cell in a keep-out zone (`constraints.keep_out`).
    #[serde(default)]
    pub keep_out: u64,
    /// Target cell nearer than `constraints.clearance_m` to an impassable cell.
    #[serde(default)]
    pub clearance: u64,
    /// Target cell impassable on a weighted layer (`cost.layers`).
    #[serde(default)]
    pub layer: u64,
}

/// The no-path error of a grid leg, with the limits that applied and what the
/// search saw at the edge of the reachable region.
pub fn no_path(
    constraints: &Constraints,
    from: (usize, usize),
    to: (usize, usize),
    expanded: u64,
    report: NoPathReport,
) -> PlanError {
    let limits = format!(
        "max_slope_deg {}{}",
        constraints.max_slope_deg,
        constraints
            .max_step_m
            .map(|m| format!(", max_step_m {m}"))
            .unwrap_or_default()
    );
    let b = &report.blocked_by;
    PlanError::NoPath {
        detail: format!(
            "no path from ({},{}) to ({},{}) under {limits}: {} cells are reachable; the nearest to the goal is ({},{}) at {:.2} m. Moves out of the reachable region were refused by slope {} times, step {} times, nodata/obstacles {} times, missing normals {} times and corner cutting {} times{}",
            from.0,
            from.1,
            to.0,
            to.1,
            report.reachable_cells,
            report.nearest_cell[0],
            report.nearest_cell[1],
            report.nearest_distance_m,
            b.slope,
            b.step,
            b.nodata,
            b.no_normal,
            b.corner,
            if b.keep_out + b.clearance + b.layer > 0 {
                format!(
                    "; the job's zones refused {} moves into keep-outs, {} within clearance_m and {} onto impassable layer cells",
                    b.keep_out, b.clearance, b.layer
                )
            } else {
                String::new()
            }
        ),
        expanded,
        report: Some(Box::new(report)),
    }
}
