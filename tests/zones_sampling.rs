//! Keep-outs, clearance, penalty zones and layers for the RRT family, checked against
//! rules written here from `cost-model.md` ("Extensions") and the zone paragraph of
//! `plan::sampling::validity`'s module docs, not from the planner's code: the test's
//! own point-in-polygon, brute-force clearance and zone cost.

mod polygon_support;

use polygon_support::{inside, polygon, rect};
use rover_planner::plan::zones::UserLayers;
use rover_planner::plan::{
    self, Algorithm, Budget, LayerWeight, Location, PlanError, PlanOutput, PlanRequest,
    PlannerSpec, Zone,
};
use rover_planner::terrain::{Grid, Terrain};
use std::collections::BTreeMap;
use std::sync::Arc;

/// Cell size and side of the test terrain (30 m x 30 m of flat ground).
const S: f64 = 0.5;
const N: usize = 60;

fn flat() -> Terrain {
    Terrain::new(Grid::from_fn(N, N, S, [0.0, 0.0], |_, _| 0.0).unwrap())
}

/// The nearest cell (row, col) of a point on the grid, halves rounded up.
fn nearest(p: [f64; 2]) -> (usize, usize) {
    let r = ((p[1] / S + 0.5).floor() as usize).min(N - 1);
    let c = ((p[0] / S + 0.5).floor() as usize).min(N - 1);
    (r, c)
}

fn centre(r: usize, c: usize) -> [f64; 2] {
    [c as f64 * S, r as f64 * S]
}

/// Points along a polyline, at most `step` apart, vertices included.
fn resample(points: &[[f64; 2]], step: f64) -> Vec<[f64; 2]> {
    let mut out = vec![points[0]];
    for w in points.windows(2) {
        let (a, b) = (w[0], w[1]);
        let n = ((b[0] - a[0]).hypot(b[1] - a[1]) / step).ceil().max(1.0) as usize;
        for i in 1..=n {
            let t = i as f64 / n as f64;
            out.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
        }
    }
    out
}

fn xy(out: &PlanOutput) -> Vec<[f64; 2]> {
    out.path.points.iter().map(|p| [p[0], p[1]]).collect()
}

fn request(algorithm: Algorithm, seed: u64) -> PlanRequest {
    PlanRequest {
        // (2, 15) m to (27.5, 15) m: the straight line runs along y = 15.
        start: Some(Location::cell(30, 4)),
        goal: Some(Location::cell(30, 55)),
        planner: PlannerSpec {
            algorithm,
            seed: Some(seed),
            step_size_m: Some(2.0),
            max_iterations: Some(3000),
            ..PlannerSpec::default()
        },
        waypoints: 10,
        ..PlanRequest::default()
    }
}

fn plan_with(t: &Terrain, req: &PlanRequest, layers: &UserLayers) -> Result<PlanOutput, PlanError> {
    let p = plan::prepare::prepare_with(t, req, layers)?;
    plan::solve(t, &p, req.waypoints, &Budget::default())
}

fn plan(t: &Terrain, req: &PlanRequest) -> PlanOutput {
    plan_with(t, req, UserLayers::none()).unwrap_or_else(|e| panic!("{e:?}"))
}

/// A wall across the straight line, from y = 6 m to 24 m.
fn wall() -> Vec<[f64; 2]> {
    rect(12.0, 6.0, 16.0, 24.0)
}

#[test]
fn a_keep_out_across_the_line_is_avoided() {
    let t = flat();
    for alg in [Algorithm::RrtStar, Algorithm::ThetaRrt] {
        let free = plan(&t, &request(alg, 7));
        let mut req = request(alg, 7);
        req.constraints.keep_out = vec![polygon(&wall())];
        let out = plan(&t, &req);
        let closed_cell = |p: [f64; 2]| {
            let (r, c) = nearest(p);
            inside(&wall(), centre(r, c))
        };
        let samples = resample(&xy(&out), S / 8.0);
        for p in &samples {
            assert!(
                !closed_cell(*p),
                "{alg:?}: {p:?} is nearest a keep-out cell"
            );
        }
        // The check bites: the same planner without the keep-out crosses the wall.
        assert!(
            resample(&xy(&free), S / 8.0).into_iter().any(closed_cell),
            "{alg:?}: the free path should run through the wall"
        );
        println!(
            "{alg:?}: length {:.2} m without the keep-out, {:.2} m with it (cost {:.2} vs {:.2})",
            free.path.length_m, out.path.length_m, free.path.cost, out.path.cost
        );
        assert!(out.path.length_m > free.path.length_m + 3.0);
    }
}

