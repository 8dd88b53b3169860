//! A grid mission: one search per leg between start, via points and goal, the legs
//! joined, optionally smoothed any-angle, then the result body.

use super::run::{GridFailure, plan};
use super::setup::GridSetup;
use crate::plan::error::{PlanError, no_path};
use crate::plan::output::{Draft, Extras, Leg, PlanOutput, endpoint_at};
use crate::plan::request::Smoothing;
use crate::plan::search::Budget;
use crate::plan::smooth;
use crate::terrain::Terrain;
use std::time::Instant;

/// Solves every leg of a grid setup and builds the result body.
pub fn solve(
    terrain: &Terrain,
    setup: &GridSetup,
    waypoints: usize,
    budget: &Budget,
) -> Result<PlanOutput, PlanError> {
    let t0 = Instant::now();
    let mut stops = vec![setup.start];
    stops.extend(setup.via.iter().copied());
    stops.push(setup.goal);
    let mut cells: Vec<(usize, usize)> = Vec::new();
    let mut legs = Vec::new();
    let (mut cost, mut expanded) = (0.0, 0u64);
    let (mut optimal, mut bound) = (true, Some(1.0f64));
    let mut bidirectional = false;
    let nlegs = stops.len() - 1;
    for (i, w) in stops.windows(2).enumerate() {
        let last = i + 1 == nlegs;
        let leg = GridSetup {
            start: w[0],
            goal: w[1],
            // Via points are exact; the tolerance applies to the final goal.
            goal_tolerance_m: if last { setup.goal_tolerance_m } else { 0.0 },
            via: Vec::new(),
            ..setup.clone()
        };
        let found = plan(terrain, &leg, budget).map_err(|f| match f {
            GridFailure::NoPath {
                expanded: e,
                report,
            } => no_path(&setup.constraints, w[0], w[1], expanded + e, report),
            GridFailure::Stopped {
                reason,
                expanded: e,
            } => PlanError::Stopped {
                reason,
                expanded: expanded + e,
            },
        })?;
        cost += found.cost;
        expanded += found.expanded;
        optimal &= found.optimal;
        bidirectional |= found.bidirectional;
        bound = bound.zip(found.suboptimality_bound).map(|(a, b)| a.max(b));
        let reached = *found.cells.last().expect("a path has cells");
        if nlegs > 1 {
            legs.push(Leg {
                from: endpoint_at(terrain, w[0]),
                to: endpoint_at(terrain, reached),
                cost: found.cost,
                expanded: found.expanded,
                cells: found.cells.len(),
            });
        }
        let skip = usize::from(!cells.is_empty());
        cells.extend(found.cells.into_iter().skip(skip));
        if !last {
            // The next leg starts where this one ended (the via cell itself).
            debug_assert_eq!(reached, w[1]);
        }
    }
    let grid_points: Vec<[f64; 3]> = cells
        .iter()
        .map(|&(r, c)| {
            let (x, y) = terrain.grid.xy(r, c);
            [x, y, terrain.grid.heights()[terrain.grid.index(r, c)]]
        })
        .collect();
    let (points, smoothing) = match setup.smoothing {
        Smoothing::None => (grid_points, None),
        Smoothing::AnyAngle => {
            let rules = smooth::SegmentRules {
                terrain,
                max_slope_deg: setup.constraints.max_slope_deg,
                max_step_m: setup.constraints.max_step_m,
                k: setup.normal_weight,
            };
            let (vertices, report) = smooth::smooth(&rules, &grid_points);
            let pts = if report.applied {
                densify(terrain, &vertices)
            } else {
                grid_points
            };
            (pts, Some(report))
        }
    };
    let applied = smoothing.as_ref().is_some_and(|r| r.applied);
    let goal = *cells.last().expect("a path has cells");
    let draft = Draft {
        points,
        cells: Some(cells.iter().map(|&(r, c)| [r, c]).collect()),
        cost: if applied {
            smoothing.as_ref().map_or(cost, |r| r.cost_after)
        } else {
            cost
        },
        // A smoothed path leaves the graph on which optimality is proven.
        optimal: optimal && !applied,
        suboptimality_bound: if applied { None } else { bound },
        start: endpoint_at(terrain, setup.start),
        goal: endpoint_at(terrain, goal),
        expanded,
        algorithm: setup.algorithm,
        connectivity: Some(setup.connectivity.neighbours()),
        bidirectional,
        extras: Extras {
            legs,
            smoothing,
            ..Extras::default()
        },
    };
    Ok(draft.assemble(terrain, waypoints, t0))
}

/// Densifies a polyline of grid vertices so each piece is at most one cell long,
/// with heights read off the ground (bilinear) rather than interpolated in the air.
fn densify(terrain: &Terrain, vertices: &[[f64; 3]]) -> Vec<[f64; 3]> {
    let s = terrain.grid.cell_size();
    let mut out = vec![vertices[0]];
    for w in vertices.windows(2) {
        let len = ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt();
        let n = ((len / s).ceil() as usize).max(1);
        for i in 1..n {
            let t = i as f64 / n as f64;
            let (x, y) = (
                w[0][0] + t * (w[1][0] - w[0][0]),
                w[0][1] + t * (w[1][1] - w[0][1]),
            );
            let z = smooth::height_at(terrain, x, y).unwrap_or(w[0][2] + t * (w[1][2] - w[0][2]));
            out.push([x, y, z]);
        }
        out.push(w[1]);
    }
    out
}
