//! Runs a prepared setup on its family's planner.

use super::error::PlanError;
use super::output::PlanOutput;
use super::prepare::Prepared;
use super::search::Budget;
use super::{grid, hybrid, sampling};
use crate::terrain::Terrain;

/// Solves a prepared setup (all legs) and builds the result body, with the path's
/// `energy_wh` and `time_s` under `energy-v1` and `time-v1` whatever the objective.
pub fn solve(
    terrain: &Terrain,
    prepared: &Prepared,
    waypoints: usize,
    budget: &Budget,
) -> Result<PlanOutput, PlanError> {
    let mut out = match prepared {
        Prepared::Grid(g) => grid::legs::solve(terrain, g, waypoints, budget),
        Prepared::Sampling(s) => sampling::solve::solve(terrain, s, waypoints, budget),
        Prepared::Hybrid(h) => hybrid::solve::solve(terrain, h, waypoints, budget),
    }?;
    let costs = prepared.costs();
    (out.path.energy_wh, out.path.time_s) = costs.of_path(&out.path.points);
    out.cost_parameters = costs.params.clone();
    Ok(out)
}