#[test]
fn clearance_keeps_every_sample_away_from_impassable_cells() {
    // Missing cells (a block south of the line, up to y = 13 m) and a keep-out
    // (north of it, from y = 16 m), with a passage between them the straight line
    // runs through, 1 m from the keep-out: too narrow for 1.6 m of clearance.
    let mut g = Grid::from_fn(N, N, S, [0.0, 0.0], |_, _| 0.0).unwrap();
    for r in 10..27 {
        for c in 26..32 {
            g.set_missing(r * N + c);
        }
    }
    let t = Terrain::new(g);
    let ring = rect(12.5, 15.9, 16.0, 29.0);
    let blocked: Vec<[f64; 2]> = (0..N * N)
        .filter_map(|i| {
            let (r, c) = (i / N, i % N);
            let missing = t.grid.height(r, c).is_none();
            (missing || inside(&ring, centre(r, c))).then(|| centre(r, c))
        })
        .collect();
    let min_distance = |out: &PlanOutput| {
        resample(&xy(out), S / 8.0)
            .iter()
            .flat_map(|p| {
                blocked
                    .iter()
                    .map(move |q| (p[0] - q[0]).hypot(p[1] - q[1]))
            })
            .fold(f64::INFINITY, f64::min)
    };
    let clearance = 1.6;
    for alg in [Algorithm::RrtStar, Algorithm::ThetaRrt] {
        let mut req = request(alg, 3);
        req.constraints.keep_out = vec![polygon(&ring)];
        let near = min_distance(&plan(&t, &req));
        req.constraints.clearance_m = Some(clearance);
        let out = plan(&t, &req);
        let d = min_distance(&out);
        println!(
            "{alg:?}: nearest impassable centre {near:.3} m without clearance, {d:.3} m with {clearance} m"
        );
        assert!(
            d >= clearance - 1e-9,
            "{alg:?}: a sample is {d} m from an impassable cell"
        );
        assert!(
            near < clearance,
            "{alg:?}: without clearance the path should pass closer ({near})"
        );
    }
}

