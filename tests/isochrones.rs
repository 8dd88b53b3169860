//! Isochrone polygons (`render::isochrone`) against cost-distance maps made here
//! by an independent 8-connected Dijkstra over seeded random grids (blocked
//! cells, walled-in islands, several sources), read back through the even-odd
//! test of `polygon_support` and a pairwise segment check of our own.

mod polygon_support;

use polygon_support::inside;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rover_planner::render::isochrone::{
    CostField, DEFAULT_TOLERANCE_CELLS, MAX_TOLERANCE_CELLS, isochrones,
};
use rover_planner::terrain::crs::Crs;
use serde_json::Value;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

const ORIGIN: [f64; 2] = [1000.0, 500.0];
const CELL: f64 = 2.0;
/// Cell weights are drawn from [1, W_MAX).
const W_MAX: f64 = 4.0;
/// The dearest single move the Dijkstra below charges: a diagonal between two
/// cells of the largest weight, `sqrt 2 * CELL * W_MAX`.
const ONE_MOVE: f64 = std::f64::consts::SQRT_2 * CELL * W_MAX;

struct Map {
    rows: usize,
    cols: usize,
    cost: Vec<f64>,
}

/// A random map: weights, ~12 % blocked cells, a few hollow square walls (their
/// insides unreachable unless a source falls there), 1 to 4 sources; then the
/// cost-to-come of every cell: a move to one of the 8 neighbours costs its length
/// (CELL or CELL * sqrt 2) times the mean weight of its two cells.
fn random_map(seed: u64) -> Map {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (rows, cols) = (rng.gen_range(20..48), rng.gen_range(20..48));
    let weight: Vec<f64> = (0..rows * cols)
        .map(|_| rng.gen_range(1.0..W_MAX))
        .collect();
    let mut blocked: Vec<bool> = (0..rows * cols).map(|_| rng.gen_bool(0.12)).collect();
    for _ in 0..rng.gen_range(1..4) {
        let side = rng.gen_range(5..10);
        let (r0, c0) = (rng.gen_range(0..rows - side), rng.gen_range(0..cols - side));
        for r in r0..r0 + side {
            for c in c0..c0 + side {
                let wall = r == r0 || r == r0 + side - 1 || c == c0 || c == c0 + side - 1;
                blocked[r * cols + c] = wall;
            }
        }
    }
    let mut cost = vec![f64::INFINITY; rows * cols];
    let mut open = BinaryHeap::new();
    let mut sources = rng.gen_range(1..5);
    while sources > 0 {
        let i = rng.gen_range(0..rows * cols);
        if !blocked[i] {
            cost[i] = 0.0;
            open.push(Reverse((0f64.to_bits(), i)));
            sources -= 1;
        }
    }
    // Non-negative f64s order as their bit patterns do.
    while let Some(Reverse((bits, i))) = open.pop() {
        let c = f64::from_bits(bits);
        if c > cost[i] {
            continue;
        }
        let (r, col) = ((i / cols) as i64, (i % cols) as i64);
        for (dr, dc) in [
            (-1, -1),
            (-1, 0),
            (-1, 1),
            (0, -1),
            (0, 1),
            (1, -1),
            (1, 0),
            (1, 1),
        ] {
            let (nr, nc) = (r + dr, col + dc);
            if nr < 0 || nc < 0 || nr >= rows as i64 || nc >= cols as i64 {
                continue;
            }
            let j = nr as usize * cols + nc as usize;
            if blocked[j] {
                continue;
            }
            let len = if dr != 0 && dc != 0 {
                CELL * std::f64::consts::SQRT_2
            } else {
                CELL
            };
            let step = len * (weight[i] + weight[j]) / 2.0;
            assert!(step <= ONE_MOVE);
            if c + step < cost[j] {
                cost[j] = c + step;
                open.push(Reverse(((c + step).to_bits(), j)));
            }
        }
    }
    Map { rows, cols, cost }
}

fn field(m: &Map) -> CostField<'_> {
    CostField {
        rows: m.rows,
        cols: m.cols,
        cell_size: CELL,
        origin: ORIGIN,
        cost: &m.cost,
    }
}

type Polygon = Vec<Vec<[f64; 2]>>;

