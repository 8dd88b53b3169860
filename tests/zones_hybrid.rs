//! Keep-outs, clearance, penalty zones, layers and the rover footprint for
//! `hybrid-astar`, checked against rules written here from `cost-model.md`
//! ("Extensions") and `docs/zones.md`, not from the planner's code: the test's own
//! point-in-polygon, brute-force clearance and footprint cover, and its own sum of
//! the documented zone cost over the returned poses.

mod polygon_support;

use polygon_support::{inside, polygon, rect};
use rover_planner::jobs::{DecodeError, JobRequest};
use rover_planner::plan::hybrid::{Direction, Pose};
use rover_planner::plan::zones::UserLayers;
use rover_planner::plan::{
    self, Algorithm, Budget, Footprint, LayerWeight, Location, PlanError, PlanOutput, PlanRequest,
    PlannerSpec, Zone,
};
use rover_planner::terrain::{Grid, Terrain};
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::f64::consts::{PI, TAU};
use std::sync::Arc;

/// A flat grid of `rows` x `cols` cells of `s` metres, origin at (0, 0).
struct Map {
    t: Terrain,
    rows: usize,
    cols: usize,
    s: f64,
}

impl Map {
    fn flat(rows: usize, cols: usize, s: f64) -> Self {
        let t = Terrain::new(Grid::from_fn(rows, cols, s, [0.0, 0.0], |_, _| 0.0).unwrap());
        Self { t, rows, cols, s }
    }

    fn centre(&self, i: usize) -> [f64; 2] {
        [
            (i % self.cols) as f64 * self.s,
            (i / self.cols) as f64 * self.s,
        ]
    }

    /// The nearest cell of a point on the grid, halves rounded up.
    fn nearest(&self, p: [f64; 2]) -> usize {
        let r = ((p[1] / self.s + 0.5).floor() as usize).min(self.rows - 1);
        let c = ((p[0] / self.s + 0.5).floor() as usize).min(self.cols - 1);
        r * self.cols + c
    }

    /// Cells whose centre lies inside or on the rectangle of a pose.
    fn covered(&self, p: &Pose, size: [f64; 2]) -> Vec<usize> {
        let (sn, cs) = p.heading_deg.to_radians().sin_cos();
        (0..self.rows * self.cols)
            .filter(|&i| {
                let [x, y] = self.centre(i);
                let (dx, dy) = (x - p.x, y - p.y);
                (dx * cs + dy * sn).abs() <= size[0] / 2.0
                    && (-dx * sn + dy * cs).abs() <= size[1] / 2.0
            })
            .collect()
    }
}

fn at(x: f64, y: f64) -> Option<Location> {
    Some(Location {
        x: Some(x),
        y: Some(y),
        ..Location::default()
    })
}

fn request(start: [f64; 3], goal: [f64; 2], footprint: Option<[f64; 2]>) -> PlanRequest {
    PlanRequest {
        start: at(start[0], start[1]),
        goal: at(goal[0], goal[1]),
        planner: PlannerSpec {
            algorithm: Algorithm::HybridAstar,
            start_heading_deg: Some(start[2]),
            footprint: footprint.map(|[length_m, width_m]| Footprint { length_m, width_m }),
            ..PlannerSpec::default()
        },
        waypoints: 10,
        ..PlanRequest::default()
    }
}

fn plan_with(m: &Map, req: &PlanRequest, layers: &UserLayers) -> Result<PlanOutput, PlanError> {
    let p = plan::prepare::prepare_with(&m.t, req, layers)?;
    plan::solve(&m.t, &p, req.waypoints, &Budget::default())
}

fn plan(m: &Map, req: &PlanRequest) -> PlanOutput {
    plan_with(m, req, UserLayers::none()).unwrap_or_else(|e| panic!("{e:?}"))
}

fn poses(out: &PlanOutput) -> &[Pose] {
    out.poses.as_deref().unwrap()
}

