//! One sampling plan: the chosen loop on the field, then smoothing and the result.

use super::run::{Found, LoopResult, Run};
use super::setup::{SamplingParams, SamplingSetup};
use super::stats::{SamplingStats, SamplingStop};
use super::validity::{Field, Limits, Rejections};
use super::{rrt, rrt_star, smoothing, theta_rrt, tree};
use crate::plan::error::PlanError;
use crate::plan::output::{Draft, Extras, PlanOutput, endpoint_at};
use crate::plan::request::Algorithm;
use crate::plan::search::{Budget, StopReason};
use crate::terrain::Terrain;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::time::Instant;

/// Plans with a sampling algorithm and builds the same result body as the grid.
pub fn solve(
    terrain: &Terrain,
    setup: &SamplingSetup,
    waypoints: usize,
    budget: &Budget,
) -> Result<PlanOutput, PlanError> {
    let t0 = Instant::now();
    let params = &setup.params;
    let g = &terrain.grid;
    let start = g.xy(setup.start.0, setup.start.1);
    let goal = g.xy(setup.goal.0, setup.goal.1);
    let field = Field::with_overlay(
        terrain,
        Limits {
            max_slope_deg: setup.constraints.max_slope_deg,
            normal_weight: setup.normal_weight,
            height_step: Some((params.height_window, params.max_height_step)),
            max_step_m: setup.constraints.max_step_m,
        },
        setup.overlay.as_deref(),
    );
    let mut run = Run {
        field,
        params,
        start: [start.0, start.1],
        goal: [goal.0, goal.1],
        rng: ChaCha8Rng::seed_from_u64(params.seed),
        budget,
        t0,
        max_iterations: params
            .max_iterations
            .min(budget.max_expansions.unwrap_or(u64::MAX))
            .max(1),
    };
    let res = match params.algorithm {
        _ if run.start == run.goal => at_goal(&run),
        Algorithm::Rrt => rrt::run(&mut run),
        Algorithm::RrtStar => rrt_star::run(&mut run, false),
        Algorithm::InformedRrtStar => rrt_star::run(&mut run, true),
        Algorithm::ThetaRrt => theta_rrt::run(&mut run),
        _ => unreachable!("plan::solve routes only sampling algorithms here"),
    };
    budget.progress.set(res.iterations);
    let Some(found) = res.found else {
        return Err(failure(setup, params, &res));
    };
    if let Err(StopReason::Cancelled) = res.stop {
        return Err(PlanError::Stopped {
            reason: StopReason::Cancelled,
            expanded: res.iterations,
        });
    }
    let field = &run.field;
    let sm = smoothing::smooth(field, &found, params);
    let densified = densify(field, &sm.vertices);
    let z = |p: [f64; 2]| field.height(p).unwrap_or(f64::NAN);
    let stats = SamplingStats {
        seed: params.seed,
        step_size_m: Some(params.step),
        step_size_derived: Some(params.step_derived),
        height_step_window_m: Some(params.height_window),
        rewiring: matches!(
            params.algorithm,
            Algorithm::RrtStar | Algorithm::InformedRrtStar
        )
        .then_some(params.rewiring),
        extension: Some(params.extension),
        iterations: res.iterations,
        tree_size: res.tree_size,
        stop: res.stop.unwrap_or(SamplingStop::TimeLimit),
        first_solution_iteration: res.first_solution.map(|f| f.0),
        time_to_first_solution_ms: res.first_solution.map(|f| f.1),
        cost_history: res.history,
        rejections: res.rejections,
        raw_cost: sm.raw_cost,
        smoothing: sm.report,
        vertices: sm.vertices.iter().map(|&p| [p[0], p[1], z(p)]).collect(),
        guide: res
            .guide
            .map(|g| g.iter().map(|&p| [p[0], p[1], z(p)]).collect()),
        tree: res.tree,
    };
    let draft = Draft {
        points: densified,
        cells: None,
        cost: sm.cost,
        optimal: false,
        suboptimality_bound: None,
        start: endpoint_at(terrain, setup.start),
        goal: endpoint_at(terrain, setup.goal),
        expanded: res.iterations,
        algorithm: params.algorithm,
        connectivity: None,
        bidirectional: false,
        extras: Extras {
            sampling: Some(stats),
            ..Extras::default()
        },
    };
    Ok(draft.assemble(terrain, waypoints, t0))
}

