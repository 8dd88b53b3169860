//! `energy-v1` and `time-v1` (`cost-model.md`) against an independent solver: a
//! Bellman-Ford written here from the spec alone, which needs no potential for
//! regeneration's negative moves. Then the acceptance case: over a hill the
//! energy-optimal path draws less energy than the distance-optimal one, by the
//! planner's model and by the rover simulation's own energy meter.

mod oracle_support;

use oracle_support::*;
use proptest::prelude::*;
use rover_planner::jobs::{JobRequest, ServiceConfig, run_once_with};
use rover_planner::plan::objective::{CostParameters, EnergyParams, TimeParams};
use rover_planner::plan::{
    self, Algorithm, Budget, Constraints, CostModel, CostSpec, Location, PlanError, PlanRequest,
    PlannerSpec,
};
use rover_planner::terrain::{Grid, Terrain};

/// `energy-v1`'s move energy, Wh, from the spec.
fn energy_wh(p: &EnergyParams, d: f64, dz: f64) -> f64 {
    let w = p.mass_kg * p.gravity_m_s2 * (p.rolling_resistance * d + dz);
    let e = if w >= 0.0 {
        w / p.drive_efficiency
    } else {
        p.regen_efficiency * w
    };
    e / 3600.0
}

/// `time-v1`'s move time, s, from the spec.
fn time_s(p: &TimeParams, lim: f64, d: f64, dz: f64) -> f64 {
    let theta = (dz.abs() / d).atan().to_degrees();
    let v = p.max_speed_m_s * (1.0 - theta / lim).max(p.min_speed_fraction);
    (d * d + dz * dz).sqrt() / v
}

/// The cheapest start-to-goal cost, or `None` (unreachable, or an endpoint blocked).
fn cheapest(c: &Case, cost: impl Fn(f64, f64) -> f64) -> Option<f64> {
    let ok = |(r, q): (usize, usize)| {
        normal(c, r, q).is_some_and(|n| n[2].acos().to_degrees() <= c.max_slope)
    };
    if !ok(c.start) || !ok(c.goal) {
        return None;
    }
    let edges: Vec<(usize, usize, f64)> = moves(c)
        .into_iter()
        .map(|(u, v, d, dz, _, _)| (u, v, cost(d, dz)))
        .collect();
    let dist = bellman_ford(c.rows * c.cols, &edges, c.start.0 * c.cols + c.start.1);
    let d = dist[c.goal.0 * c.cols + c.goal.1];
    d.is_finite().then_some(d)
}

fn request(
    c: &Case,
    algorithm: Algorithm,
    model: CostModel,
    params: &CostParameters,
) -> PlanRequest {
    PlanRequest {
        start: Some(Location::cell(c.start.0 as i64, c.start.1 as i64)),
        goal: Some(Location::cell(c.goal.0 as i64, c.goal.1 as i64)),
        planner: PlannerSpec {
            algorithm,
            connectivity: c.conn,
            ..PlannerSpec::default()
        },
        constraints: Constraints {
            max_slope_deg: c.max_slope,
            max_step_m: c.max_step,
            ..Constraints::default()
        },
        cost: CostSpec {
            model,
            ..CostSpec::default()
        },
        waypoints: 30,
        cost_parameters: params.clone(),
        ..PlanRequest::default()
    }
}

/// A found path: cost, cells, energy_wh, time_s, and whether it claims optimality.
type Found = (f64, Vec<[usize; 2]>, f64, f64, bool);

/// Ok(the path) or Err(true) = no path, Err(false) = an endpoint refused.
fn library(c: &Case, req: &PlanRequest) -> Result<Found, bool> {
    let grid = Grid::new(c.rows, c.cols, c.s, [1.0, 2.0], c.z.clone()).unwrap();
    let t = Terrain::new(grid);
    let prepared = match plan::prepare(&t, req) {
        Ok(p) => p,
        Err(PlanError::Invalid(_)) => return Err(false),
        Err(e) => panic!("unexpected {e:?}"),
    };
    match plan::solve(&t, &prepared, 30, &Budget::default()) {
        Ok(o) => Ok((
            o.path.cost,
            o.path.grid_cells().to_vec(),
            o.path.energy_wh,
            o.path.time_s,
            o.path.optimal,
        )),
        Err(PlanError::NoPath { .. }) => Err(true),
        Err(e) => panic!("unexpected {e:?}"),
    }
}

