//! The search step of one Hybrid-A* plan: the motion table, the goal, the 2-D
//! heuristic (cached across plans) and the SE(2) space, then the engine's run from
//! the start pose. A failed run hands the 2-D heuristic back to the cache at once, a
//! found path once its result is built ([`Found::release`]).

use super::curve::wrap_2pi;
use super::ground::{self, Ground};
use super::heuristic;
use super::primitives::{self, Motion};
use super::setup::{HybridSetup, MAX_POSE_SPACING_M};
use super::space::{Config, Goal, HybridSpace, Node, Penalties, START};
use super::stats::CacheUse;
use crate::plan::error::PlanError;
use crate::plan::request::GoalHeading;
use crate::plan::search::{self, Budget, Outcome, Report, SearchSpace as _, Settings, StopReason};
use crate::terrain::Terrain;
use std::f64::consts::PI;

/// A prepared problem set up on the engine, ready to run.
pub struct Search<'a> {
    hp: &'a HybridSetup,
    space: HybridSpace<'a>,
    cache: CacheUse,
}

/// A search that reached the goal: what the replay and the poses read.
pub struct Found<'a> {
    pub hp: &'a HybridSetup,
    pub space: HybridSpace<'a>,
    pub cache: CacheUse,
    pub report: Report<Node>,
    /// The states of the path, start to terminal.
    pub path: Vec<u32>,
    /// The cost the search minimised (with the penalties).
    pub cost: f64,
}

impl<'a> Search<'a> {
    /// Builds the space; fails only when the budget stops the 2-D heuristic's search.
    pub fn new(
        terrain: &'a Terrain,
        hp: &'a HybridSetup,
        budget: &Budget,
    ) -> Result<Self, PlanError> {
        let s = terrain.grid.cell_size();
        let ds_max = MAX_POSE_SPACING_M.min(s / 2.0);
        let spec = primitives::Spec {
            min_turning_radius_m: hp.radius,
            heading_bins: hp.bins,
            allow_reverse: hp.allow_reverse,
            allow_point_turn: hp.allow_point_turn,
        };
        let motions = primitives::table(&spec, s, ds_max);
        // Cells whose centre is this close may hold the end of a path within tolerance.
        let region = hp.pos_tol + s * std::f64::consts::FRAC_1_SQRT_2;
        let start_cell = terrain
            .grid
            .nearest_cell(hp.start[0], hp.start[1])
            .map_or(0, |(r, c)| terrain.grid.index(r, c) as u32);
        let mut key = heuristic::Key::new(
            &terrain.id,
            hp.goal_xy,
            region,
            &hp.limits,
            hp.normal_weight,
            start_cell,
        );
        key.zones = hp.overlay.clone();
        key.footprint = hp
            .footprint
            .as_ref()
            .map(|f| [f.core_radius().to_bits(), f.clear_reach() as u64]);
        // The cached search brings the traversability mask (and the footprint's
        // clear cells) it was built with.
        let cached = heuristic::take(&key);
        let overlay = hp.overlay.as_deref();
        let mask = match &cached {
            Some(d) => d.mask.clone(),
            None => ground::mask(terrain, hp.limits.max_slope_deg, overlay),
        };
        let ground = Ground::with_mask(terrain, hp.limits, mask)
            .with_zones(overlay)
            .with_footprint(hp.footprint.as_ref());
        let (dist, cache) = match cached {
            Some(d) => (d, CacheUse::Hit),
            None => {
                let d = heuristic::Dist2d::new(
                    key,
                    &ground,
                    hp.goal_xy,
                    region,
                    hp.normal_weight,
                    budget,
                )
                .map_err(|reason: StopReason| PlanError::Stopped {
                    reason,
                    expanded: 0,
                })?;
                (d, CacheUse::Miss)
            }
        };
        let ground = ground.with_clear(dist.clear.clone());
        let space = HybridSpace::new(ground, config(hp, motions, ds_max), dist);
        Ok(Self { hp, space, cache })
    }

