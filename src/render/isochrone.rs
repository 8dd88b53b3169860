//! Isochrones of a cost-to-come raster: for each threshold `T`, the region where
//! `cost <= T` as a GeoJSON MultiPolygon (holes kept), in the frame paths are
//! written in (`super::geo::frame`).
//!
//! Exact on the cell centres: the boundary is traced by marching squares (the
//! `contour` crate) over the 0/1 indicator of `cost <= T` at the centres, so a
//! centre is inside the polygons exactly when its cost is at most `T`. Each vertex
//! the tracer gives sits on an edge between two neighbouring centres, one reached
//! and one not; it is moved along that edge to where the cost, linearly
//! interpolated, equals `T`, but kept at least [`MARGIN`] of the way from either
//! centre, so the boundary never comes close to a centre. An unreachable
//! (non-finite) neighbour, or one off the grid, puts the vertex half way, as a
//! finite stand-in cost of `2T - c` would.
//!
//! Simplification is Ramer-Douglas-Peucker (`geo::Simplify`), the one simplifier
//! whose error is a distance. See [`MAX_TOLERANCE_CELLS`] for why it cannot move a
//! centre to the wrong side, and [`simplify`] for how rings it makes cross are
//! kept as traced.

use super::geo::{Frame, frame};
use crate::terrain::crs::Crs;
use geo::Simplify;
use geo::line_intersection::{LineIntersection, line_intersection};
use geo_types::{Coord, Line, LineString};
use geojson::{Feature, FeatureCollection, Geometry, Value};
use serde_json::json;

/// A cost-to-come raster with its geometry, which results keep after the
/// terrain is gone: `cost[row * cols + col]`, row 0 to the south, the centre of
/// (row, col) at `origin + (col, row) * cell_size` (as `Grid::xy`); a non-finite
/// cost (`f64::INFINITY`) is unreachable.
#[derive(Debug, Clone, Copy)]
pub struct CostField<'a> {
    pub rows: usize,
    pub cols: usize,
    pub cell_size: f64,
    pub origin: [f64; 2],
    pub cost: &'a [f64],
}

impl CostField<'_> {
    fn check(&self) -> Result<(), String> {
        if self.rows.checked_mul(self.cols) != Some(self.cost.len()) {
            return Err(format!(
                "the cost raster has {} values for {} x {} cells",
                self.cost.len(),
                self.rows,
                self.cols
            ));
        }
        if !(self.cell_size.is_finite() && self.cell_size > 0.0) {
            return Err(format!("cell size {} is not positive", self.cell_size));
        }
        if !self.origin.iter().all(|v| v.is_finite()) {
            return Err("the raster's origin is not finite".into());
        }
        Ok(())
    }

    /// The cost at lattice point (col, row); `None` off the grid.
    fn at(&self, col: i64, row: i64) -> Option<f64> {
        let (c, r) = (usize::try_from(col).ok()?, usize::try_from(row).ok()?);
        (c < self.cols && r < self.rows).then(|| self.cost[r * self.cols + c])
    }
}

/// The tolerance callers pass by default, in cells: it merges the staircase of
/// a boundary into straight runs while staying inside [`MAX_TOLERANCE_CELLS`].
pub const DEFAULT_TOLERANCE_CELLS: f64 = 0.25;

/// How far along a centre-to-centre edge, at least, the boundary stays from
/// either centre (fraction of the edge).
pub const MARGIN: f64 = 0.375;

/// The largest simplification tolerance applied, in cells (the applied value is
/// `min(tolerance_m, MAX_TOLERANCE_CELLS * cell_size)`, reported per feature).
///
/// Why it is safe: within one marching square (four centres at its corners) the
/// boundary is one or two segments between crossings on its edges, each at least
/// `MARGIN` from both ends of its edge. The segment closest to a corner is a cut
/// with both crossings at `MARGIN`, at `MARGIN / sqrt 2 = 0.2652` cells; a
/// straight cut is farther (at least `MARGIN / sqrt(1 + (1 - 2 MARGIN)^2)`), and
/// other centres are a cell away. Ramer-Douglas-Peucker keeps every dropped vertex
/// within the tolerance of the chord that replaces it, so moving each point of a
/// ring straight to its place on the simplified ring moves none farther than the
/// tolerance: a centre farther than that from every ring is never crossed, and
/// keeps its winding parity, hence its side. 0.26 < 0.2652 leaves room for
/// rounding.
pub const MAX_TOLERANCE_CELLS: f64 = 0.26;

