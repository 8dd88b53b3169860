//! Synthetic terrain, deterministic for the same parameters.

use super::grid::{Grid, GridError, check_shape};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// Default generator size: the thesis preset's 100 x 100 cells over 50 m x 50 m.
pub const DEFAULT_CELLS: usize = 100;
pub const DEFAULT_EXTENT_M: f64 = 50.0;

/// A terrain generator, selected by its `generator` name.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[serde(tag = "generator", rename_all = "kebab-case")]
pub enum GeneratorSpec {
    Thesis(ThesisParams),
    Plane(PlaneParams),
}

/// The source thesis's A* terrain: sin X + cos Y + MATLAB peaks + four Gaussian
/// hills over X, Y in [0, 10], laid on `extent_m` x `extent_m` metres
/// (`terrain-presets.md`). Cells are square, so `rows` must equal `cols`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ThesisParams {
    /// Grid rows (default 100).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rows: Option<usize>,
    /// Grid columns (default 100).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cols: Option<usize>,
    /// Side of the square in metres (default 50).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub extent_m: Option<f64>,
}

/// Flat or tilted ground: `z = z0 + x tan(tilt_x) + y tan(tilt_y)`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PlaneParams {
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
    /// Cell size in metres (overrides `extent_m`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cell_size: Option<f64>,
    /// Rise along +x in degrees (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tilt_x_deg: Option<f64>,
    /// Rise along +y in degrees (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tilt_y_deg: Option<f64>,
    /// Height at the origin in metres (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z0: Option<f64>,
}

/// Generator names, for error messages.
pub const GENERATORS: [&str; 2] = ["thesis", "plane"];

impl GeneratorSpec {
    /// Decodes `{"generator": NAME, ...params}`: the name picks the parameter struct,
    /// so a bad parameter is named exactly (`rows`), which serde's internally
    /// tagged enums cannot do.
    pub fn from_value(mut value: serde_json::Value) -> Result<Self, crate::field::FieldError> {
        use crate::field::{FieldError, from_value};
        let obj = value
            .as_object_mut()
            .ok_or_else(|| FieldError::new("", "expected an object"))?;
        let name = match obj.remove("generator") {
            Some(serde_json::Value::String(s)) => s,
            other => {
                return Err(FieldError::new(
                    "generator",
                    format!("expected a generator name, one of {GENERATORS:?} (got {other:?})"),
                ));
            }
        };
        match name.as_str() {
            "thesis" => from_value(value).map(GeneratorSpec::Thesis),
            "plane" => from_value(value).map(GeneratorSpec::Plane),
            other => Err(FieldError::new(
                "generator",
                format!("unknown generator `{other}`, expected one of {GENERATORS:?}"),
            )),
        }
    }
}

/// Why a generator description could not be turned into a grid.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum GenerateError {
    #[error("{field}: {message}")]
    Param {
        field: &'static str,
        message: String,
    },
    #[error(transparent)]
    Grid(#[from] GridError),
}

fn param(field: &'static str, message: impl Into<String>) -> GenerateError {
    GenerateError::Param {
        field,
        message: message.into(),
    }
}

/// Resolves the common size fields; `cell_size` wins over `extent_m`.
fn size(
    rows: Option<usize>,
    cols: Option<usize>,
    extent_m: Option<f64>,
    cell_size: Option<f64>,
    max_cells: usize,
) -> Result<(usize, usize, f64), GenerateError> {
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
        (Some(s), _) => {
            if !(s.is_finite() && s > 0.0) {
                return Err(param(
                    "cell_size",
                    format!("must be a finite number > 0 (got {s})"),
                ));
            }
            s
        }
        (None, e) => {
            let e = e.unwrap_or(DEFAULT_EXTENT_M);
            if !(e.is_finite() && e > 0.0) {
                return Err(param(
                    "extent_m",
                    format!("must be a finite number > 0 (got {e})"),
                ));
            }
            e / (cols - 1) as f64
        }
    };
    Ok((rows, cols, s))
}

/// MATLAB's `peaks(u, v)`.
pub fn peaks(u: f64, v: f64) -> f64 {
    3.0 * (1.0 - u).powi(2) * (-u * u - (v + 1.0).powi(2)).exp()
        - 10.0 * (u / 5.0 - u.powi(3) - v.powi(5)) * (-u * u - v * v).exp()
        - (1.0 / 3.0) * (-(u + 1.0).powi(2) - v * v).exp()
}

/// The thesis preset's four hills: (x_i, y_i, h_i, s_i) in unit coordinates.
const THESIS_HILLS: [(f64, f64, f64, f64); 4] = [
    (2.5, 7.5, 3.0, 0.8),
    (7.5, 2.5, 3.0, 0.8),
    (5.0, 5.0, 2.5, 1.0),
    (8.0, 8.0, 2.0, 0.7),
];