#[test]
fn a_keep_out_across_the_line_is_avoided() {
    let m = Map::flat(60, 60, 0.5);
    let wall = rect(12.0, 6.0, 16.0, 24.0);
    let closed = |i: usize| inside(&wall, m.centre(i));
    let (start, goal) = ([2.0, 15.0, 0.0], [27.5, 15.0]);
    let free = plan(&m, &request(start, goal, None));
    assert!(poses(&free).iter().any(|p| closed(m.nearest([p.x, p.y]))));
    for footprint in [None, Some([1.0, 0.6])] {
        let mut req = request(start, goal, footprint);
        req.constraints.keep_out = vec![polygon(&wall)];
        let out = plan(&m, &req);
        for p in poses(&out) {
            assert!(!closed(m.nearest([p.x, p.y])), "{footprint:?}: {p:?}");
            if let Some(size) = footprint {
                assert!(m.covered(p, size).into_iter().all(|i| !closed(i)), "{p:?}");
            }
        }
        println!(
            "hybrid-astar, footprint {footprint:?}: length {:.2} m without the keep-out, {:.2} m with it",
            free.path.length_m, out.path.length_m
        );
        assert!(out.path.length_m > free.path.length_m + 3.0);
    }
}

#[test]
fn clearance_keeps_every_pose_away_from_impassable_cells() {
    let (rows, cols, s) = (60, 60, 0.5);
    let mut g = Grid::from_fn(rows, cols, s, [0.0, 0.0], |_, _| 0.0).unwrap();
    for r in 10..27 {
        for c in 26..32 {
            g.set_missing(r * cols + c);
        }
    }
    let m = Map {
        t: Terrain::new(g),
        rows,
        cols,
        s,
    };
    let ring = rect(12.5, 15.9, 16.0, 29.0);
    let blocked: Vec<[f64; 2]> = (0..rows * cols)
        .filter(|&i| m.t.grid.heights()[i].is_nan() || inside(&ring, m.centre(i)))
        .map(|i| m.centre(i))
        .collect();
    let min_distance = |out: &PlanOutput| {
        poses(out)
            .iter()
            .flat_map(|p| blocked.iter().map(move |q| (p.x - q[0]).hypot(p.y - q[1])))
            .fold(f64::INFINITY, f64::min)
    };
    let mut req = request([2.0, 15.0, 0.0], [27.5, 15.0], None);
    req.constraints.keep_out = vec![polygon(&ring)];
    let near = min_distance(&plan(&m, &req));
    req.constraints.clearance_m = Some(1.6);
    let d = min_distance(&plan(&m, &req));
    println!(
        "hybrid-astar: nearest impassable centre {near:.3} m without clearance, {d:.3} m with 1.6 m"
    );
    assert!(d >= 1.6 - 1e-9, "a pose is {d} m from an impassable cell");
    assert!(near < 1.6, "{near}");
}

/// The documented cost of a hybrid path on flat ground: every driven sample's travel
/// since the previous one (an arc: heading change over curvature) times the factor
/// of its nearest cell, plus that cell's layer sum times the same travel.
fn documented_cost(m: &Map, out: &PlanOutput, cost_of: &dyn Fn([f64; 2]) -> (f64, f64)) -> f64 {
    let p = poses(out);
    p.windows(2)
        .filter(|w| w[1].direction != Direction::TurnInPlace)
        .map(|w| {
            let (a, b) = (&w[0], &w[1]);
            let travel = if b.curvature == 0.0 {
                (b.x - a.x).hypot(b.y - a.y)
            } else {
                let d = (b.heading_deg - a.heading_deg).to_radians();
                let d = (d + PI).rem_euclid(TAU) - PI;
                d.abs() / b.curvature.abs()
            };
            let (f, e) = cost_of(m.centre(m.nearest([b.x, b.y])));
            travel * (f + e)
        })
        .sum()
}

