//! Synthetic terrain, deterministic for the same parameters and seed.
//!
//! One description composes a base generator, layers added on top of it and
//! obstacles:
//!
//! ```json
//! {"generator": "fractal", "rows": 256, "cols": 256, "cell_size": 0.5, "seed": 7,
//!  "add": [{"generator": "craters", "seed": 3}, {"generator": "rocks", "seed": 4}],
//!  "obstacles": [{"circle": {"x": 20, "y": 20, "r": 3}},
//!                {"polygon": [[0, 0], [5, 0], [5, 5]]},
//!                {"mask": {"cells": [[3, 4]]}}]}
//! ```
//!
//! The size fields (`rows`, `cols`, `cell_size` or `extent_m`, `origin`) belong to
//! the base; an added layer takes the base's size, so it cannot give its own. Every
//! generator's parameters are a struct with `deny_unknown_fields`, and the
//! description is decoded by name first, so an error names the exact parameter
//! (`add[0].depth_ratio`), which serde's tagged enums cannot do.

mod features;
mod fractal;
mod layer;
mod obstacles;
mod shapes;

pub use features::{Crater, CratersParams, Rock, RocksParams};
pub use fractal::FractalParams;
pub use layer::{GenerateError, Geometry};
pub use obstacles::{Circle, Mask, Obstacle, apply_obstacles};
pub use shapes::{
    Hill, HillsParams, PeaksParams, PlaneParams, RampParams, SineParams, ThesisParams, peaks,
    thesis_height,
};

use super::grid::{Grid, check_shape};
use crate::field::{self, FieldError};
use layer::{Layer, param, positive};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};
use utoipa::ToSchema;

/// Default generator size: the thesis preset's 100 x 100 cells over 50 m x 50 m.
pub const DEFAULT_CELLS: usize = 100;
pub const DEFAULT_EXTENT_M: f64 = 50.0;

/// Generator names, for error messages.
pub const GENERATORS: [&str; 9] = [
    "thesis", "plane", "ramp", "sine", "peaks", "hills", "fractal", "craters", "rocks",
];

/// Keys that size and place the grid; only the base generator has them.
const SIZE_KEYS: [&str; 5] = ["rows", "cols", "extent_m", "cell_size", "origin"];

/// Size and placement of a generated grid.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SizeSpec {
    /// Grid rows (default 100).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rows: Option<usize>,
    /// Grid columns (default 100).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cols: Option<usize>,
    /// Width in metres along x, first to last cell centre (default 50); sets the
    /// cell size as `extent_m / (cols - 1)` unless `cell_size` is given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub extent_m: Option<f64>,
    /// Cell size in metres (overrides `extent_m`; not for `thesis`, which is
    /// defined over its extent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cell_size: Option<f64>,
    /// Centre of cell (0, 0) in metres (default `[0, 0]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub origin: Option<[f64; 2]>,
}

/// One generator and its parameters, selected by its `generator` name: `thesis`,
/// `plane`, `ramp`, `sine`, `peaks`, `hills`, `fractal`, `craters` or `rocks`. Each
/// variant's description says what its `generator` value selects.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[serde(tag = "generator", rename_all = "kebab-case")]
pub enum Shape {
    /// `generator: "thesis"`: the thesis preset's four Gaussian hills.
    Thesis(ThesisParams),
    /// `generator: "plane"`: flat or tilted ground.
    Plane(PlaneParams),
    /// `generator: "ramp"`: flat ground, a ramp, flat again.
    Ramp(RampParams),
    /// `generator: "sine"`: sine waves, optionally crossed (an egg-crate).
    Sine(SineParams),
    /// `generator: "peaks"`: MATLAB's `peaks` surface stretched across the grid.
    Peaks(PeaksParams),
    /// `generator: "hills"`: a sum of Gaussian hills.
    Hills(HillsParams),
    /// `generator: "fractal"`: fractional Brownian motion (fBm) ground.
    Fractal(FractalParams),
    /// `generator: "craters"`: impact craters with rims and ejecta.
    Craters(CratersParams),
    /// `generator: "rocks"`: half-ellipsoid rocks.
    Rocks(RocksParams),
}

/// A generated terrain: a base shape, layers summed onto it, then obstacles.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct GeneratorSpec {
    #[serde(flatten)]
    pub size: SizeSpec,
    #[serde(flatten)]
    pub shape: Shape,
    /// Layers whose heights are added to the base (each `{"generator": ...}` without
    /// size fields), e.g. craters and rocks on fractal ground.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub add: Vec<Shape>,
    /// Areas that are not traversable: their cells become missing.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub obstacles: Vec<Obstacle>,
}

impl GeneratorSpec {
    /// A bare generator of the default size.
    pub fn of(shape: Shape) -> Self {
        Self {
            size: SizeSpec::default(),
            shape,
            add: Vec::new(),
            obstacles: Vec::new(),
        }
    }