/// A closed ring in grid units: the centre of (row, col) at (col, row).
type Ring = Vec<Coord>;

fn reached(cost: f64, t: f64) -> bool {
    cost.is_finite() && cost <= t
}

/// One Feature per threshold, ascending (duplicates once): a MultiPolygon
/// enclosing exactly the centres with `cost <= T` (empty when none are), with
/// `kind`, `threshold`, `cells` (how many centres) and `simplify_tolerance_m`
/// (the tolerance applied, see [`MAX_TOLERANCE_CELLS`]). Exteriors run
/// anticlockwise and holes clockwise (RFC 7946). Positions are 2-D: WGS 84
/// lon/lat for an Earth CRS unless `native`, the raster's own x/y otherwise; the
/// collection says which in `units`, and names the CRS in `crs` when native, as
/// `plan_feature_collection` does.
pub fn isochrones(
    field: &CostField,
    thresholds: &[f64],
    tolerance_m: f64,
    crs: Option<&Crs>,
    native: bool,
) -> Result<FeatureCollection, String> {
    field.check()?;
    if tolerance_m.is_nan() || tolerance_m < 0.0 {
        return Err(format!(
            "simplification tolerance {tolerance_m} is not at least 0"
        ));
    }
    if let Some(t) = thresholds.iter().find(|t| !t.is_finite()) {
        return Err(format!("threshold {t} is not finite"));
    }
    let mut ts = thresholds.to_vec();
    ts.sort_by(f64::total_cmp);
    ts.dedup();
    let f = frame(crs, native)?;
    let applied = tolerance_m.min(MAX_TOLERANCE_CELLS * field.cell_size);
    let mut features = Vec::with_capacity(ts.len());
    for &t in &ts {
        let cells = field.cost.iter().filter(|&&c| reached(c, t)).count();
        let mut polygons = Vec::new();
        for rings in region(field, t, applied / field.cell_size)? {
            let rings = rings
                .iter()
                .map(|r| r.iter().map(|p| position(&f, field, *p)).collect())
                .collect::<Result<Vec<_>, String>>()?;
            polygons.push(rings);
        }
        let props = json!({"kind": "isochrone", "threshold": t, "cells": cells,
            "simplify_tolerance_m": applied});
        features.push(Feature {
            bbox: None,
            geometry: Some(Geometry::new(Value::MultiPolygon(polygons))),
            id: None,
            properties: serde_json::from_value(props).ok(),
            foreign_members: None,
        });
    }
    let members = f.members(crs);
    Ok(FeatureCollection {
        bbox: None,
        features,
        foreign_members: Some(members),
    })
}

/// A grid-unit point in the output frame, 2-D.
fn position(f: &Frame, field: &CostField, p: Coord) -> Result<Vec<f64>, String> {
    let x = field.origin[0] + p.x * field.cell_size;
    let y = field.origin[1] + p.y * field.cell_size;
    let mut v = f.point([x, y, 0.0])?;
    v.truncate(2);
    Ok(v)
}

/// The polygons (exterior first, then holes) of `cost <= t`, in grid units,
/// simplified within `eps` cells.
fn region(field: &CostField, t: f64, eps: f64) -> Result<Vec<Vec<Ring>>, String> {
    let mask: Vec<f64> = field
        .cost
        .iter()
        .map(|&c| if reached(c, t) { 1.0 } else { 0.0 })
        .collect();
    if !mask.contains(&1.0) {
        return Ok(Vec::new());
    }
    let traced = contour::contour_rings(&mask, 0.5, field.cols, field.rows)
        .map_err(|e| format!("cannot trace the isochrone at {t}: {e}"))?;
    let rings: Vec<Ring> = traced
        .iter()
        .map(|r| {
            // The tracer runs exteriors clockwise; RFC 7946 wants them anticlockwise.
            r.iter().rev().map(|p| crossing(field, t, *p)).collect()
        })
        .collect();
    let polygons = assemble(&rings);
    let rings = simplify(&rings, eps);
    Ok(polygons
        .into_iter()
        .map(|p| p.into_iter().map(|i| rings[i].clone()).collect())
        .collect())
}