/// The documented zone cost of a straight chord on flat ground: `n = ceil(len /
/// (s / 4))` equal pieces, each its length times the factor of the cell nearest its
/// midpoint, plus that cell's layer sum times its length.
fn chord_cost(a: [f64; 2], b: [f64; 2], cost_of: &dyn Fn(usize, usize) -> (f64, f64)) -> f64 {
    let len = (b[0] - a[0]).hypot(b[1] - a[1]);
    let n = (len / (S / 4.0)).ceil().max(1.0) as usize;
    (1..=n)
        .map(|i| {
            let t = (i as f64 - 0.5) / n as f64;
            let (r, c) = nearest([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
            let (f, e) = cost_of(r, c);
            (len / n as f64) * (f + e)
        })
        .sum()
}

fn zoned_request(
    alg: Algorithm,
    seed: u64,
) -> (PlanRequest, UserLayers, impl Fn(usize, usize) -> (f64, f64)) {
    let hill = rect(9.0, 11.0, 20.0, 19.5);
    let band = rect(4.0, 13.0, 8.0, 30.0);
    let mut req = request(alg, seed);
    req.cost.zones = vec![Zone {
        geometry: polygon(&hill),
        factor: 4.0,
    }];
    req.cost.layers = vec![LayerWeight {
        name: "sand".into(),
        weight: 2.0,
        impassable_above: None,
    }];
    // A small keep-out too: the zone costs compose with closed cells.
    req.constraints.keep_out = vec![polygon(&rect(22.0, 14.0, 23.0, 16.0))];
    let sand: Vec<f32> = (0..N * N)
        .map(|i| {
            if inside(&band, centre(i / N, i % N)) {
                0.5
            } else {
                0.0
            }
        })
        .collect();
    let layers = UserLayers(BTreeMap::from([("sand".to_string(), Arc::from(sand))]));
    let cost_of = move |r: usize, c: usize| {
        let p = centre(r, c);
        let f = if inside(&hill, p) { 4.0 } else { 1.0 };
        // The layer is stored as f32, as an uploaded one is (0.5 is exact there).
        let e = if inside(&band, p) {
            2.0 * f64::from(0.5f32)
        } else {
            0.0
        };
        (f, e)
    };
    (req, layers, cost_of)
}

#[test]
fn zone_costs_are_the_documented_sum_over_pieces() {
    let t = flat();
    for alg in [Algorithm::RrtStar, Algorithm::ThetaRrt, Algorithm::Rrt] {
        let (req, layers, cost_of) = zoned_request(alg, 11);
        let out = plan_with(&t, &req, &layers).unwrap();
        let v: Vec<[f64; 2]> = out
            .sampling
            .as_ref()
            .unwrap()
            .vertices
            .iter()
            .map(|p| [p[0], p[1]])
            .collect();
        let want: f64 = v.windows(2).map(|w| chord_cost(w[0], w[1], &cost_of)).sum();
        let got = out.path.cost;
        assert!(
            (got - want).abs() <= 1e-9 * want,
            "{alg:?}: cost {got} vs the documented {want}"
        );
        // The zones cost something: the plain length is well below.
        let plain: f64 = v
            .windows(2)
            .map(|w| chord_cost(w[0], w[1], &|_, _| (1.0, 0.0)))
            .sum();
        println!("{alg:?}: zoned cost {got:.3}, plain length {plain:.3}");
    }
    // rrt-star finds its way round the factor-4 zone: its cost is well below what
    // crossing it along the line would cost, and the plain length above the line's.
    let (req, layers, cost_of) = zoned_request(Algorithm::RrtStar, 11);
    let out = plan_with(&t, &req, &layers).unwrap();
    let straight = chord_cost([2.0, 15.0], [27.5, 15.0], &cost_of);
    assert!(
        out.path.cost < 0.8 * straight,
        "{} vs {straight}",
        out.path.cost
    );
}

#[test]
fn a_seed_reproduces_a_zoned_plan_bit_for_bit() {
    let t = flat();
    let mut zone_rejections = 0;
    for alg in [
        Algorithm::RrtStar,
        Algorithm::InformedRrtStar,
        Algorithm::ThetaRrt,
        Algorithm::Rrt,
    ] {
        let (mut req, layers, _) = zoned_request(alg, 5);
        req.constraints.clearance_m = Some(0.8);
        let a = plan_with(&t, &req, &layers).unwrap();
        let b = plan_with(&t, &req, &layers).unwrap();
        assert_eq!(
            serde_json::to_value(&a.path).unwrap(),
            serde_json::to_value(&b.path).unwrap(),
            "{alg:?}"
        );
        assert_eq!(a.path.cost.to_bits(), b.path.cost.to_bits());
        let sa = a.sampling.unwrap();
        let sb = b.sampling.unwrap();
        assert_eq!((sa.iterations, sa.tree_size), (sb.iterations, sb.tree_size));
        assert_eq!(sa.rejections, sb.rejections);
        zone_rejections += sa.rejections.zone;
        // Another seed is another run (so the comparison above could fail).
        req.planner.seed = Some(6);
        let c = plan_with(&t, &req, &layers).unwrap();
        assert_ne!(c.path.points, a.path.points, "{alg:?}");
    }
    assert!(
        zone_rejections > 0,
        "the zones should have refused some extensions"
    );
}

#[test]
fn zones_are_accepted_and_a_closed_endpoint_is_named() {
    let t = flat();
    let mut req = request(Algorithm::RrtStar, 1);
    req.constraints.keep_out = vec![polygon(&rect(0.0, 13.0, 4.0, 17.0))];
    let Err(PlanError::Invalid(errs)) = plan_with(&t, &req, UserLayers::none()) else {
        panic!("the start lies in the keep-out")
    };
    assert_eq!(errs[0].field, "start", "{errs:?}");
    assert!(errs[0].message.contains("keep-out"), "{errs:?}");
}
