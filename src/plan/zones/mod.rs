//! What operators impose on a job beyond the vehicle's limits (`cost-model.md`,
//! "Extensions"): keep-out polygons, clearance from impassable cells, penalty zones
//! and weighted layers, turned once per job into per-cell arrays the grid search
//! reads ([`Overlay`]). A job that uses none of them gets no overlay and runs the
//! plain search.

pub mod clearance;
pub mod geometry;
pub mod raster;

use crate::field::FieldError;
use crate::plan::cost::{CellVerdict, cell_verdict};
use crate::plan::request::{CostSpec, Frame, PlanRequest};
use crate::terrain::Terrain;
use geometry::{MAX_VERTICES, Polygon};
use std::collections::BTreeMap;
use std::sync::Arc;

/// Why the overlay closes a cell (`Overlay::closed`).
pub const OPEN: u8 = 0;
pub const KEEP_OUT: u8 = 1;
pub const CLEARANCE: u8 = 2;
pub const LAYER: u8 = 3;

/// A job's zones and layers as per-cell arrays.
#[derive(Debug, Clone, PartialEq)]
pub struct Overlay {
    /// Per cell: [`OPEN`], or why the overlay closes it.
    pub closed: Vec<u8>,
    /// Per cell, the largest penalty factor of the zones containing its centre
    /// (absent without zones).
    pub factor: Option<Vec<f64>>,
    /// Per cell, `sum_i w_i L_i` of the weighted layers (absent without layers).
    pub extra: Option<Vec<f64>>,
}

impl Overlay {
    #[inline(always)]
    pub fn is_closed(&self, j: usize) -> bool {
        self.closed[j] != OPEN
    }

    #[inline(always)]
    pub fn factor(&self, j: usize) -> f64 {
        self.factor.as_ref().map_or(1.0, |f| f[j])
    }

    #[inline(always)]
    pub fn extra(&self, j: usize) -> f64 {
        self.extra.as_ref().map_or(0.0, |e| e[j])
    }

    /// Why a cell is closed, for error messages.
    pub fn describe(&self, j: usize) -> Option<&'static str> {
        match self.closed[j] {
            KEEP_OUT => Some("lies in a keep-out zone (constraints.keep_out)"),
            CLEARANCE => Some("is nearer than constraints.clearance_m to an impassable cell"),
            LAYER => Some("is impassable on a weighted layer (NaN or above its impassable_above)"),
            _ => None,
        }
    }
}

/// Whether a request uses any zone, clearance or layer.
pub fn wanted(req: &PlanRequest) -> bool {
    !req.constraints.keep_out.is_empty()
        || req.constraints.clearance_m.is_some()
        || !req.cost.zones.is_empty()
        || !req.cost.layers.is_empty()
}

/// The built-in layers a job may weight.
pub const BUILT_IN_LAYERS: [&str; 3] = ["slope", "step", "roughness"];

/// Layers an operator uploaded for a terrain (`PUT /v1/terrains/{id}/layers/{name}`),
/// by name, one value per cell (row 0 = south, NaN = blocked), resolved by the
/// caller: the core never looks them up itself.
#[derive(Debug, Clone, Default)]
pub struct UserLayers(pub BTreeMap<String, Arc<[f32]>>);

impl UserLayers {
    /// No uploaded layers: only the built-in ones can be named.
    pub fn none() -> &'static UserLayers {
        static NONE: UserLayers = UserLayers(BTreeMap::new());
        &NONE
    }

    pub fn get(&self, name: &str) -> Option<&Arc<[f32]>> {
        self.0.get(name)
    }
}

/// The value of layer `name` at cell `i`: an uploaded one, or a built-in one.
pub fn layer_value(terrain: &Terrain, user: &UserLayers, name: &str, i: usize) -> f64 {
    let grid = &terrain.grid;
    match (name, user.get(name)) {
        (_, Some(v)) => f64::from(v[i]),
        ("slope", _) => terrain.layers.slope_deg(i),
        ("step", _) => f64::from(terrain.layers.step_m(grid)[i]),
        _ => f64::from(terrain.layers.roughness_m(grid)[i]),
    }
}