/// Start and goal are one cell: the path is that point.
fn at_goal(run: &Run) -> LoopResult {
    LoopResult {
        found: Some(Found {
            vertices: vec![run.start],
            pieces: Vec::new(),
        }),
        iterations: 0,
        stop: Ok(SamplingStop::GoalReached),
        tree_size: 1,
        tree: run.params.return_tree.then(|| {
            tree::Tree::<2>::new(run.start, run.start)
                .export(|q| run.field.height(q).unwrap_or(f64::NAN))
        }),
        rejections: Rejections::default(),
        first_solution: Some((0, 0.0)),
        history: Vec::new(),
        guide: None,
    }
}

/// The path on the ground: every vertex, plus points at most half a cell apart.
fn densify(field: &Field, vertices: &[[f64; 2]]) -> Vec<[f64; 3]> {
    let step = field.cell_size() / 2.0;
    let z = |p: [f64; 2]| field.height(p).unwrap_or(f64::NAN);
    let mut out = vec![[vertices[0][0], vertices[0][1], z(vertices[0])]];
    for w in vertices.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        let n = (len / step).ceil().max(1.0) as usize;
        for i in 1..=n {
            let p = if i == n {
                b
            } else {
                let t = i as f64 / n as f64;
                [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
            };
            out.push([p[0], p[1], z(p)]);
        }
    }
    out
}

/// A failure that says which limit rejected most extensions.
fn failure(setup: &SamplingSetup, params: &SamplingParams, res: &LoopResult) -> PlanError {
    match res.stop {
        Err(reason) => PlanError::Stopped {
            reason,
            expanded: res.iterations,
        },
        Ok(_) => {
            let r = &res.rejections;
            let why = match r.dominant() {
                Some((limit, n)) => format!(
                    "; {limit} rejected most extensions ({n} of {} rejected: outside {}, missing {}, slope {}, height step {}, max step {}, turn {}, zones {})",
                    r.total(),
                    r.outside,
                    r.missing,
                    r.slope,
                    r.height_step,
                    r.max_step,
                    r.turn,
                    r.zone
                ),
                None => String::new(),
            };
            let guide = if params.algorithm == Algorithm::ThetaRrt && res.guide.is_none() {
                "; the any-angle Theta* guide found no grid path either".to_string()
            } else {
                String::new()
            };
            let detail = format!(
                "{} found no path from start ({},{}) to goal ({},{}) within {} iterations (seed {}, tree of {} nodes){why}{guide}",
                algorithm_name(params.algorithm),
                setup.start.0,
                setup.start.1,
                setup.goal.0,
                setup.goal.1,
                res.iterations,
                params.seed,
                res.tree_size,
            );
            // Without its grid guide Theta*-RRT knows there is no path (the grid
            // search is complete); otherwise the budget ran out.
            if guide.is_empty() {
                PlanError::BudgetExhausted {
                    detail,
                    iterations: res.iterations,
                }
            } else {
                PlanError::NoPath {
                    detail,
                    expanded: res.iterations,
                    report: None,
                }
            }
        }
    }
}

fn algorithm_name(a: Algorithm) -> &'static str {
    match a {
        Algorithm::Rrt => "rrt",
        Algorithm::RrtStar => "rrt-star",
        Algorithm::InformedRrtStar => "informed-rrt-star",
        Algorithm::ThetaRrt => "theta-rrt",
        _ => "planner",
    }
}
