//! The pose output step of one Hybrid-A* plan: the replayed samples read on the
//! ground (height, pitch and roll at the rover's heading), what the result counts on
//! them (points, cusps, point turns, [`HybridStats`]) and the [`Draft`] it becomes.

use super::curve::wrap_2pi;
use super::ground::tilt;
use super::primitives::Kind;
use super::replay::{Replay, Sample};
use super::search::Found;
use super::space::HybridSpace;
use super::stats::{Direction, HybridStats, Pose};
use crate::plan::output::{Draft, Extras, endpoint_point};
use crate::plan::request::Algorithm;
use crate::terrain::Terrain;

/// The path as the result's poses, start first.
pub struct Poses(Vec<Pose>);

impl Poses {
    /// Reads the ground at every sample; where it cannot be read (next to a cell
    /// that may not be entered) a pose takes its nearest cell's height, or 0, and no
    /// tilt.
    pub fn new(terrain: &Terrain, space: &HybridSpace, samples: &[Sample]) -> Self {
        let mut poses = Vec::with_capacity(samples.len());
        let mut travelled = 0.0;
        let mut prev: Option<[f64; 3]> = None;
        for smp in samples {
            let [x, y, th] = smp.pose;
            if let Some(p) = prev {
                travelled += (x - p[0]).hypot(y - p[1]);
            }
            prev = Some(smp.pose);
            let (z, pitch, roll) = match space.ground.probe(x, y) {
                Some(pr) => {
                    let (pitch, roll) = tilt(pr.grad, th);
                    (pr.z, pitch.to_degrees(), roll.to_degrees())
                }
                None => {
                    let (r, c) = terrain.grid.cell_of(space.ground.cell_at(x, y) as usize);
                    (terrain.grid.height(r, c).unwrap_or(0.0), 0.0, 0.0)
                }
            };
            poses.push(Pose {
                x,
                y,
                z,
                heading_deg: wrap_2pi(th).to_degrees(),
                curvature: smp.kappa,
                direction: direction(smp.kind),
                s_m: travelled,
                pitch_deg: pitch,
                roll_deg: roll,
            });
        }
        Self(poses)
    }

    /// The result's draft: the poses, the path through their distinct points, the
    /// statistics and the endpoints. Hands the 2-D heuristic back to the cache.
    pub fn into_draft(self, terrain: &Terrain, found: Found, replay: &Replay) -> Draft {
        let space = &found.space;
        let hp = found.hp;
        let stats = HybridStats {
            heading_bins: hp.bins,
            min_turning_radius_m: hp.radius,
            primitives: space.cfg.motions.len(),
            search_cost: found.cost,
            analytic_attempts: space.attempts.get(),
            ends_with_curve: replay.ends_with_curve,
            heuristic_cache: found.cache,
            heuristic_cells_settled: space.settled_cells(),
            states_reached: found.report.reached_count() as u64,
            cusps: self.cusps(),
            point_turns: self.point_turns(),
            footprint_m: hp.footprint.as_ref().map(|f| f.size()),
        };
        let endpoint = |x: f64, y: f64| {
            let (row, col) = terrain.grid.cell_of(space.ground.cell_at(x, y) as usize);
            let z = space
                .ground
                .probe(x, y)
                .map_or_else(|| terrain.grid.height(row, col).unwrap_or(0.0), |p| p.z);
            endpoint_point(terrain, (row, col), [x, y, z])
        };
        let start = endpoint(hp.start[0], hp.start[1]);
        let goal = endpoint(hp.goal_xy[0], hp.goal_xy[1]);
        let expanded = found.report.expanded;
        found.release();
        Draft {
            points: self.points(),
            cells: None,
            cost: replay.plain_cost,
            optimal: false,
            suboptimality_bound: None,
            start,
            goal,
            expanded,
            algorithm: Algorithm::HybridAstar,
            connectivity: None,
            bidirectional: false,
            extras: Extras {
                poses: Some(self.0),
                hybrid: Some(stats),
                ..Extras::default()
            },
        }
    }

    /// The pose positions with repeats (turns in place) dropped.
    fn points(&self) -> Vec<[f64; 3]> {
        let mut points: Vec<[f64; 3]> = Vec::with_capacity(self.0.len());
        for p in &self.0 {
            if points.last().is_none_or(|q| q[0] != p.x || q[1] != p.y) {
                points.push([p.x, p.y, p.z]);
            }
        }
        points
    }

    /// Changes between forward and reverse, across any turns in place between them.
    fn cusps(&self) -> usize {
        let moving: Vec<Direction> = self
            .0
            .iter()
            .map(|p| p.direction)
            .filter(|d| *d != Direction::TurnInPlace)
            .collect();
        moving.windows(2).filter(|w| w[0] != w[1]).count()
    }

    /// Runs of turning in place, one at the start included.
    fn point_turns(&self) -> usize {
        let poses = &self.0;
        poses
            .windows(2)
            .filter(|w| {
                w[1].direction == Direction::TurnInPlace && w[0].direction != Direction::TurnInPlace
            })
            .count()
            + usize::from(
                poses
                    .first()
                    .is_some_and(|p| p.direction == Direction::TurnInPlace),
            )
    }
}

fn direction(kind: Kind) -> Direction {
    match kind {
        Kind::Forward => Direction::Forward,
        Kind::Reverse => Direction::Reverse,
        Kind::TurnInPlace => Direction::TurnInPlace,
    }
}