/// A path's total under a move cost, re-added along its cells.
fn along(c: &Case, cells: &[[usize; 2]], cost: impl Fn(f64, f64) -> f64) -> f64 {
    cells
        .windows(2)
        .map(|w| {
            let diag = w[0][0] != w[1][0] && w[0][1] != w[1][1];
            let d = if diag { c.s * 2f64.sqrt() } else { c.s };
            let z = |p: [usize; 2]| c.z[p[0] * c.cols + p[1]];
            cost(d, z(w[1]) - z(w[0]))
        })
        .sum()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-9)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    /// Both models, with and without regeneration, A* and Dijkstra: the optimum to
    /// 1e-9, the reported cost re-added along the cells, and `energy_wh` / `time_s`
    /// the path's totals under each model.
    #[test]
    fn energy_and_time_are_optimal(
        c in prop_oneof![case_in(2..11), rolling_case_in(2..16)],
        rho in prop_oneof![Just(0.0), 0.05f64..1.0],
        model in prop_oneof![Just(CostModel::EnergyV1), Just(CostModel::TimeV1)],
        mass in 5.0f64..2000.0,
        gravity in prop_oneof![Just(9.80665), Just(3.721), Just(1.62)],
    ) {
        let mut params = CostParameters::default();
        params.energy.regen_efficiency = rho;
        params.energy.mass_kg = mass;
        params.energy.gravity_m_s2 = gravity;
        let e = params.energy;
        let t = params.time;
        let lim = c.max_slope;
        let want = match model {
            CostModel::EnergyV1 => cheapest(&c, |d, dz| energy_wh(&e, d, dz)),
            _ => cheapest(&c, |d, dz| time_s(&t, lim, d, dz)),
        };
        for algorithm in [Algorithm::Astar, Algorithm::Dijkstra] {
            let mut req = request(&c, algorithm, model, &params);
            // The request's distance heuristic does not apply to these models, and
            // must not make an exact answer claim less.
            req.planner.heuristic = rover_planner::plan::HeuristicKind::Manhattan;
            let got = library(&c, &req);
            match (want, got) {
                (Some(w), Ok((cost, cells, wh, s, optimal))) => {
                    prop_assert!(optimal, "an exact search says optimal");
                    prop_assert!(close(cost, w), "{algorithm:?} {model:?}: {cost} vs oracle {w}");
                    let e_along = along(&c, &cells, |d, dz| energy_wh(&e, d, dz));
                    let t_along = along(&c, &cells, |d, dz| time_s(&t, lim, d, dz));
                    prop_assert!(close(wh, e_along), "energy_wh {wh} vs {e_along}");
                    prop_assert!(close(s, t_along), "time_s {s} vs {t_along}");
                    let objective = if model == CostModel::EnergyV1 { e_along } else { t_along };
                    prop_assert!(close(cost, objective), "cost {cost} vs re-added {objective}");
                }
                (None, Err(_)) => {}
                (w, g) => prop_assert!(false, "{algorithm:?} {model:?}: oracle {w:?}, library {g:?}"),
            }
        }
    }
}

/// A hill between start and goal: 61 x 41 cells of 1 m, a 6 m Gaussian bump of
/// 8 m radius in the middle.
fn hill_job(model: &str) -> JobRequest {
    let (rows, cols) = (41usize, 61usize);
    let heights: Vec<f64> = (0..rows * cols)
        .map(|i| {
            let (r, c) = ((i / cols) as f64 - 20.0, (i % cols) as f64 - 30.0);
            6.0 * (-(r * r + c * c) / (2.0 * 8.0 * 8.0)).exp()
        })
        .collect();
    let body = serde_json::json!({
        "terrain": {"rows": rows, "cols": cols, "cell_size": 1.0, "heights": heights},
        "start": {"row": 20, "col": 2}, "goal": {"row": 20, "col": 58},
        "cost": {"model": model, "normal_weight": 0.0},
        "simulate": true
    });
    JobRequest::from_json(body.to_string().as_bytes()).expect("a valid job")
}

#[test]
fn over_a_hill_the_energy_optimal_path_draws_less_energy() {
    let config = ServiceConfig::default();
    let run = |model: &str| {
        run_once_with(&hill_job(model), &config, &Budget::default())
            .unwrap()
            .into_path()
            .expect("a path job")
    };
    let (short, frugal) = (run("reference-v1"), run("energy-v1"));
    let planned = |r: &rover_planner::jobs::job::JobResult| r.plan.path.energy_wh;
    let metered = |r: &rover_planner::jobs::job::JobResult| {
        r.simulation.as_ref().expect("simulated").metrics.energy_wh
    };
    eprintln!(
        "distance-optimal: {:.3} m, {:.3} Wh planned, {:.3} Wh simulated; energy-optimal: {:.3} m, {:.3} Wh planned, {:.3} Wh simulated",
        short.plan.path.length_m,
        planned(&short),
        metered(&short),
        frugal.plan.path.length_m,
        planned(&frugal),
        metered(&frugal)
    );
    assert!(
        frugal.plan.path.length_m > short.plan.path.length_m,
        "the paths differ"
    );
    assert!(planned(&frugal) < planned(&short));
    assert!(metered(&frugal) < metered(&short));
    // The objective is the energy: the cost is `energy_wh`, and the parameters echo.
    assert!((frugal.plan.path.cost - planned(&frugal)).abs() < 1e-9);
    assert_eq!(frugal.plan.cost_parameters.rover, "thesis-six-wheel");
}

#[test]
fn models_refuse_planners_that_do_not_minimise_them() {
    for (body, field) in [
        (
            r#"{"terrain":{"generator":"plane"},"cost":{"model":"energy-v1"},"planner":{"algorithm":"rrt"}}"#,
            "cost.model",
        ),
        (
            r#"{"terrain":{"generator":"plane"},"cost":{"model":"time-v1"},"planner":{"smoothing":"any-angle"}}"#,
            "planner.smoothing",
        ),
        (
            r#"{"terrain":{"generator":"plane"},"cost":{"rover":"curiosity"}}"#,
            "cost.rover",
        ),
        (
            r#"{"terrain":{"generator":"plane"},"cost":{"energy":{"drive_efficiency":0}}}"#,
            "cost.energy.drive_efficiency",
        ),
    ] {
        let Err(rover_planner::jobs::request::DecodeError::Invalid(errs)) =
            JobRequest::from_json(body.as_bytes())
        else {
            panic!("{body} was accepted");
        };
        assert_eq!(errs[0].field, field, "{body}: {errs:?}");
    }
}