#[test]
fn penalty_zones_and_layers_cost_what_the_docs_say() {
    let m = Map::flat(60, 60, 0.5);
    let square = rect(12.0, 13.5, 15.0, 16.5);
    let band = rect(20.0, 0.0, 23.0, 30.0);
    let sand: Vec<f32> = (0..60 * 60)
        .map(|i| if inside(&band, m.centre(i)) { 0.4 } else { 0.0 })
        .collect();
    let layers = UserLayers(BTreeMap::from([("sand".to_string(), Arc::from(sand))]));
    let (start, goal) = ([2.0, 15.0, 0.0], [27.5, 15.0]);
    let free = plan(&m, &request(start, goal, None));
    for factor in [20.0, 1.01] {
        let mut req = request(start, goal, None);
        req.cost.zones = vec![Zone {
            geometry: polygon(&square),
            factor,
        }];
        req.cost.layers = vec![LayerWeight {
            name: "sand".into(),
            weight: 2.5,
            impassable_above: None,
        }];
        let out = plan_with(&m, &req, &layers).unwrap();
        let cost_of = |c: [f64; 2]| {
            let f = if inside(&square, c) { factor } else { 1.0 };
            // The layer is stored as f32, as an uploaded one is.
            let e = if inside(&band, c) {
                2.5 * f64::from(0.4f32)
            } else {
                0.0
            };
            (f, e)
        };
        let want = documented_cost(&m, &out, &cost_of);
        let got = out.path.cost;
        assert!(
            (got - want).abs() <= 1e-9 * want,
            "factor {factor}: {got} vs {want}"
        );
        // Not the plain length: the band alone adds 1 per metre over 3 m.
        assert!(
            got > out.path.length_m + 2.9,
            "{got} vs {}",
            out.path.length_m
        );
        let entered = poses(&out)
            .iter()
            .any(|p| inside(&square, m.centre(m.nearest([p.x, p.y]))));
        println!(
            "factor {factor}: length {:.2} m (free {:.2}), cost {got:.3}, enters the zone: {entered}",
            out.path.length_m, free.path.length_m
        );
        if factor > 2.0 {
            // A 3 m square at 20x: going round costs a metre or two, crossing ~57.
            assert!(!entered, "the path should go round the 20x zone");
            assert!(out.path.length_m > free.path.length_m);
        } else {
            assert!(entered, "at 1.01x crossing is cheaper than going round");
        }
    }
}

/// A wall across the map at y = 4.0-4.4 m with a gap whose open cell centres are
/// x = 2.8, 3.0 and 3.2 m (the wall's nearest centres 0.8 m apart).
fn corridor() -> (Map, Vec<Value>) {
    let m = Map::flat(40, 30, 0.2);
    let walls = vec![
        polygon(&rect(-1.0, 3.9, 2.7, 4.5)),
        polygon(&rect(3.3, 3.9, 7.0, 4.5)),
    ];
    (m, walls)
}

#[test]
fn a_corridor_narrower_than_the_rover_is_passable_for_a_point_only() {
    let (m, walls) = corridor();
    let (start, goal) = ([3.0, 1.0, 90.0], [3.0, 7.0]);
    let mut req = request(start, goal, None);
    req.constraints.keep_out = walls.clone();
    let point = plan(&m, &req);
    assert!(point.hybrid.as_ref().unwrap().footprint_m.is_none());
    // 0.9 m wide: wider than the 0.8 m between the wall's centres, so no pose in the
    // gap keeps them both off its rectangle. The heuristic's grid still lets it
    // through (the gap's middle cell is 0.4 m from the walls), so it is the SE(2)
    // search that finds no path.
    for size in [[1.2, 0.9], [2.43, 1.76]] {
        let mut req = request(start, goal, Some(size));
        req.constraints.keep_out = walls.clone();
        match plan_with(&m, &req, UserLayers::none()) {
            Err(PlanError::NoPath { detail, .. }) => {
                assert!(detail.contains("footprint"), "{detail}");
                println!("{size:?}: {detail}");
            }
            other => panic!("{size:?}: {other:?}"),
        }
    }
    println!("point: {:.2} m through the gap", point.path.length_m);
}

