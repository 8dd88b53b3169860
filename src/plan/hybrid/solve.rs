//! One Hybrid-A* plan: the SE(2) search, the replay of its motions into poses on
//! the ground, and the result.

use super::curve::{wrap_2pi, wrap_pi};
use super::ground::{Ground, tilt};
use super::primitives::{Kind, Motion};
use super::setup::{HybridSetup, MAX_POSE_SPACING_M};
use super::space::{Config, END_CURVE, END_TURN, Goal, HybridSpace, Node, Penalties, START};
use super::stats::{CacheUse, Direction, HybridStats, Pose};
use super::{ground, heuristic, primitives};
use crate::plan::error::PlanError;
use crate::plan::output::{Draft, Endpoint, Extras, PlanOutput};
use crate::plan::request::{Algorithm, GoalHeading};
use crate::plan::search::{self, Budget, Outcome, SearchSpace as _, Settings, StopReason};
use crate::terrain::Terrain;
use std::f64::consts::PI;
use std::time::Instant;

/// One sample of the rebuilt path, before the terrain is read at it.
struct Sample {
    pose: [f64; 3],
    kappa: f64,
    kind: Kind,
}

fn direction(kind: Kind) -> Direction {
    match kind {
        Kind::Forward => Direction::Forward,
        Kind::Reverse => Direction::Reverse,
        Kind::TurnInPlace => Direction::TurnInPlace,
    }
}