fn polygons(feature: &Value) -> Vec<Polygon> {
    assert_eq!(feature["geometry"]["type"], "MultiPolygon");
    serde_json::from_value(feature["geometry"]["coordinates"].clone()).unwrap()
}

/// Inside an odd number of rings, holes counted.
fn in_multipolygon(polys: &[Polygon], p: [f64; 2]) -> bool {
    polys.iter().flatten().filter(|r| inside(r, p)).count() % 2 == 1
}

fn twice_area(r: &[[f64; 2]]) -> f64 {
    r.windows(2)
        .map(|w| w[0][0] * w[1][1] - w[1][0] * w[0][1])
        .sum()
}

fn orient(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// Whether closed segments ab and cd share a point.
fn meet(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let on = |p: [f64; 2], q: [f64; 2], x: [f64; 2]| {
        orient(p, q, x) == 0.0
            && x[0] >= p[0].min(q[0])
            && x[0] <= p[0].max(q[0])
            && x[1] >= p[1].min(q[1])
            && x[1] <= p[1].max(q[1])
    };
    let (d1, d2) = (orient(a, b, c), orient(a, b, d));
    let (d3, d4) = (orient(c, d, a), orient(c, d, b));
    (d1 * d2 < 0.0 && d3 * d4 < 0.0) || on(a, b, c) || on(a, b, d) || on(c, d, a) || on(c, d, b)
}

/// No two segments of any rings meet, except neighbours in a ring at the vertex
/// they share (and there only: no fold back along each other).
fn assert_simple_and_disjoint(polys: &[Polygon]) {
    let rings: Vec<&Vec<[f64; 2]>> = polys.iter().flatten().collect();
    let mut segs = Vec::new();
    for (ri, r) in rings.iter().enumerate() {
        for si in 0..r.len() - 1 {
            segs.push((ri, si, r[si], r[si + 1]));
        }
    }
    segs.sort_by(|x, y| x.2[0].min(x.3[0]).total_cmp(&y.2[0].min(y.3[0])));
    for (k, &(r1, s1, a, b)) in segs.iter().enumerate() {
        let x_hi = a[0].max(b[0]);
        for &(r2, s2, c, d) in &segs[k + 1..] {
            if c[0].min(d[0]) > x_hi {
                break;
            }
            let n = rings[r1].len() - 1;
            let neighbours = r1 == r2 && ((s1 + 1) % n == s2 || (s2 + 1) % n == s1);
            if neighbours {
                let (shared, p, q) = if b == c { (b, a, d) } else { (a, b, c) };
                let back = orient(p, shared, q) == 0.0
                    && (p[0] - shared[0]) * (q[0] - shared[0])
                        + (p[1] - shared[1]) * (q[1] - shared[1])
                        > 0.0;
                assert!(!back, "ring {r1} folds back at {shared:?}");
            } else {
                assert!(
                    !meet(a, b, c, d),
                    "segments {a:?}-{b:?} and {c:?}-{d:?} meet"
                );
            }
        }
    }
}

/// The thresholds of a map: costs of cells at a few quantiles (so some cell
/// sits exactly on each), one between, and the largest; ascending.
fn thresholds(m: &Map) -> Vec<f64> {
    let mut finite: Vec<f64> = m.cost.iter().copied().filter(|c| c.is_finite()).collect();
    finite.sort_by(f64::total_cmp);
    let q = |f: f64| finite[((finite.len() - 1) as f64 * f) as usize];
    let mut ts = vec![
        q(0.1),
        q(0.35),
        q(0.6),
        0.5 * (q(0.6) + q(0.85)),
        q(0.85),
        q(1.0),
    ];
    ts.dedup();
    ts
}

/// Checks one collection against its map; returns (polygons with holes, vertices).
fn check(m: &Map, fc: &Value, ts: &[f64], tolerance: f64) -> (usize, usize) {
    let mut sorted = ts.to_vec();
    sorted.sort_by(f64::total_cmp);
    sorted.dedup();
    let features = fc["features"].as_array().unwrap();
    assert_eq!(features.len(), sorted.len());
    let (mut holed, mut vertices) = (0, 0);
    for (feature, &t) in features.iter().zip(&sorted) {
        let props = &feature["properties"];
        assert_eq!(props["kind"], "isochrone");
        assert_eq!(props["threshold"].as_f64(), Some(t));
        assert_eq!(props["simplify_tolerance_m"].as_f64(), Some(tolerance));
        let within = m.cost.iter().filter(|&&c| c <= t).count();
        assert_eq!(props["cells"].as_u64(), Some(within as u64));
        let polys = polygons(feature);
        for p in &polys {
            for (k, r) in p.iter().enumerate() {
                assert!(r.len() >= 4 && r.first() == r.last(), "ring not closed");
                // RFC 7946: exteriors anticlockwise, holes clockwise.
                assert_eq!(twice_area(r) > 0.0, k == 0, "ring {k} runs the wrong way");
            }
            holed += usize::from(p.len() > 1);
            vertices += p.iter().map(Vec::len).sum::<usize>();
        }
        assert_simple_and_disjoint(&polys);
        for row in 0..m.rows {
            for col in 0..m.cols {
                let c = m.cost[row * m.cols + col];
                let centre = [ORIGIN[0] + col as f64 * CELL, ORIGIN[1] + row as f64 * CELL];
                let is_in = in_multipolygon(&polys, centre);
                // (a) every cell within T is inside.
                assert!(c > t || is_in, "T={t}: ({row}, {col}) cost {c} is outside");
                // (b) a centre inside is within one move of T, and in fact within T.
                if is_in {
                    assert!(c <= t + ONE_MOVE, "T={t}: ({row}, {col}) cost {c}");
                    assert!(c <= t, "T={t}: ({row}, {col}) cost {c} is inside");
                }
            }
        }
    }
    (holed, vertices)
}

fn collection(m: &Map, ts: &[f64], tolerance: f64) -> Value {
    let fc = isochrones(&field(m), ts, tolerance, None, false).unwrap();
    serde_json::to_value(&fc).unwrap()
}

#[test]
fn isochrones_enclose_exactly_the_cells_within_each_threshold() {
    let (mut holed, mut islands) = (0, 0);
    for seed in 0..12 {
        let m = random_map(seed);
        let ts = thresholds(&m);
        let tol = DEFAULT_TOLERANCE_CELLS * CELL;
        let fc = collection(&m, &ts, tol);
        assert!(fc["units"].as_str().unwrap().contains("local"));
        holed += check(&m, &fc, &ts, tol).0;
        // A polygon inside another's hole: reached cells walled in with a source.
        for f in fc["features"].as_array().unwrap() {
            let polys = polygons(f);
            islands += polys
                .iter()
                .filter(|p| {
                    let v = p[0][0];
                    polys.iter().any(|q| q[1..].iter().any(|h| inside(h, v)))
                })
                .count();
        }
    }
    assert!(holed > 0, "no polygon with a hole in any map");
    eprintln!("{holed} polygons with holes, {islands} islands in holes");
}

#[test]
fn the_tolerance_is_capped_below_where_a_centre_could_change_sides() {
    let (mut exact, mut simplified) = (0, 0);
    for seed in 100..104 {
        let m = random_map(seed);
        let ts = thresholds(&m);
        exact += check(&m, &collection(&m, &ts, 0.0), &ts, 0.0).1;
        simplified += check(&m, &collection(&m, &ts, 0.25 * CELL), &ts, 0.25 * CELL).1;
        // Any larger request gets the cap, and the cells still come out exact.
        check(
            &m,
            &collection(&m, &ts, 100.0),
            &ts,
            MAX_TOLERANCE_CELLS * CELL,
        );
    }
    assert!(
        simplified < exact,
        "{simplified} vertices simplified, {exact} traced"
    );
}

#[test]
fn empty_and_full_regions_and_unsorted_thresholds() {
    let m = random_map(7);
    let fc = collection(&m, &[1e9, -1.0, 0.0], 0.5);
    let features = fc["features"].as_array().unwrap();
    assert_eq!(features.len(), 3);
    assert_eq!(features[0]["properties"]["threshold"], -1.0);
    assert!(polygons(&features[0]).is_empty());
    assert_eq!(features[0]["properties"]["cells"], 0);
    // T = 0: the sources alone; T = 1e9: every reachable cell.
    let reachable = m.cost.iter().filter(|c| c.is_finite()).count() as u64;
    assert_eq!(features[2]["properties"]["cells"].as_u64(), Some(reachable));
    check(&m, &fc, &[1e9, -1.0, 0.0], 0.5);
}

/// One reached cell at (row 3, col 4) of a 10 x 10 raster.
fn single() -> Vec<f64> {
    let mut cost = vec![f64::INFINITY; 100];
    cost[3 * 10 + 4] = 0.0;
    cost[3 * 10 + 5] = 7.0;
    cost
}

fn single_field(cost: &[f64], origin: [f64; 2]) -> CostField<'_> {
    CostField {
        rows: 10,
        cols: 10,
        cell_size: CELL,
        origin,
        cost,
    }
}