#[test]
fn every_pose_of_a_footprint_path_has_its_rectangle_on_open_cells() {
    // A block 0.4 m to the right of the straight line: a point drives past it, a
    // 0.9 m wide rover must swerve.
    let m = Map::flat(50, 40, 0.2);
    let block = rect(4.25, 4.0, 5.5, 5.0);
    let closed = |i: usize| inside(&block, m.centre(i));
    let (start, goal) = ([4.0, 1.0, 90.0], [4.0, 9.0]);
    let size = [1.2, 0.9];
    let run = |footprint| {
        let mut req = request(start, goal, footprint);
        req.constraints.keep_out = vec![polygon(&block)];
        plan(&m, &req)
    };
    let body = run(Some(size));
    assert_eq!(body.hybrid.as_ref().unwrap().footprint_m, Some(size));
    let bad = |out: &PlanOutput| {
        poses(out)
            .iter()
            .filter(|p| m.covered(p, size).into_iter().any(closed))
            .count()
    };
    assert_eq!(
        bad(&body),
        0,
        "poses whose rectangle covers a keep-out cell"
    );
    let point = run(None);
    assert!(
        bad(&point) > 0,
        "the point's path should pass too close for the body"
    );
    println!(
        "block beside the line: point {:.2} m, 1.2 x 0.9 m body {:.2} m ({} of the point's poses would hit it)",
        point.path.length_m,
        body.path.length_m,
        bad(&point)
    );

    // A start whose rectangle covers the block is refused by name.
    let mut req = request([4.0, 4.4, 90.0], goal, Some(size));
    req.constraints.keep_out = vec![polygon(&block)];
    let Err(PlanError::Invalid(errs)) = plan_with(&m, &req, UserLayers::none()) else {
        panic!("the start's footprint covers the block")
    };
    assert_eq!(errs[0].field, "start");
    assert!(errs[0].message.contains("footprint"), "{errs:?}");
}

fn decoded(planner: Value) -> Result<JobRequest, Vec<String>> {
    let body = json!({"terrain": {"generator": "thesis"}, "planner": planner});
    JobRequest::from_json(body.to_string().as_bytes()).map_err(|e| match e {
        DecodeError::Invalid(errs) => errs.into_iter().map(|e| e.field).collect(),
        other => panic!("{other:?}"),
    })
}

#[test]
fn a_job_checks_the_presets_footprint_unless_told_otherwise() {
    let req = decoded(json!({"algorithm": "hybrid-astar"})).unwrap();
    let f = req.plan_request().planner.footprint.unwrap();
    assert!(
        (f.length_m - 2.43).abs() < 1e-12 && (f.width_m - 1.76).abs() < 1e-12,
        "{f:?}"
    );
    let req =
        decoded(json!({"algorithm": "hybrid-astar", "footprint": {"length_m": 0, "width_m": 0}}))
            .unwrap();
    assert!(req.plan_request().planner.footprint.unwrap().is_point());
    let req = decoded(json!({"algorithm": "astar"})).unwrap();
    assert!(req.plan_request().planner.footprint.is_none());
    for (planner, field) in [
        (
            json!({"algorithm": "astar", "footprint": {"length_m": 1, "width_m": 1}}),
            "planner.footprint",
        ),
        (
            json!({"algorithm": "hybrid-astar", "footprint": {"length_m": -1, "width_m": 1}}),
            "planner.footprint.length_m",
        ),
        (
            json!({"algorithm": "hybrid-astar", "footprint": {"length_m": 1, "width_m": 0}}),
            "planner.footprint",
        ),
    ] {
        assert_eq!(
            decoded(planner.clone()).unwrap_err(),
            vec![field.to_string()],
            "{planner}"
        );
    }
}