/// Height of the thesis shape at unit coordinates (X, Y) in [0, 10]^2.
pub fn thesis_height(x: f64, y: f64) -> f64 {
    let (u, v) = (0.6 * (x - 5.0), 0.6 * (y - 5.0));
    let hills: f64 = THESIS_HILLS
        .iter()
        .map(|&(xi, yi, hi, si)| {
            hi * (-((x - xi).powi(2) + (y - yi).powi(2)) / (2.0 * si * si)).exp()
        })
        .sum();
    x.sin() + y.cos() + peaks(u, v) + hills
}

impl GeneratorSpec {
    /// Builds the grid; `max_cells` is checked before anything is allocated.
    pub fn generate(&self, max_cells: usize) -> Result<Grid, GenerateError> {
        match self.clone() {
            GeneratorSpec::Thesis(ThesisParams {
                rows,
                cols,
                extent_m,
            }) => {
                let (rows, cols, s) = size(rows, cols, extent_m, None, max_cells)?;
                if rows != cols {
                    return Err(param(
                        "cols",
                        format!(
                            "the thesis preset has square cells over a square extent, so rows must equal cols (got {rows} x {cols})"
                        ),
                    ));
                }
                let (nr, nc) = ((rows - 1) as f64, (cols - 1) as f64);
                let mut heights = Vec::with_capacity(rows * cols);
                for r in 0..rows {
                    // Y = 10 r / (rows - 1) exactly as the preset says, not via x / extent.
                    let y = 10.0 * r as f64 / nr;
                    for c in 0..cols {
                        heights.push(thesis_height(10.0 * c as f64 / nc, y));
                    }
                }
                Ok(Grid::new(rows, cols, s, [0.0, 0.0], heights)?)
            }
            GeneratorSpec::Plane(PlaneParams {
                rows,
                cols,
                extent_m,
                cell_size,
                tilt_x_deg,
                tilt_y_deg,
                z0,
            }) => {
                let (rows, cols, s) = size(rows, cols, extent_m, cell_size, max_cells)?;
                let tx = tilt("tilt_x_deg", tilt_x_deg)?;
                let ty = tilt("tilt_y_deg", tilt_y_deg)?;
                let z0 = z0.unwrap_or(0.0);
                if !z0.is_finite() {
                    return Err(param("z0", "must be finite"));
                }
                Ok(Grid::from_fn(rows, cols, s, [0.0, 0.0], |x, y| {
                    z0 + x * tx + y * ty
                })?)
            }
        }
    }
}

/// A tilt in degrees as its tangent; must lie strictly between -90 and 90.
fn tilt(field: &'static str, deg: Option<f64>) -> Result<f64, GenerateError> {
    let d = deg.unwrap_or(0.0);
    if !(d.is_finite() && d.abs() < 90.0) {
        return Err(param(
            field,
            format!("must lie strictly between -90 and 90 degrees (got {d})"),
        ));
    }
    Ok(d.to_radians().tan())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peaks_matches_matlab_at_known_points() {
        // MATLAB: peaks(0,0) = 3e^-1 - 1/3 e^-1 = 0.98101...
        let e = (-1.0f64).exp();
        assert!((peaks(0.0, 0.0) - (3.0 * e - e / 3.0)).abs() < 1e-12);
    }

    #[test]
    fn thesis_preset_has_the_documented_geometry() {
        let spec = GeneratorSpec::Thesis(ThesisParams::default());
        let g = spec.generate(1 << 20).unwrap();
        assert_eq!((g.rows(), g.cols()), (100, 100));
        assert!((g.cell_size() - 50.0 / 99.0).abs() < 1e-15);
        // Corner (0,0) is X = Y = 0: sin 0 + cos 0 + peaks(-3,-3) + hills.
        let expected = 1.0 + peaks(-3.0, -3.0) + {
            THESIS_HILLS
                .iter()
                .map(|&(xi, yi, hi, si)| hi * (-(xi * xi + yi * yi) / (2.0 * si * si)).exp())
                .sum::<f64>()
        };
        assert!((g.height(0, 0).unwrap() - expected).abs() < 1e-12);
        // Last row is Y = 10 exactly.
        let top = g.height(99, 0).unwrap();
        assert!((top - thesis_height(0.0, 10.0)).abs() < 1e-12);
        assert!(
            GeneratorSpec::Thesis(ThesisParams {
                rows: Some(10),
                cols: Some(20),
                extent_m: None
            })
            .generate(1 << 20)
            .is_err()
        );
    }

    #[test]
    fn plane_tilt_and_limits() {
        let g = GeneratorSpec::Plane(PlaneParams {
            rows: Some(3),
            cols: Some(3),
            cell_size: Some(2.0),
            tilt_x_deg: Some(45.0),
            z0: Some(1.0),
            ..PlaneParams::default()
        })
        .generate(100)
        .unwrap();
        assert!((g.height(0, 2).unwrap() - 5.0).abs() < 1e-12);
        let big = GeneratorSpec::Plane(PlaneParams {
            rows: Some(1_000_000_000),
            cols: Some(1_000_000_000),
            ..PlaneParams::default()
        });
        assert!(matches!(
            big.generate(1 << 24),
            Err(GenerateError::Grid(GridError::TooLarge { .. }))
        ));
    }
}
