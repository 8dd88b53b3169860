//! What every generator builds on: the geometry it fills, the [`Layer`] its
//! parameters resolve to, and the checks whose errors name the parameter.

use crate::field::FieldError;
use crate::terrain::grid::GridError;

/// The grid a generator fills: validated sizes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geometry {
    pub rows: usize,
    pub cols: usize,
    pub cell_size: f64,
    pub origin: [f64; 2],
}

impl Geometry {
    pub fn x(&self, c: usize) -> f64 {
        self.origin[0] + c as f64 * self.cell_size
    }
    pub fn y(&self, r: usize) -> f64 {
        self.origin[1] + r as f64 * self.cell_size
    }
    /// Spans of the cell centres, metres.
    pub fn width_m(&self) -> f64 {
        (self.cols - 1) as f64 * self.cell_size
    }
    pub fn height_m(&self) -> f64 {
        (self.rows - 1) as f64 * self.cell_size
    }
    /// The (row, col) ranges of cells whose centres lie within `r` metres of (x, y)
    /// along each axis, clipped to the grid; `None` when the box misses the grid.
    pub fn cells_near(
        &self,
        x: f64,
        y: f64,
        r: f64,
    ) -> Option<(std::ops::Range<usize>, std::ops::Range<usize>)> {
        let span = |centre: f64, o: f64, n: usize| {
            let lo = ((centre - r - o) / self.cell_size).ceil().max(0.0);
            let hi = ((centre + r - o) / self.cell_size)
                .floor()
                .min(n as f64 - 1.0);
            (lo <= hi).then(|| lo as usize..hi as usize + 1)
        };
        Some((
            span(y, self.origin[1], self.rows)?,
            span(x, self.origin[0], self.cols)?,
        ))
    }
}

/// A resolved generator: adds its heights to `z` (row-major over the geometry).
pub(super) trait Layer: Send + Sync {
    fn add_to(&self, g: &Geometry, z: &mut [f64]);
}

/// Why a generator description could not be turned into a grid.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum GenerateError {
    #[error("{field}: {message}")]
    Param { field: String, message: String },
    #[error(transparent)]
    Grid(#[from] GridError),
}

impl GenerateError {
    pub(super) fn within(self, prefix: &str) -> Self {
        match self {
            GenerateError::Param { field, message } => {
                let f = FieldError::new(field, message).within(prefix);
                GenerateError::Param {
                    field: f.field,
                    message: f.message,
                }
            }
            e => e,
        }
    }

    pub(super) fn from_field(e: FieldError) -> Self {
        GenerateError::Param {
            field: e.field,
            message: e.message,
        }
    }
}

pub(super) fn param(field: &str, message: impl Into<String>) -> GenerateError {
    GenerateError::Param {
        field: field.to_string(),
        message: message.into(),
    }
}

/// A finite number > 0.
pub(super) fn positive(field: &str, v: f64) -> Result<f64, GenerateError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(param(
            field,
            format!("must be a finite number > 0 (got {v})"),
        ))
    }
}

/// A finite number.
pub(super) fn finite(field: &str, v: f64) -> Result<f64, GenerateError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(param(field, format!("must be finite (got {v})")))
    }
}

/// A number in `lo..=hi`.
pub(super) fn within(field: &str, v: f64, lo: f64, hi: f64) -> Result<f64, GenerateError> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(param(field, format!("must lie in {lo}..={hi} (got {v})")))
    }
}
