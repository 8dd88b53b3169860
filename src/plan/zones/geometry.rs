//! Zone geometry as requests give it: GeoJSON Polygon or MultiPolygon, checked so
//! that a bad ring is a 422 naming the ring and vertex, never a silent wrong area.

use crate::field::FieldError;
use serde_json::Value;

/// Most vertices of all the zones of one request: the self-intersection check is
/// quadratic per ring, so this bounds its work (one ring of 5,000 vertices: 1.25e7
/// edge pairs).
pub const MAX_VERTICES: usize = 5_000;

/// One polygon: its rings (outer first, then holes), each closed (first = last).
pub type Polygon = Vec<Vec<[f64; 2]>>;

/// The polygons of a Polygon or MultiPolygon geometry, checked: at least four
/// positions a ring, closed, finite, within `reach` of `centre` (the terrain's),
/// no ring crossing itself. `to_frame` maps each position into the terrain's frame (lon/lat to x/y).
pub fn polygons(
    field: &str,
    geometry: &Value,
    to_frame: &dyn Fn(f64, f64) -> Result<[f64; 2], String>,
    centre: [f64; 2],
    reach: f64,
    budget: &mut usize,
) -> Result<Vec<Polygon>, FieldError> {
    let err = |m: String| FieldError::new(field, m);
    let kind = geometry.get("type").and_then(Value::as_str);
    let coords = geometry
        .get("coordinates")
        .ok_or_else(|| err("a GeoJSON geometry needs `type` and `coordinates`".into()))?;
    let polys: Vec<&Value> = match kind {
        Some("Polygon") => vec![coords],
        Some("MultiPolygon") => coords
            .as_array()
            .ok_or_else(|| err("MultiPolygon coordinates must be a list of polygons".into()))?
            .iter()
            .collect(),
        other => {
            return Err(err(format!(
                "must be a GeoJSON Polygon or MultiPolygon (got type {other:?})"
            )));
        }
    };
    let mut out = Vec::with_capacity(polys.len());
    for (p, poly) in polys.iter().enumerate() {
        let at = |ring: usize| {
            if kind == Some("MultiPolygon") {
                format!("polygon {p}, ring {ring}")
            } else {
                format!("ring {ring}")
            }
        };
        let rings = poly
            .as_array()
            .filter(|r| !r.is_empty())
            .ok_or_else(|| err(format!("{}: a polygon is a non-empty list of rings", at(0))))?;
        let mut polygon = Vec::with_capacity(rings.len());
        for (k, ring) in rings.iter().enumerate() {
            let pts = ring
                .as_array()
                .ok_or_else(|| err(format!("{}: a ring is a list of positions", at(k))))?;
            if pts.len() < 4 {
                return Err(err(format!(
                    "{}: has {} positions; a ring needs at least 4 (3 corners and the first again)",
                    at(k),
                    pts.len()
                )));
            }
            *budget = budget.checked_sub(pts.len()).ok_or_else(|| {
                err(format!(
                    "the zones have more than {MAX_VERTICES} vertices in all"
                ))
            })?;
            let mut xy = Vec::with_capacity(pts.len());
            for (v, pos) in pts.iter().enumerate() {
                let nums: Option<Vec<f64>> = pos
                    .as_array()
                    .map(|a| a.iter().map(Value::as_f64).collect::<Option<Vec<f64>>>())
                    .unwrap_or(None);
                let Some(n) = nums.filter(|n| n.len() >= 2 && n.iter().all(|x| x.is_finite()))
                else {
                    return Err(err(format!(
                        "{}, vertex {v}: a position is [x, y] of finite numbers (got {pos})",
                        at(k)
                    )));
                };
                let q =
                    to_frame(n[0], n[1]).map_err(|m| err(format!("{}, vertex {v}: {m}", at(k))))?;
                if (q[0] - centre[0]).abs() > reach || (q[1] - centre[1]).abs() > reach {
                    return Err(err(format!(
                        "{}, vertex {v}: ({}, {}) is far off the terrain (more than {reach} m from its centre): are the coordinates in the terrain's frame, or is `frame: lonlat` missing?",
                        at(k),
                        q[0],
                        q[1]
                    )));
                }
                xy.push(q);
            }
            if pts.first() != pts.last() {
                return Err(err(format!(
                    "{}: is not closed (its last position must repeat the first)",
                    at(k)
                )));
            }
            if let Some((a, b)) = crossing(&xy) {
                return Err(err(format!(
                    "{}: crosses itself (edges from vertex {a} and vertex {b})",
                    at(k)
                )));
            }
            polygon.push(xy);
        }
        out.push(polygon);
    }
    Ok(out)
}