    /// Decodes `{"generator": NAME, ...size, ...params, "add"?, "obstacles"?}`.
    pub fn from_value(mut value: Value) -> Result<Self, FieldError> {
        let obj = value
            .as_object_mut()
            .ok_or_else(|| FieldError::new("", "expected an object"))?;
        let name = generator_name(obj)?;
        let add = obj.remove("add");
        let obstacles = obj.remove("obstacles");
        let mut size = Map::new();
        for k in SIZE_KEYS {
            if let Some(v) = obj.remove(k) {
                size.insert(k.to_string(), v);
            }
        }
        let size: SizeSpec = field::from_value(Value::Object(size))?;
        if name == "thesis" && size.cell_size.is_some() {
            return Err(FieldError::new(
                "cell_size",
                "the thesis preset is laid on extent_m x extent_m metres; give extent_m (and rows = cols) instead",
            ));
        }
        let shape = Shape::from_params(&name, std::mem::take(obj))?;
        let add = match add {
            None | Some(Value::Null) => Vec::new(),
            Some(Value::Array(items)) => items
                .into_iter()
                .enumerate()
                .map(|(i, v)| {
                    Shape::layer_from_value(v).map_err(|e| e.within(&format!("add[{i}]")))
                })
                .collect::<Result<_, _>>()?,
            Some(_) => {
                return Err(FieldError::new(
                    "add",
                    "expected a list of generator layers, e.g. [{\"generator\": \"craters\"}]",
                ));
            }
        };
        let obstacles = match obstacles {
            None | Some(Value::Null) => Vec::new(),
            Some(v) => field::from_value(v).map_err(|e| e.within("obstacles"))?,
        };
        Ok(Self {
            size,
            shape,
            add,
            obstacles,
        })
    }

    /// Builds the grid. Sizes are checked against `max_cells` and every parameter is
    /// validated before the heights are allocated.
    pub fn generate(&self, max_cells: usize) -> Result<Grid, GenerateError> {
        let g = self.geometry(max_cells)?;
        let mut layers = vec![self.shape.resolve(&g)?];
        for (i, l) in self.add.iter().enumerate() {
            layers.push(l.resolve(&g).map_err(|e| e.within(&format!("add[{i}]")))?);
        }
        for (i, o) in self.obstacles.iter().enumerate() {
            o.check(g.rows, g.cols)
                .map_err(|e| GenerateError::from_field(e.within(&format!("obstacles[{i}]"))))?;
        }
        let mut z = vec![0.0; g.rows * g.cols];
        for l in &layers {
            l.add_to(&g, &mut z);
        }
        let mut grid = Grid::new(g.rows, g.cols, g.cell_size, g.origin, z)?;
        apply_obstacles(&mut grid, &self.obstacles).map_err(GenerateError::from_field)?;
        Ok(grid)
    }

    /// Resolves the size fields; `cell_size` wins over `extent_m`.
    fn geometry(&self, max_cells: usize) -> Result<Geometry, GenerateError> {
        let SizeSpec {
            rows,
            cols,
            extent_m,
            cell_size,
            origin,
        } = self.size;
        let rows = rows.unwrap_or(DEFAULT_CELLS);
        let cols = cols.unwrap_or(DEFAULT_CELLS);
        if rows < 2 || cols < 2 {
            return Err(param(
                "rows",
                format!("rows and cols must be at least 2 (got {rows} x {cols})"),
            ));
        }
        check_shape(rows, cols, max_cells)?;
        let s = match (cell_size, extent_m) {
            (Some(s), _) => positive("cell_size", s)?,
            (None, e) => positive("extent_m", e.unwrap_or(DEFAULT_EXTENT_M))? / (cols - 1) as f64,
        };
        let origin = origin.unwrap_or([0.0, 0.0]);
        if !(origin[0].is_finite() && origin[1].is_finite()) {
            return Err(param("origin", "must be finite"));
        }
        if let Shape::Thesis(_) = self.shape
            && rows != cols
        {
            return Err(param(
                "cols",
                format!(
                    "the thesis preset has square cells over a square extent, so rows must equal cols (got {rows} x {cols})"
                ),
            ));
        }
        Ok(Geometry {
            rows,
            cols,
            cell_size: s,
            origin,
        })
    }
}

fn generator_name(obj: &mut Map<String, Value>) -> Result<String, FieldError> {
    match obj.remove("generator") {
        Some(Value::String(s)) if GENERATORS.contains(&s.as_str()) => Ok(s),
        Some(Value::String(s)) => Err(FieldError::new(
            "generator",
            format!("unknown generator `{s}`, expected one of {GENERATORS:?}"),
        )),
        other => Err(FieldError::new(
            "generator",
            format!("expected a generator name, one of {GENERATORS:?} (got {other:?})"),
        )),
    }
}

