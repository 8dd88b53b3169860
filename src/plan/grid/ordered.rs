//! A tour on the grid: the goals of a setup (its `via` cells) put in the order that
//! minimises the total cost ([`crate::plan::tour`]) over the exact matrix between
//! the stops ([`super::matrix`]), as a setup whose legs then plan that order.

use super::matrix::matrix;
use super::setup::GridSetup;
use crate::plan::error::PlanError;
use crate::plan::search::Budget;
use crate::plan::tour::{End, Tour, order};
use crate::terrain::Terrain;

/// Orders the setup's goals (`p.via`, as the request listed them) from `p.start`,
/// ending as `end` says (`Fixed`: at `p.goal`). Returns the setup whose `via` and
/// `goal` visit them in that order, and the tour (`order` indexes the goals from 1).
pub fn order_goals(
    terrain: &Terrain,
    p: &GridSetup,
    end: End,
    budget: &Budget,
) -> Result<(GridSetup, Tour), PlanError> {
    let goals = &p.via;
    let k = goals.len();
    // Stops: 0 = start, 1..=k goals, k + 1 = the fixed end.
    let mut stops = vec![p.start];
    stops.extend(goals.iter().copied());
    if end == End::Fixed {
        stops.push(p.goal);
    }
    let sources = &stops[..=k];
    let m = matrix(terrain, p, sources, &stops, budget).map_err(|reason| PlanError::Stopped {
        reason,
        expanded: 0,
    })?;
    let cost = |a: usize, b: usize| m.entries[a][b].as_ref().map_or(f64::INFINITY, |e| e.cost);
    let Some(tour) = order(&cost, k, end) else {
        // Name a goal no other stop reaches, or the end.
        let unreached = (1..stops.len())
            .find(|&b| (0..=k).all(|a| a == b || cost(a, b).is_infinite()))
            .map_or_else(
                || "no order of the goals is drivable".to_string(),
                |b| match b {
                    b if b <= k => format!(
                        "goals[{}] cannot be reached from the start or any other goal",
                        b - 1
                    ),
                    _ => "the end cannot be reached from any goal".to_string(),
                },
            );
        return Err(PlanError::NoPath {
            detail: unreached,
            expanded: m.expanded,
            report: None,
        });
    };
    let ordered: Vec<(usize, usize)> = tour.order.iter().map(|&g| stops[g]).collect();
    let mut out = p.clone();
    match end {
        End::Open => {
            out.goal = *ordered.last().expect("at least one goal");
            out.via = ordered[..k - 1].to_vec();
        }
        End::Return => {
            out.goal = p.start;
            out.via = ordered;
        }
        End::Fixed => out.via = ordered,
    }
    Ok((out, tour))
}