fn ring_of(fc: &geojson::FeatureCollection) -> Vec<[f64; 2]> {
    let v = serde_json::to_value(fc).unwrap();
    let polys = polygons(&v["features"][0]);
    assert_eq!((polys.len(), polys[0].len()), (1, 1));
    polys[0][0].clone()
}

#[test]
fn without_a_crs_positions_are_the_rasters_metres() {
    let cost = single();
    let fc = isochrones(&single_field(&cost, ORIGIN), &[0.0], 0.0, None, false).unwrap();
    let members = fc.foreign_members.as_ref().unwrap();
    assert!(
        members["units"]
            .as_str()
            .unwrap()
            .starts_with("local x/y metres")
    );
    assert!(!members.contains_key("crs"));
    let centre = [ORIGIN[0] + 4.0 * CELL, ORIGIN[1] + 3.0 * CELL];
    let ring = ring_of(&fc);
    assert!(inside(&ring, centre));
    for p in &ring {
        assert_eq!(p.len(), 2);
        let d = ((p[0] - centre[0]).powi(2) + (p[1] - centre[1]).powi(2)).sqrt();
        assert!(
            d > 0.3 * CELL && d <= 0.5 * CELL + 1e-9,
            "{p:?} is {d} m away"
        );
    }
}

#[test]
fn with_an_earth_crs_positions_are_lon_lat_or_native_on_request() {
    // UTM zone 33 N: x = 500 km is its central meridian, 15 degrees east.
    let crs = Crs::parse("EPSG:32633").unwrap();
    let origin = [500_000.0, 5_000_000.0];
    let cost = single();
    let f = single_field(&cost, origin);
    let fc = isochrones(&f, &[0.0], 0.0, Some(&crs), false).unwrap();
    assert!(
        fc.foreign_members.as_ref().unwrap()["units"]
            .as_str()
            .unwrap()
            .contains("WGS 84")
    );
    let ring = ring_of(&fc);
    let ll = crs.lonlat().unwrap();
    let (lon, lat) = ll
        .to_lonlat(origin[0] + 4.0 * CELL, origin[1] + 3.0 * CELL)
        .unwrap();
    assert!(
        (lon - 15.0).abs() < 0.001 && (lat - 45.15).abs() < 0.02,
        "{lon} {lat}"
    );
    assert!(inside(&ring, [lon, lat]));
    for p in &ring {
        assert!(
            (p[0] - lon).abs() < 2e-5 && (p[1] - lat).abs() < 2e-5,
            "{p:?}"
        );
    }
    // The random maps on the same CRS: every centre on its side in lon/lat too.
    let m = random_map(3);
    let ts = thresholds(&m);
    let g = CostField {
        origin,
        ..field(&m)
    };
    let v = serde_json::to_value(isochrones(&g, &ts, 0.5, Some(&crs), false).unwrap()).unwrap();
    for (feature, &t) in v["features"].as_array().unwrap().iter().zip(&ts) {
        let polys = polygons(feature);
        for (k, &c) in m.cost.iter().enumerate() {
            let (row, col) = ((k / m.cols) as f64, (k % m.cols) as f64);
            let (x, y) = (origin[0] + col * CELL, origin[1] + row * CELL);
            let (lon, lat) = ll.to_lonlat(x, y).unwrap();
            assert_eq!(
                in_multipolygon(&polys, [lon, lat]),
                c <= t,
                "T={t} cell {k}"
            );
        }
    }
    // Native: the CRS's own metres, and the CRS named.
    let native = isochrones(&f, &[0.0], 0.0, Some(&crs), true).unwrap();
    let members = native.foreign_members.as_ref().unwrap();
    assert_eq!(members["crs"]["properties"]["name"], crs.urn());
    let centre = [origin[0] + 4.0 * CELL, origin[1] + 3.0 * CELL];
    assert!(inside(&ring_of(&native), centre));
}