impl Shape {
    fn from_params(name: &str, params: Map<String, Value>) -> Result<Self, FieldError> {
        let v = Value::Object(params);
        Ok(match name {
            "thesis" => Shape::Thesis(field::from_value(v)?),
            "plane" => Shape::Plane(field::from_value(v)?),
            "ramp" => Shape::Ramp(field::from_value(v)?),
            "sine" => Shape::Sine(field::from_value(v)?),
            "peaks" => Shape::Peaks(field::from_value(v)?),
            "hills" => Shape::Hills(field::from_value(v)?),
            "fractal" => Shape::Fractal(field::from_value(v)?),
            "craters" => Shape::Craters(field::from_value(v)?),
            "rocks" => Shape::Rocks(field::from_value(v)?),
            other => {
                return Err(FieldError::new(
                    "generator",
                    format!("unknown generator `{other}`, expected one of {GENERATORS:?}"),
                ));
            }
        })
    }

    /// Decodes an added layer: a generator without size fields.
    pub fn layer_from_value(mut value: Value) -> Result<Self, FieldError> {
        let obj = value
            .as_object_mut()
            .ok_or_else(|| FieldError::new("", "expected a generator object"))?;
        let name = generator_name(obj)?;
        for k in SIZE_KEYS.iter().chain(&["add", "obstacles"]) {
            if obj.contains_key(*k) {
                return Err(FieldError::new(
                    *k,
                    "an added layer takes the size of the terrain it is added to; give size, `add` and `obstacles` on the base generator",
                ));
            }
        }
        Self::from_params(&name, std::mem::take(obj))
    }