/// The layer names a request uses that are not built in (the caller resolves them).
pub fn user_layer_names(cost: &CostSpec) -> impl Iterator<Item = &str> {
    cost.layers
        .iter()
        .map(|l| l.name.as_str())
        .filter(|n| !BUILT_IN_LAYERS.contains(n))
}

/// The keep-out and zone polygons of a request, per geometry, in the terrain frame.
#[allow(clippy::type_complexity)]
fn shapes(
    terrain: &Terrain,
    req: &PlanRequest,
    errs: &mut Vec<FieldError>,
) -> (Vec<Vec<Polygon>>, Vec<Vec<Polygon>>) {
    let grid = &terrain.grid;
    let (rows, cols, s, origin) = (grid.rows(), grid.cols(), grid.cell_size(), grid.origin());
    // Far off: more than 100 times the terrain's extent (and 10 km) from its
    // centre, which catches geometry in the wrong frame (UTM metres on a local
    // grid, lon/lat without `frame`) and leaves room for zones drawn generously.
    let extent = s * rows.max(cols) as f64;
    let centre = [
        origin[0] + s * (cols - 1) as f64 / 2.0,
        origin[1] + s * (rows - 1) as f64 / 2.0,
    ];
    let reach = 100.0 * extent + 1e4;
    let mut budget = MAX_VERTICES;
    let shapes = |field: &str,
                  geoms: &mut dyn Iterator<Item = &serde_json::Value>,
                  frame: Option<Frame>,
                  errs: &mut Vec<FieldError>,
                  budget: &mut usize|
     -> Vec<Vec<Polygon>> {
        let lonlat = frame == Some(Frame::Lonlat);
        let t = match (lonlat, grid.crs()) {
            (false, _) => None,
            (true, Some(c)) => match c.lonlat() {
                Ok(t) => Some(t),
                Err(e) => {
                    errs.push(FieldError::new(field, e.0));
                    return Vec::new();
                }
            },
            (true, None) => {
                errs.push(FieldError::new(
                    field,
                    "frame lonlat needs a terrain with a CRS; this one has none",
                ));
                return Vec::new();
            }
        };
        let to_frame = |x: f64, y: f64| -> Result<[f64; 2], String> {
            match &t {
                None => Ok([x, y]),
                Some(t) => t.from_lonlat(x, y).map(|(x, y)| [x, y]).map_err(|e| e.0),
            }
        };
        geoms
            .enumerate()
            .filter_map(|(i, g)| {
                geometry::polygons(
                    &format!("{field}[{i}]"),
                    g,
                    &to_frame,
                    centre,
                    reach,
                    budget,
                )
                .map_err(|e| errs.push(e))
                .ok()
            })
            .collect()
    };
    let keep_out = shapes(
        "constraints.keep_out",
        &mut req.constraints.keep_out.iter(),
        req.constraints.frame,
        errs,
        &mut budget,
    );
    let zones = shapes(
        "cost.zones",
        &mut req.cost.zones.iter().map(|z| &z.geometry),
        req.cost.frame,
        errs,
        &mut budget,
    );
    (keep_out, zones)
}

/// The keep-out and penalty-zone polygons of a request in the terrain's frame,
/// for drawing: geometry that does not parse is left out (a job that ran had
/// none).
pub fn drawn_shapes(terrain: &Terrain, req: &PlanRequest) -> (Vec<Polygon>, Vec<Polygon>) {
    if terrain.grid.is_empty() {
        return (Vec::new(), Vec::new());
    }
    let (keep_out, zones) = shapes(terrain, req, &mut Vec::new());
    (
        keep_out.into_iter().flatten().collect(),
        zones.into_iter().flatten().collect(),
    )
}

/// Builds the overlay of a request on a terrain, or `None` when it uses nothing.
pub fn build(
    terrain: &Terrain,
    req: &PlanRequest,
    layers: &UserLayers,
) -> Result<Option<Overlay>, Vec<FieldError>> {
    Ok(build_with_keep_out(terrain, req, layers)?.0)
}

