//! Keep-out polygons, clearance, penalty zones and weighted layers (`cost-model.md`,
//! "Extensions") against an independent solver written here: its own
//! point-in-polygon (even-odd crossings, boundary included), brute-force clearance
//! and Bellman-Ford over the spec's moves; for paths, and for the cost-distance
//! raster at every cell.

mod oracle_support;
mod polygon_support;

use oracle_support::*;
use polygon_support::inside;
use proptest::prelude::*;
use rover_planner::plan::grid::reach::{Until, cost_to_come};
use rover_planner::plan::objective::CostParameters;
use rover_planner::plan::prepare::Prepared;
use rover_planner::plan::zones::UserLayers;
use rover_planner::plan::{
    self, Algorithm, Budget, Constraints, CostModel, CostSpec, LayerWeight, Location, PlanError,
    PlanRequest, PlannerSpec, Zone,
};
use rover_planner::terrain::{Grid, Terrain};
use serde_json::json;

const ORIGIN: [f64; 2] = [1.0, 2.0];

/// A model's move cost from d, dz and the two normals.
type BaseCost = dyn Fn(f64, f64, [f64; 3], [f64; 3]) -> f64;

/// A star-shaped (hence simple) polygon: vertices at sorted angles around a centre.
fn star() -> impl Strategy<Value = Vec<[f64; 2]>> {
    (
        (0.0f64..1.0, 0.0f64..1.0),
        prop::collection::vec((0.0f64..1.0, 0.3f64..1.0), 3..8),
        0.5f64..6.0,
    )
        .prop_map(|((u, v), mut spokes, radius)| {
            spokes.sort_by(|a, b| a.0.total_cmp(&b.0));
            let centre = [u, v];
            let mut ring: Vec<[f64; 2]> = spokes
                .iter()
                .enumerate()
                .map(|(i, &(jitter, r))| {
                    let a = std::f64::consts::TAU * (i as f64 + 0.8 * jitter) / spokes.len() as f64;
                    [
                        centre[0] + radius * r * a.cos(),
                        centre[1] + radius * r * a.sin(),
                    ]
                })
                .collect();
            ring.push(ring[0]);
            ring
        })
}

/// The ring scaled from unit coordinates onto the case's extent.
fn placed(ring: &[[f64; 2]], c: &Case) -> Vec<[f64; 2]> {
    let (w, h) = (c.s * c.cols as f64, c.s * c.rows as f64);
    ring.iter()
        .map(|p| {
            [
                ORIGIN[0] + p[0] * w + (p[0] - 0.5) * 0.0,
                ORIGIN[1] + p[1] * h,
            ]
        })
        .map(|p| [p[0], p[1]])
        .collect()
}

fn geometry(ring: &[[f64; 2]]) -> serde_json::Value {
    json!({"type": "Polygon", "coordinates": [ring]})
}

#[derive(Debug, Clone)]
struct Extras {
    keep_out: Option<Vec<[f64; 2]>>,
    zone: Option<(Vec<[f64; 2]>, f64)>,
    clearance: Option<f64>,
    slope_weight: Option<f64>,
    /// An uploaded layer: (seed of its values, weight, impassable_above).
    uploaded: Option<(u64, f64, Option<f64>)>,
}