    /// Validates the parameters against the geometry and fixes their defaults.
    fn resolve(&self, g: &Geometry) -> Result<Box<dyn Layer>, GenerateError> {
        match self {
            Shape::Thesis(p) => p.resolve(g),
            Shape::Plane(p) => p.resolve(g),
            Shape::Ramp(p) => p.resolve(g),
            Shape::Sine(p) => p.resolve(g),
            Shape::Peaks(p) => p.resolve(g),
            Shape::Hills(p) => p.resolve(g),
            Shape::Fractal(p) => p.resolve(g),
            Shape::Craters(p) => p.resolve(g),
            Shape::Rocks(p) => p.resolve(g),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::grid::GridError;
    use serde_json::json;

    fn gen_json(v: Value) -> Result<Grid, String> {
        let spec = GeneratorSpec::from_value(v).map_err(|e| e.to_string())?;
        spec.generate(1 << 22).map_err(|e| e.to_string())
    }

    #[test]
    fn thesis_preset_has_the_documented_geometry() {
        let g = gen_json(json!({"generator": "thesis"})).unwrap();
        assert_eq!((g.rows(), g.cols()), (100, 100));
        assert!((g.cell_size() - 50.0 / 99.0).abs() < 1e-15);
        // Corner (0,0) is X = Y = 0: sin 0 + cos 0 + peaks(-3,-3) + hills, summed here
        // by hand from the preset's table.
        let hills = [
            (2.5, 7.5, 3.0, 0.8),
            (7.5, 2.5, 3.0, 0.8),
            (5.0, 5.0, 2.5, 1.0),
            (8.0, 8.0, 2.0, 0.7),
        ];
        let expected = 1.0
            + peaks(-3.0, -3.0)
            + hills
                .iter()
                .map(|&(xi, yi, hi, si): &(f64, f64, f64, f64)| {
                    hi * (-(xi * xi + yi * yi) / (2.0 * si * si)).exp()
                })
                .sum::<f64>();
        assert!((g.height(0, 0).unwrap() - expected).abs() < 1e-12);
        // Last row is Y = 10 exactly.
        let top = g.height(99, 0).unwrap();
        assert!((top - thesis_height(0.0, 10.0)).abs() < 1e-12);
        assert!(gen_json(json!({"generator": "thesis", "rows": 10, "cols": 20})).is_err());
        let e =
            GeneratorSpec::from_value(json!({"generator": "thesis", "cell_size": 1})).unwrap_err();
        assert_eq!(e.field, "cell_size");
    }

    #[test]
    fn peaks_matches_matlab_at_known_points() {
        // MATLAB: peaks(0,0) = 3e^-1 - 1/3 e^-1 = 0.98101...
        let e = (-1.0f64).exp();
        assert!((peaks(0.0, 0.0) - (3.0 * e - e / 3.0)).abs() < 1e-12);
    }

    #[test]
    fn plane_tilt_and_limits() {
        let g = gen_json(
            json!({"generator": "plane", "rows": 3, "cols": 3, "cell_size": 2.0,
                                "tilt_x_deg": 45.0, "z0": 1.0}),
        )
        .unwrap();
        assert!((g.height(0, 2).unwrap() - 5.0).abs() < 1e-12);
        let big = GeneratorSpec::from_value(
            json!({"generator": "plane", "rows": 1_000_000_000u64, "cols": 1_000_000_000u64}),
        )
        .unwrap();
        assert!(matches!(
            big.generate(1 << 24),
            Err(GenerateError::Grid(GridError::TooLarge { .. }))
        ));
    }

    #[test]
    fn errors_name_the_parameter_even_in_layers_and_obstacles() {
        let cases = [
            (json!({"generator": "fractal", "roughness": 2}), "roughness"),
            (json!({"generator": "fractal", "rugosity": 2}), ""),
            (
                json!({"generator": "plane", "add": [{"generator": "craters", "depth_ratio": -1}]}),
                "add[0].depth_ratio",
            ),
            (
                json!({"generator": "plane", "add": [{"generator": "rocks", "rows": 3}]}),
                "add[0].rows",
            ),
            (
                json!({"generator": "plane", "add": [{}, {"generator": "nope"}]}),
                "add[0].generator",
            ),
            (
                json!({"generator": "plane", "obstacles": [{"circle": {"x": 1, "y": 1, "r": -1}}]}),
                "obstacles[0].circle.r",
            ),
            (
                json!({"generator": "plane", "obstacles": [{"square": 1}]}),
                "obstacles[0]",
            ),
            (
                json!({"generator": "plane", "obstacles": [{"mask": {"cells": [[100, 0]]}}]}),
                "obstacles[0].mask.cells[0]",
            ),
            (
                json!({"generator": "hills", "hills": [{"x": 1, "y": 1, "height_m": 1}]}),
                "hills[0]",
            ),
            (
                json!({"generator": "sine", "wavelength_m": 0}),
                "wavelength_m",
            ),
            (json!({"generator": "ramp", "slope_deg": 90}), "slope_deg"),
            (
                json!({"generator": "craters", "count": 10_000_000}),
                "count",
            ),
        ];
        for (v, field) in cases {
            let text = v.to_string();
            let err = match GeneratorSpec::from_value(v) {
                Err(e) => e,
                Ok(spec) => match spec.generate(1 << 20) {
                    Err(GenerateError::Param { field, message }) => FieldError::new(field, message),
                    other => panic!("{text}: expected an error, got {other:?}"),
                },
            };
            if field.is_empty() {
                assert!(err.message.contains("unknown field"), "{text}: {err}");
            } else {
                assert_eq!(err.field, field, "{text}: {err}");
            }
        }
    }

    #[test]
    fn serialized_spec_decodes_to_the_same_spec() {
        let v = json!({"generator": "fractal", "rows": 40, "cols": 30, "cell_size": 0.5, "seed": 9,
                       "roughness": 0.7, "origin": [1.0, 2.0],
                       "add": [{"generator": "craters", "seed": 1, "count": 3},
                               {"generator": "hills", "hills": [{"x": 5, "y": 5, "height_m": 2, "sigma_m": 3}]}],
                       "obstacles": [{"circle": {"x": 3, "y": 3, "r": 1}}, {"polygon": [[0, 0], [4, 0], [0, 4]]},
                                     {"mask": {"cells": [[1, 1]]}}]});
        let spec = GeneratorSpec::from_value(v).unwrap();
        let again = GeneratorSpec::from_value(serde_json::to_value(&spec).unwrap()).unwrap();
        assert_eq!(spec, again);
    }

    #[test]
    fn every_generator_is_deterministic_by_seed_and_composes() {
        for name in GENERATORS {
            let v = json!({"generator": name, "rows": 60, "cols": 60, "seed": 5});
            let v = if matches!(
                name,
                "thesis" | "plane" | "ramp" | "sine" | "peaks" | "hills"
            ) {
                let mut v = v;
                v.as_object_mut().unwrap().remove("seed");
                v
            } else {
                v
            };
            let a = gen_json(v.clone()).unwrap();
            let b = gen_json(v.clone()).unwrap();
            assert_eq!(a, b, "{name} is not deterministic");
            assert!(a.heights().iter().all(|z| z.is_finite()), "{name}");
            if v.get("seed").is_some() {
                let mut w = v.clone();
                w["seed"] = json!(6);
                assert_ne!(a, gen_json(w).unwrap(), "{name} ignores its seed");
            }
        }
        // Layers add: plane z0 = 1 plus a plane z0 = 2 is 3 everywhere.
        let g = gen_json(
            json!({"generator": "plane", "z0": 1, "add": [{"generator": "plane", "z0": 2}]}),
        )
        .unwrap();
        assert!(g.heights().iter().all(|&z| z == 3.0));
    }
}