/// As [`build`], also handing back the keep-out polygons in the terrain's frame
/// (a path check tests points against them exactly), parsed once for both.
pub fn build_with_keep_out(
    terrain: &Terrain,
    req: &PlanRequest,
    layers: &UserLayers,
) -> Result<(Option<Overlay>, Vec<Polygon>), Vec<FieldError>> {
    if !wanted(req) {
        return Ok((None, Vec::new()));
    }
    let grid = &terrain.grid;
    let (rows, cols, s, origin) = (grid.rows(), grid.cols(), grid.cell_size(), grid.origin());
    let n = grid.len();
    let mut errs = Vec::new();
    let (keep_out, zones) = shapes(terrain, req, &mut errs);

    for (i, z) in req.cost.zones.iter().enumerate() {
        if !(z.factor.is_finite() && (1.0..=1e6).contains(&z.factor)) {
            errs.push(FieldError::new(
                format!("cost.zones[{i}].factor"),
                format!("must lie in [1, 1e6] (got {})", z.factor),
            ));
        }
    }
    for (i, l) in req.cost.layers.iter().enumerate() {
        let name = l.name.as_str();
        if !BUILT_IN_LAYERS.contains(&name) {
            match layers.get(name) {
                None => errs.push(FieldError::new(
                    format!("cost.layers[{i}].name"),
                    format!(
                        "no layer {name:?} on this terrain; the built-in layers are {BUILT_IN_LAYERS:?}{}",
                        if layers.0.is_empty() {
                            ", and none has been uploaded".to_string()
                        } else {
                            format!(", the uploaded ones {:?}", layers.0.keys().collect::<Vec<_>>())
                        }
                    ),
                )),
                Some(v) if v.len() != n => errs.push(FieldError::new(
                    format!("cost.layers[{i}].name"),
                    format!("layer {name:?} has {} values for {n} cells", v.len()),
                )),
                Some(_) => {}
            }
        }
        if !(l.weight.is_finite() && (0.0..=1e6).contains(&l.weight)) {
            errs.push(FieldError::new(
                format!("cost.layers[{i}].weight"),
                format!("must lie in [0, 1e6] (got {})", l.weight),
            ));
        }
        if l.impassable_above.is_some_and(|v| !v.is_finite()) {
            errs.push(FieldError::new(
                format!("cost.layers[{i}].impassable_above"),
                "must be a finite number",
            ));
        }
    }
    if let Some(c) = req.constraints.clearance_m
        && !(c.is_finite() && c > 0.0 && c <= 1e6)
    {
        errs.push(FieldError::new(
            "constraints.clearance_m",
            format!("must be a number of metres in (0, 1e6] (got {c})"),
        ));
    }
    if !errs.is_empty() {
        return Err(errs);
    }
    let mut closed = vec![OPEN; n];
    for poly in keep_out.iter().flatten() {
        raster::fill(poly, rows, cols, s, origin, &mut |i| closed[i] = KEEP_OUT);
    }
    let extra = (!req.cost.layers.is_empty()).then(|| {
        let mut extra = vec![0.0; n];
        for l in &req.cost.layers {
            let value = |i: usize| layer_value(terrain, layers, &l.name, i);
            for (i, e) in extra.iter_mut().enumerate() {
                let v = value(i);
                if v.is_nan() || l.impassable_above.is_some_and(|m| v > m) {
                    if closed[i] == OPEN {
                        closed[i] = LAYER;
                    }
                } else {
                    *e += l.weight * v;
                }
            }
        }
        extra
    });
    if let Some(c) = req.constraints.clearance_m {
        let max_slope = req.constraints.max_slope_deg;
        let source: Vec<bool> = (0..n)
            .map(|i| closed[i] != OPEN || cell_verdict(terrain, max_slope, i) != CellVerdict::Ok)
            .collect();
        let near = clearance::near(&terrain.id, source, rows, cols, c / s);
        for (i, &near) in near.iter().enumerate() {
            if near {
                closed[i] = CLEARANCE;
            }
        }
    }
    let factor = (!zones.is_empty()).then(|| {
        let mut f = vec![1.0f64; n];
        for (z, polys) in req.cost.zones.iter().zip(&zones) {
            for poly in polys {
                raster::fill(poly, rows, cols, s, origin, &mut |i| {
                    f[i] = f[i].max(z.factor)
                });
            }
        }
        f
    });
    let overlay = Overlay {
        closed,
        factor,
        extra,
    };
    Ok((Some(overlay), keep_out.into_iter().flatten().collect()))
}