/// Where the boundary crosses the edge the tracer's vertex `p` is the midpoint
/// of, in grid units. The tracer puts the centre of (row, col) at (col + 0.5,
/// row + 0.5), so a vertex with a whole x lies between two centres of a row, one
/// with a whole y between two of a column.
fn crossing(field: &CostField, t: f64, p: Coord) -> Coord {
    let (a, b) = if p.x == p.x.floor() {
        let (c, r) = (p.x as i64, p.y.floor() as i64);
        ((c - 1, r), (c, r))
    } else {
        let (c, r) = (p.x.floor() as i64, p.y as i64);
        ((c, r - 1), (c, r))
    };
    let (ca, cb) = (field.at(a.0, a.1), field.at(b.0, b.1));
    let ((i, ci), (o, co)) = if ca.is_some_and(|c| reached(c, t)) {
        ((a, ca), (b, cb))
    } else {
        ((b, cb), (a, ca))
    };
    let f = match (ci, co) {
        (Some(ci), Some(co)) if co.is_finite() => {
            let f = (t - ci) / (co - ci);
            if f.is_nan() {
                0.5
            } else {
                f.clamp(MARGIN, 1.0 - MARGIN)
            }
        }
        _ => 0.5,
    };
    Coord {
        x: i.0 as f64 + f * (o.0 - i.0) as f64,
        y: i.1 as f64 + f * (o.1 - i.1) as f64,
    }
}

/// Twice the signed area: positive anticlockwise.
fn twice_area(r: &[Coord]) -> f64 {
    r.windows(2)
        .map(|w| w[0].x * w[1].y - w[1].x * w[0].y)
        .sum()
}

/// Even-odd test of `p` against a closed ring.
fn contains(r: &[Coord], p: Coord) -> bool {
    let mut odd = false;
    for w in r.windows(2) {
        let (a, b) = (w[0], w[1]);
        if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y) {
            odd = !odd;
        }
    }
    odd
}

/// Groups ring indices into polygons: each anticlockwise ring an exterior, each
/// hole given to the smallest exterior around it. (The traced rings are simple
/// and disjoint, so one vertex of a hole tells; the smallest is needed because an
/// island in a hole lies inside the outer exterior too, where `contour`'s own
/// assembly, the first exterior found, could put the island's holes.)
fn assemble(rings: &[Ring]) -> Vec<Vec<usize>> {
    let areas: Vec<f64> = rings.iter().map(|r| twice_area(r)).collect();
    let bbox = |r: &Ring| {
        r.iter()
            .fold([f64::MAX, f64::MAX, f64::MIN, f64::MIN], |b, p| {
                [b[0].min(p.x), b[1].min(p.y), b[2].max(p.x), b[3].max(p.y)]
            })
    };
    let outer: Vec<usize> = (0..rings.len()).filter(|&i| areas[i] > 0.0).collect();
    let boxes: Vec<[f64; 4]> = outer.iter().map(|&i| bbox(&rings[i])).collect();
    let mut polygons: Vec<Vec<usize>> = outer.iter().map(|&i| vec![i]).collect();
    for h in (0..rings.len()).filter(|&i| areas[i] <= 0.0) {
        let p = rings[h][0];
        let home = (0..outer.len())
            .filter(|&k| {
                let b = boxes[k];
                p.x >= b[0] && p.x <= b[2] && p.y >= b[1] && p.y <= b[3]
            })
            .filter(|&k| contains(&rings[outer[k]], p))
            .min_by(|&k, &l| areas[outer[k]].total_cmp(&areas[outer[l]]));
        if let Some(k) = home {
            polygons[k].push(h);
        }
    }
    polygons
}