    /// Runs the engine from the start pose: the path found, or why there is none.
    pub fn run(self, budget: &Budget) -> Result<Found<'a>, PlanError> {
        let Self { hp, space, cache } = self;
        let start_cell = space.ground.cell_at(hp.start[0], hp.start[1]);
        let start_state = space.state(start_cell, hp.start[2]);
        let start_node = Node {
            pose: hp.start,
            motion: START,
            end: 0,
        };
        if !space.heuristic(start_state, &start_node).is_finite() {
            let settled = space.settled_cells();
            heuristic::put(space.into_dist());
            return Err(no_path(
                format!(
                    "no path {} under {}: not even a grid path joins them (the {settled} cells connected to the goal region do not include the start's{})",
                    ends_text(hp),
                    limits_text(hp),
                    if hp.footprint.as_ref().is_some_and(|f| f.core_radius() > 0.0) {
                        "; cells too near a blocked one for the footprint are left out"
                    } else {
                        ""
                    }
                ),
                0,
            ));
        }
        let report = search::best_first(
            &space,
            start_state,
            start_node,
            // max(2-D distance, curve length) is not consistent: the binary heap.
            Settings {
                weight: hp.weight,
                consistent: false,
            },
            budget,
        );
        let (path, cost) = match &report.outcome {
            Outcome::Found { path, cost } => (path.clone(), *cost),
            Outcome::Exhausted => {
                heuristic::put(space.into_dist());
                return Err(no_path(
                    format!(
                        "no kinematically feasible path {} with min_turning_radius_m {}{}{} under {}: all {} reachable (cell, heading) states were searched",
                        ends_text(hp),
                        hp.radius,
                        if hp.allow_reverse {
                            ", reverse"
                        } else {
                            ", no reverse"
                        },
                        if hp.allow_point_turn {
                            ", point turns"
                        } else {
                            ", no point turns"
                        },
                        limits_text(hp),
                        report.reached_count()
                    ),
                    report.expanded,
                ));
            }
            Outcome::Stopped(reason) => {
                heuristic::put(space.into_dist());
                return Err(PlanError::Stopped {
                    reason: *reason,
                    expanded: report.expanded,
                });
            }
        };
        Ok(Found {
            hp,
            space,
            cache,
            report,
            path,
            cost,
        })
    }
}

impl Found<'_> {
    /// Hands the 2-D heuristic back to the cache for the next plan with its key.
    pub fn release(self) {
        heuristic::put(self.space.into_dist());
    }
}

/// The space's settings from the prepared problem.
fn config(hp: &HybridSetup, motions: Vec<Motion>, ds_max: f64) -> Config {
    let mut targets = [0.0; 2];
    let n_targets = match hp.goal_mode {
        GoalHeading::Any => 0,
        GoalHeading::Forward => {
            targets[0] = hp.goal_heading;
            1
        }
        GoalHeading::Bidirectional => {
            targets = [hp.goal_heading, wrap_2pi(hp.goal_heading + PI)];
            2
        }
    };
    let [ns, ch, rv, pt] = hp.penalties;
    Config {
        motions,
        bins: hp.bins,
        radius: hp.radius,
        reverse: hp.allow_reverse,
        point_turn: hp.allow_point_turn,
        penalties: Penalties {
            non_straight: ns,
            change: ch,
            reverse: rv,
            point_turn: pt,
        },
        normal_weight: hp.normal_weight,
        ratio: hp.ratio,
        max_len: hp.max_len,
        ds_max,
        goal: Goal {
            x: hp.goal_xy[0],
            y: hp.goal_xy[1],
            targets,
            n_targets,
            pos_tol: hp.pos_tol,
            head_tol: hp.head_tol,
        },
    }
}

fn no_path(detail: String, expanded: u64) -> PlanError {
    PlanError::NoPath {
        detail,
        expanded,
        report: None,
    }
}

/// Where the path should have run, as the no-path messages quote it.
fn ends_text(hp: &HybridSetup) -> String {
    format!(
        "from start ({}, {}) m to within {} m of goal ({}, {}) m",
        hp.start[0], hp.start[1], hp.pos_tol, hp.goal_xy[0], hp.goal_xy[1]
    )
}

/// The limits as the no-path messages quote them.
fn limits_text(hp: &HybridSetup) -> String {
    let l = &hp.limits;
    format!(
        "max_slope_deg {}, max_pitch_deg {}, max_roll_deg {}{}{}{}",
        l.max_slope_deg,
        l.max_pitch_deg,
        l.max_roll_deg,
        l.max_step_m
            .map(|m| format!(", max_step_m {m}"))
            .unwrap_or_default(),
        hp.footprint
            .as_ref()
            .map(|f| format!(", footprint {} x {} m", f.size()[0], f.size()[1]))
            .unwrap_or_default(),
        if hp
            .overlay
            .as_ref()
            .is_some_and(|o| o.closed.iter().any(|&c| c != 0))
        {
            ", cells closed by keep-outs, clearance or layers"
        } else {
            ""
        }
    )
}