/// Plans a prepared SE(2) problem and builds the result body.
pub fn solve(
    terrain: &Terrain,
    hp: &HybridSetup,
    waypoints: usize,
    budget: &Budget,
) -> Result<PlanOutput, PlanError> {
    let t0 = Instant::now();
    let s = terrain.grid.cell_size();
    let ds_max = MAX_POSE_SPACING_M.min(s / 2.0);
    let spec = primitives::Spec {
        min_turning_radius_m: hp.radius,
        heading_bins: hp.bins,
        allow_reverse: hp.allow_reverse,
        allow_point_turn: hp.allow_point_turn,
    };
    let motions = primitives::table(&spec, s, ds_max);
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
    let goal = Goal {
        x: hp.goal_xy[0],
        y: hp.goal_xy[1],
        targets,
        n_targets,
        pos_tol: hp.pos_tol,
        head_tol: hp.head_tol,
    };
    // Cells whose centre is this close may hold the end of a path within tolerance.
    let region = hp.pos_tol + s * std::f64::consts::FRAC_1_SQRT_2;
    let start_cell = terrain
        .grid
        .nearest_cell(hp.start[0], hp.start[1])
        .map_or(0, |(r, c)| terrain.grid.index(r, c) as u32);
    let key = heuristic::Key::new(
        &terrain.id,
        hp.goal_xy,
        region,
        &hp.limits,
        hp.normal_weight,
        start_cell,
    );
    // The cached search brings the traversability mask it was built with.
    let cached = heuristic::take(&key);
    let mask = match &cached {
        Some(d) => d.mask.clone(),
        None => ground::mask(terrain, hp.limits.max_slope_deg),
    };
    let ground = Ground::with_mask(terrain, hp.limits, mask);
    let (dist, cache) = match cached {
        Some(d) => (d, CacheUse::Hit),
        None => {
            let d =
                heuristic::Dist2d::new(key, &ground, hp.goal_xy, region, hp.normal_weight, budget)
                    .map_err(|reason: StopReason| PlanError::Stopped {
                        reason,
                        expanded: 0,
                    })?;
            (d, CacheUse::Miss)
        }
    };
    let [ns, ch, rv, pt] = hp.penalties;
    let space = HybridSpace::new(
        ground,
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
            goal,
        },
        dist,
    );
    let start_cell = space.ground.cell_at(hp.start[0], hp.start[1]);
    let start_state = space.state(start_cell, hp.start[2]);
    let start_node = Node {
        pose: hp.start,
        motion: START,
        end: 0,
    };
    let no_path = |detail: String, expanded: u64| PlanError::NoPath {
        detail,
        expanded,
        report: None,
    };
    let limits_text = format!(
        "max_slope_deg {}, max_pitch_deg {}, max_roll_deg {}{}",
        hp.limits.max_slope_deg,
        hp.limits.max_pitch_deg,
        hp.limits.max_roll_deg,
        hp.limits
            .max_step_m
            .map(|m| format!(", max_step_m {m}"))
            .unwrap_or_default()
    );
    if !space.heuristic(start_state, &start_node).is_finite() {
        let settled = space.settled_cells();
        heuristic::put(space.into_dist());
        return Err(no_path(
            format!(
                "no path from start ({}, {}) m to within {} m of goal ({}, {}) m under {limits_text}: not even a grid path joins them (the {settled} cells connected to the goal region do not include the start's)",
                hp.start[0], hp.start[1], hp.pos_tol, hp.goal_xy[0], hp.goal_xy[1]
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
    let (path, search_cost) = match &report.outcome {
        Outcome::Found { path, cost } => (path.clone(), *cost),
        Outcome::Exhausted => {
            heuristic::put(space.into_dist());
            return Err(no_path(
                format!(
                    "no kinematically feasible path from start ({}, {}) m to within {} m of goal ({}, {}) m with min_turning_radius_m {}{}{} under {limits_text}: all {} reachable (cell, heading) states were searched",
                    hp.start[0],
                    hp.start[1],
                    hp.pos_tol,
                    hp.goal_xy[0],
                    hp.goal_xy[1],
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

    // Rebuild the path from the stored poses and motion ids, with the same sampler
    // the search checked.
    let nodes = &report.path_payloads();
    let mut samples = vec![Sample {
        pose: hp.start,
        kappa: 0.0,
        kind: Kind::Forward,
    }];
    let mut plain_cost = 0.0;
    let mut ends_with_curve = false;
    for (i, node) in nodes.iter().enumerate().skip(1) {
        let from = nodes[i - 1].pose;
        let Some(here) = space.ground.probe(from[0], from[1]) else {
            break;
        };
        let mut sink = |p: [f64; 3], m: &Motion| {
            samples.push(Sample {
                pose: p,
                kappa: m.kappa,
                kind: m.kind,
            })
        };
        // The search drove each of these from the same stored pose, so redoing it
        // succeeds by construction.
        let redone = if path[i] == space.terminal {
            match node.end {
                END_TURN => {
                    let m = Motion::turn(wrap_pi(node.pose[2] - from[2]));
                    space.drive(from, here, &m, &mut sink).is_some()
                }
                END_CURVE => {
                    ends_with_curve = true;
                    space
                        .curve(from, node.pose)
                        .and_then(|c| space.drive_curve(from, here, &c, 0, node.pose, &mut sink))
                        .map(|(_, plain)| plain_cost += plain)
                        .is_some()
                }
                _ => true,
            }
        } else {
            space
                .cfg
                .motions
                .get(node.motion as usize)
                .and_then(|m| space.drive(from, here, m, &mut sink))
                .map(|(_, c, _)| plain_cost += c)
                .is_some()
        };
        debug_assert!(redone, "step {i} of the path could not be driven again");
    }
    if samples.len() > 1 {
        samples[0].kind = samples[1].kind;
    }

    let mut poses = Vec::with_capacity(samples.len());
    let mut travelled = 0.0;
    let mut prev: Option<[f64; 3]> = None;
    for smp in &samples {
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
    let mut points: Vec<[f64; 3]> = Vec::with_capacity(poses.len());
    for p in &poses {
        if points.last().is_none_or(|q| q[0] != p.x || q[1] != p.y) {
            points.push([p.x, p.y, p.z]);
        }
    }
    let moving: Vec<Direction> = poses
        .iter()
        .map(|p| p.direction)
        .filter(|d| *d != Direction::TurnInPlace)
        .collect();
    let cusps = moving.windows(2).filter(|w| w[0] != w[1]).count();
    let point_turns = poses
        .windows(2)
        .filter(|w| {
            w[1].direction == Direction::TurnInPlace && w[0].direction != Direction::TurnInPlace
        })
        .count()
        + usize::from(
            poses
                .first()
                .is_some_and(|p| p.direction == Direction::TurnInPlace),
        );

    let stats = HybridStats {
        heading_bins: hp.bins,
        min_turning_radius_m: hp.radius,
        primitives: space.cfg.motions.len(),
        search_cost,
        analytic_attempts: space.attempts.get(),
        ends_with_curve,
        heuristic_cache: cache,
        heuristic_cells_settled: space.settled_cells(),
        states_reached: report.reached_count() as u64,
        cusps,
        point_turns,
    };
    let endpoint = |x: f64, y: f64| {
        let (row, col) = terrain.grid.cell_of(space.ground.cell_at(x, y) as usize);
        let z = space
            .ground
            .probe(x, y)
            .map_or_else(|| terrain.grid.height(row, col).unwrap_or(0.0), |p| p.z);
        Endpoint { row, col, x, y, z }
    };
    let start = endpoint(hp.start[0], hp.start[1]);
    let goal = endpoint(hp.goal_xy[0], hp.goal_xy[1]);
    heuristic::put(space.into_dist());
    let draft = Draft {
        points,
        cells: Vec::new(),
        cost: plain_cost,
        optimal: false,
        suboptimality_bound: None,
        start,
        goal,
        expanded: report.expanded,
        algorithm: Algorithm::HybridAstar,
        connectivity: 8,
        bidirectional: false,
        extras: Extras {
            poses: Some(poses),
            hybrid: Some(stats),
            ..Extras::default()
        },
    };
    Ok(draft.assemble(terrain, waypoints, t0))
}

/// Empties the cache of 2-D heuristics (for benchmarks of cold plans).
pub fn clear_heuristic_cache() {
    heuristic::clear();
}