/// The uploaded layer's value at cell `i`: in [0, 5), NaN at about one cell in 13.
fn uploaded_value(seed: u64, i: usize) -> f32 {
    let h =
        (seed ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    let h = h ^ (h >> 31);
    if h.is_multiple_of(13) {
        f32::NAN
    } else {
        (h % 1000) as f32 / 200.0
    }
}

fn extras() -> impl Strategy<Value = Extras> {
    (
        prop::option::of(star()),
        prop::option::of((star(), 1.0f64..5.0)),
        prop::option::of(0.2f64..3.0),
        prop::option::of(0.0f64..0.2),
        prop::option::of((any::<u64>(), 0.0f64..0.5, prop::option::of(2.0f64..6.0))),
    )
        .prop_map(
            |(keep_out, zone, clearance, slope_weight, uploaded)| Extras {
                keep_out,
                zone,
                clearance,
                slope_weight,
                uploaded,
            },
        )
}

/// The oracle's cost (or None), under `base` (a model's move cost from d, dz).
fn oracle(c: &Case, x: &Extras, base: &dyn Fn(f64, f64, [f64; 3], [f64; 3]) -> f64) -> Option<f64> {
    let goal = c.goal.0 * c.cols + c.goal.1;
    let (dist, ok) = oracle_all(c, x, base)?;
    (ok[goal] && dist[goal].is_finite()).then_some(dist[goal])
}

/// The oracle's cost of every cell from the start (`None` when the start is
/// closed), and which cells are open.
fn oracle_all(
    c: &Case,
    x: &Extras,
    base: &dyn Fn(f64, f64, [f64; 3], [f64; 3]) -> f64,
) -> Option<(Vec<f64>, Vec<bool>)> {
    let n = c.rows * c.cols;
    let centre = |i: usize| {
        [
            ORIGIN[0] + (i % c.cols) as f64 * c.s,
            ORIGIN[1] + (i / c.cols) as f64 * c.s,
        ]
    };
    let slope = |i: usize| normal(c, i / c.cols, i % c.cols).map(|n| n[2].acos().to_degrees());
    let layer_blocks = |i: usize| {
        x.uploaded.is_some_and(|(seed, _, above)| {
            let v = uploaded_value(seed, i);
            v.is_nan() || above.is_some_and(|a| f64::from(v) > a)
        })
    };
    let mut closed: Vec<bool> = (0..n)
        .map(|i| {
            layer_blocks(i)
                || x.keep_out
                    .as_ref()
                    .is_some_and(|r| inside(&placed(r, c), centre(i)))
        })
        .collect();
    if let Some(cl) = x.clearance {
        let blocked: Vec<bool> = (0..n)
            .map(|i| closed[i] || slope(i).is_none_or(|s| s > c.max_slope))
            .collect();
        let near: Vec<bool> = (0..n)
            .map(|i| {
                !blocked[i]
                    && (0..n).filter(|&j| blocked[j]).any(|j| {
                        let (a, b) = (centre(i), centre(j));
                        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt() < cl
                    })
            })
            .collect();
        for i in 0..n {
            closed[i] |= near[i];
        }
    }
    let start = c.start.0 * c.cols + c.start.1;
    let ok = |i: usize| !closed[i] && slope(i).is_some_and(|s| s <= c.max_slope);
    if !ok(start) {
        return None;
    }
    let edges: Vec<(usize, usize, f64)> = moves_with(c, &closed)
        .into_iter()
        .map(|(u, v, d, dz, na, nb)| {
            let mut w = base(d, dz, na, nb);
            if let Some((ring, f)) = &x.zone
                && inside(&placed(ring, c), centre(v))
                && w >= 0.0
            {
                w *= f;
            }
            if let Some(sw) = x.slope_weight {
                w += sw * slope(v).unwrap() * (d * d + dz * dz).sqrt();
            }
            if let Some((seed, lw, _)) = x.uploaded {
                w += lw * f64::from(uploaded_value(seed, v)) * (d * d + dz * dz).sqrt();
            }
            (u, v, w)
        })
        .collect();
    let dist = bellman_ford(n, &edges, start);
    Some((dist, (0..n).map(ok).collect()))
}

/// The library's cost from the start to the goal: `Err(false)` when the request
/// is refused, `Err(true)` when there is no path.
fn library(
    c: &Case,
    x: &Extras,
    algorithm: Algorithm,
    model: CostModel,
    params: &CostParameters,
) -> Result<f64, bool> {
    let (t, req, layers) = setup(c, x, algorithm, model, params);
    let prepared = match plan::prepare::prepare_with(&t, &req, &layers) {
        Ok(p) => p,
        Err(PlanError::Invalid(_)) => return Err(false),
        Err(e) => panic!("unexpected {e:?}"),
    };
    match plan::solve(&t, &prepared, 30, &Budget::default()) {
        Ok(o) => Ok(o.path.cost),
        Err(PlanError::NoPath { .. }) => Err(true),
        Err(e) => panic!("unexpected {e:?}"),
    }
}

/// The library's cost-distance raster from the start (`None` when refused).
fn library_reach(
    c: &Case,
    x: &Extras,
    model: CostModel,
    params: &CostParameters,
) -> Option<Vec<f64>> {
    let (t, mut req, layers) = setup(c, x, Algorithm::Dijkstra, model, params);
    req.goal = req.start.clone();
    let Ok(Prepared::Grid(g)) = plan::prepare::prepare_with(&t, &req, &layers) else {
        return None;
    };
    let until = Until::default();
    let r = cost_to_come(&t, &g, &[g.start], &until, &Budget::default()).unwrap();
    Some(r.cost)
}

/// The terrain, request and uploaded layers of a case.
fn setup(
    c: &Case,
    x: &Extras,
    algorithm: Algorithm,
    model: CostModel,
    params: &CostParameters,
) -> (Terrain, PlanRequest, UserLayers) {
    let grid = Grid::new(c.rows, c.cols, c.s, ORIGIN, c.z.clone()).unwrap();
    let t = Terrain::new(grid);
    let req = PlanRequest {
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
            keep_out: x.keep_out.iter().map(|r| geometry(&placed(r, c))).collect(),
            clearance_m: x.clearance,
            ..Constraints::default()
        },
        cost: CostSpec {
            model,
            normal_weight: c.k,
            zones: x
                .zone
                .iter()
                .map(|(r, f)| Zone {
                    geometry: geometry(&placed(r, c)),
                    factor: *f,
                })
                .collect(),
            layers: x
                .slope_weight
                .iter()
                .map(|&w| LayerWeight {
                    name: "slope".into(),
                    weight: w,
                    impassable_above: None,
                })
                .chain(x.uploaded.iter().map(|&(_, w, above)| LayerWeight {
                    name: "hazard".into(),
                    weight: w,
                    impassable_above: above,
                }))
                .collect(),
            ..CostSpec::default()
        },
        waypoints: 30,
        cost_parameters: params.clone(),
        ..PlanRequest::default()
    };
    let mut layers = UserLayers::default();
    if let Some((seed, _, _)) = x.uploaded {
        let values: Vec<f32> = (0..c.rows * c.cols)
            .map(|i| uploaded_value(seed, i))
            .collect();
        layers.0.insert("hazard".into(), values.into());
    }
    (t, req, layers)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn zones_clearance_and_layers_match_the_oracle(
        c in prop_oneof![case_in(2..10), rolling_case_in(3..14)],
        x in extras(),
        energy in any::<bool>(),
        rho in 0.0f64..1.0,
    ) {
        let mut params = CostParameters::default();
        params.energy.regen_efficiency = rho;
        let e = params.energy;
        let k = c.k;
        let energy_base = move |d: f64, dz: f64, _: [f64; 3], _: [f64; 3]| {
            let w = e.mass_kg * e.gravity_m_s2 * (e.rolling_resistance * d + dz);
            (if w >= 0.0 { w / e.drive_efficiency } else { e.regen_efficiency * w }) / 3600.0
        };
        let reference_base = move |d: f64, dz: f64, a: [f64; 3], b: [f64; 3]| {
            let dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
            (d * d + dz * dz).sqrt() * (1.0 + k * (1.0 - dot))
        };
        let (model, base): (CostModel, &BaseCost) = if energy {
            (CostModel::EnergyV1, &energy_base)
        } else {
            (CostModel::ReferenceV1, &reference_base)
        };
        let want = oracle(&c, &x, base);
        // The cost-distance raster, at every cell, under the same zones and layers.
        if let (Some((all, _)), Some(got)) = (oracle_all(&c, &x, base), library_reach(&c, &x, model, &params)) {
            for (v, (&w, &g)) in all.iter().zip(&got).enumerate() {
                prop_assert!(
                    (w.is_infinite() && g.is_infinite()) || (g - w).abs() <= 1e-9 * w.abs().max(1.0),
                    "reach {model:?} cell {v}: {g} vs oracle {w}"
                );
            }
        }
        for algorithm in [Algorithm::Astar, Algorithm::Dijkstra] {
            match (want, library(&c, &x, algorithm, model, &params)) {
                (Some(w), Ok(got)) => prop_assert!(
                    (got - w).abs() <= 1e-9 * w.abs().max(1e-9),
                    "{algorithm:?} {model:?}: {got} vs oracle {w}"
                ),
                (None, Err(_)) => {}
                (w, g) => prop_assert!(false, "{algorithm:?} {model:?}: oracle {w:?}, library {g:?}"),
            }
        }
    }
}