/// Orientation of the turn a -> b -> c: > 0 left, < 0 right, 0 straight.
fn orient(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

fn on_segment(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> bool {
    p[0] >= a[0].min(b[0])
        && p[0] <= a[0].max(b[0])
        && p[1] >= a[1].min(b[1])
        && p[1] <= a[1].max(b[1])
}

/// Whether segments ab and cd share a point.
fn touch(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let (o1, o2, o3, o4) = (
        orient(a, b, c),
        orient(a, b, d),
        orient(c, d, a),
        orient(c, d, b),
    );
    if o1 * o2 < 0.0 && o3 * o4 < 0.0 {
        return true;
    }
    (o1 == 0.0 && on_segment(a, b, c))
        || (o2 == 0.0 && on_segment(a, b, d))
        || (o3 == 0.0 && on_segment(c, d, a))
        || (o4 == 0.0 && on_segment(c, d, b))
}

/// The first pair of non-adjacent edges of a closed ring that share a point.
fn crossing(ring: &[[f64; 2]]) -> Option<(usize, usize)> {
    let n = ring.len() - 1; // edges i -> i+1, the last closing on the first
    for i in 0..n {
        for j in i + 1..n {
            let adjacent = j == i + 1 || (i == 0 && j == n - 1);
            if adjacent {
                continue;
            }
            if touch(ring[i], ring[i + 1], ring[j], ring[j + 1]) {
                return Some((i, j));
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn check(g: Value) -> Result<Vec<Polygon>, FieldError> {
        let mut budget = MAX_VERTICES;
        polygons(
            "constraints.keep_out[0]",
            &g,
            &|x, y| Ok([x, y]),
            [0.0, 0.0],
            1e7,
            &mut budget,
        )
    }

    #[test]
    fn bad_rings_name_the_ring_and_vertex() {
        let square = json!({"type": "Polygon", "coordinates": [[[0,0],[4,0],[4,4],[0,4],[0,0]]]});
        assert_eq!(check(square).unwrap()[0][0].len(), 5);
        let open = json!({"type": "Polygon", "coordinates": [[[0,0],[4,0],[4,4],[0,4]]]});
        assert!(check(open).unwrap_err().message.contains("not closed"));
        let short = json!({"type": "Polygon", "coordinates": [[[0,0],[4,0],[0,0]]]});
        assert!(check(short).unwrap_err().message.contains("at least 4"));
        let bow = json!({"type": "Polygon", "coordinates": [[[0,0],[4,4],[4,0],[0,4],[0,0]]]});
        assert!(check(bow).unwrap_err().message.contains("crosses itself"));
        let far = json!({"type": "MultiPolygon", "coordinates": [[[[0,0],[4,0],[4,4],[0,0]]], [[[0,0],[1,0],[1e9,1],[0,0]]]]});
        let e = check(far).unwrap_err();
        assert!(
            e.message.contains("polygon 1, ring 0, vertex 2") && e.message.contains("far off"),
            "{e}"
        );
        let nan = json!({"type": "Polygon", "coordinates": [[[0,0],[4,"x"],[4,4],[0,0]]]});
        assert!(check(nan).unwrap_err().message.contains("vertex 1"));
        let point = json!({"type": "Point", "coordinates": [0, 0]});
        assert!(
            check(point)
                .unwrap_err()
                .message
                .contains("Polygon or MultiPolygon")
        );
    }
}