/// The rings simplified within `eps` cells. Ramer-Douglas-Peucker keeps the
/// centres on their sides (see [`MAX_TOLERANCE_CELLS`]) but may make rings cross
/// each other or themselves, which would make the polygons invalid; so every ring
/// in a crossing goes back to its traced form (simple and disjoint from the
/// others), until none crosses.
fn simplify(rings: &[Ring], eps: f64) -> Vec<Ring> {
    if eps <= 0.0 {
        return rings.to_vec();
    }
    let mut out: Vec<Ring> = rings
        .iter()
        .map(|r| {
            let s = LineString::new(r.clone()).simplify(eps).0;
            if s.len() >= 4 { s } else { r.clone() }
        })
        .collect();
    loop {
        let mut changed = false;
        for i in crossing_rings(&out) {
            if out[i] != rings[i] {
                out[i] = rings[i].clone();
                changed = true;
            }
        }
        if !changed {
            return out;
        }
    }
}

/// The rings with a segment that crosses, touches or overlaps another segment
/// other than at the vertex two neighbours share. Segments are bucketed by the
/// unit squares they pass through, so only segments that share a square are
/// compared (a square holds a few), rather than all pairs.
fn crossing_rings(rings: &[Ring]) -> Vec<usize> {
    let mut keyed: Vec<(u64, u32, u32)> = Vec::new();
    for (ri, r) in rings.iter().enumerate() {
        for (si, w) in r.windows(2).enumerate() {
            squares(w[0], w[1], |key| keyed.push((key, ri as u32, si as u32)));
        }
    }
    keyed.sort_unstable();
    let mut bad = vec![false; rings.len()];
    let segment = |r: u32, s: u32| {
        let v = &rings[r as usize];
        Line::new(v[s as usize], v[s as usize + 1])
    };
    for group in keyed.chunk_by(|a, b| a.0 == b.0) {
        for (k, &(_, r1, s1)) in group.iter().enumerate() {
            for &(_, r2, s2) in &group[k + 1..] {
                let n = rings[r1 as usize].len() as u32 - 1;
                let neighbours = r1 == r2 && ((s1 + 1) % n == s2 || (s2 + 1) % n == s1);
                let hit = match line_intersection(segment(r1, s1), segment(r2, s2)) {
                    None => false,
                    Some(LineIntersection::Collinear { .. }) => true,
                    Some(LineIntersection::SinglePoint { .. }) => !neighbours,
                };
                if hit {
                    bad[r1 as usize] = true;
                    bad[r2 as usize] = true;
                }
            }
        }
    }
    (0..rings.len()).filter(|&i| bad[i]).collect()
}

/// Calls `f` with the key of every unit square (floor of the grid coordinates)
/// that the segment from `a` to `b` passes through, a hair generously.
fn squares(a: Coord, b: Coord, mut f: impl FnMut(u64)) {
    const E: f64 = 1e-9;
    // Grid coordinates are at least -1, so +2 keeps them non-negative.
    let key = |c: i64, r: i64| ((c + 2) as u64) << 32 | (r + 2) as u64;
    let (x0, x1) = (a.x.min(b.x), a.x.max(b.x));
    for c in (x0 - E).floor() as i64..=(x1 + E).floor() as i64 {
        let (ya, yb) = if b.x == a.x {
            (a.y, b.y)
        } else {
            let y = |x: f64| a.y + (x - a.x) * (b.y - a.y) / (b.x - a.x);
            (y((c as f64).max(x0)), y((c as f64 + 1.0).min(x1)))
        };
        for r in (ya.min(yb) - E).floor() as i64..=(ya.max(yb) + E).floor() as i64 {
            f(key(c, r));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn region_of(rows: usize, cols: usize, cost: &[f64], t: f64) -> Vec<Vec<Ring>> {
        let (cell_size, origin) = (1.0, [0.0, 0.0]);
        region(
            &CostField {
                rows,
                cols,
                cell_size,
                origin,
                cost,
            },
            t,
            0.0,
        )
        .unwrap()
    }

    fn ring(points: &[(f64, f64)]) -> Ring {
        points.iter().map(|&(x, y)| Coord { x, y }).collect()
    }

    #[test]
    fn crossings_interpolate_within_the_margin() {
        // Cells 0 and 10: the crossing is where the cost would be T, clamped.
        let polys = region_of(1, 2, &[0.0, 10.0], 4.0);
        assert_eq!(polys.len(), 1);
        let r = &polys[0][0];
        assert!(twice_area(r) > 0.0 && r.first() == r.last());
        assert!(r.contains(&Coord { x: 0.4, y: 0.0 }), "{r:?}");
        let r = &region_of(1, 2, &[0.0, 10.0], 0.0)[0][0];
        assert!(r.contains(&Coord { x: MARGIN, y: 0.0 }), "{r:?}");
        // Off the grid, the boundary is half a cell out.
        assert!(r.contains(&Coord { x: -0.5, y: 0.0 }), "{r:?}");
    }

    #[test]
    fn an_island_in_a_hole_keeps_its_own_hole() {
        // 9 x 9, reached but for a square ring of blocked cells 3 from the centre
        // and the centre itself: the outer polygon has one hole, and so has the
        // island inside it, whose hole lies inside the outer exterior too.
        let cost: Vec<f64> = (0..81)
            .map(
                |k: i32| match ((k / 9) - 4).abs().max(((k % 9) - 4).abs()) {
                    0 | 3 => f64::INFINITY,
                    _ => 1.0,
                },
            )
            .collect();
        let polys = region_of(9, 9, &cost, 1.0);
        assert_eq!(polys.iter().map(Vec::len).collect::<Vec<_>>(), [2, 2]);
        for p in &polys {
            assert!(twice_area(&p[0]) > 0.0 && twice_area(&p[1]) < 0.0);
            assert!(contains(&p[0], p[1][0]));
        }
    }

    #[test]
    fn rings_that_simplification_makes_cross_stay_as_traced() {
        // The dent in a's bottom edge goes within 0.5; b straddles the straight edge.
        let a = ring(&[
            (0., 0.),
            (5., -0.4),
            (10., 0.),
            (10., 10.),
            (0., 10.),
            (0., 0.),
        ]);
        let b = ring(&[(4., -0.1), (5., -0.1), (6., -0.1), (5., 0.3), (4., -0.1)]);
        assert_eq!(simplify(std::slice::from_ref(&a), 0.5)[0].len(), 5);
        assert!(crossing_rings(&[a.clone(), b.clone()]).is_empty());
        assert_eq!(simplify(&[a.clone(), b.clone()], 0.5), [a, b]);
        // A figure of eight, and a ring that folds back along itself.
        let eight = ring(&[(0., 0.), (1., 1.), (1., 0.), (0., 1.), (0., 0.)]);
        let fold = ring(&[(0., 0.), (2., 0.), (1., 0.), (1., 1.), (0., 0.)]);
        assert_eq!(crossing_rings(&[eight, fold]), [0, 1]);
    }

    #[test]
    fn bad_input_is_refused() {
        let cost = [0.0; 4];
        let (cell_size, origin) = (1.0, [0.0, 0.0]);
        let f = CostField {
            rows: 2,
            cols: 2,
            cell_size,
            origin,
            cost: &cost,
        };
        let go = |f: &CostField, t: f64, tol: f64| isochrones(f, &[t], tol, None, false);
        assert!(go(&CostField { cols: 3, ..f }, 1.0, 0.0).is_err());
        assert!(
            go(
                &CostField {
                    cell_size: 0.0,
                    ..f
                },
                1.0,
                0.0
            )
            .is_err()
        );
        assert!(go(&f, f64::NAN, 0.0).is_err());
        assert!(go(&f, 1.0, -1.0).is_err());
        let empty = CostField {
            rows: 0,
            cols: 0,
            cost: &[],
            ..f
        };
        assert_eq!(go(&empty, 1.0, 0.0).unwrap().features.len(), 1);
    }
}
