//! The height grid every planner works on.
//!
//! Conventions (`cost-model.md`): row-major heights, square cells of `cell_size`
//! metres, `origin` = centre of cell (0, 0), `x = x0 + c*s`, `y = y0 + r*s`, so the
//! row index grows with y (row 0 is the south edge). A missing height is NaN.

use super::crs::Crs;
use rayon::prelude::*;
use std::sync::Arc;
use thiserror::Error;

/// Largest grid accepted anywhere (cells). Callers impose their own, smaller limits;
/// this one only keeps index arithmetic inside `u32`.
pub const HARD_MAX_CELLS: usize = u32::MAX as usize / 2;

/// A rectangular height field with missing values.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    rows: usize,
    cols: usize,
    cell_size: f64,
    origin: [f64; 2],
    heights: Vec<f64>,
    /// What x/y mean on a body's surface; `None` is local metres (no georeference).
    crs: Option<Arc<Crs>>,
}

/// Why a grid could not be built; each variant names the offending field.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum GridError {
    #[error("rows and cols must be at least 1 (got {rows} x {cols})")]
    Empty { rows: usize, cols: usize },
    #[error("rows x cols = {cells} cells exceeds the limit of {limit} cells")]
    TooLarge { cells: u128, limit: usize },
    #[error("cell_size must be a finite number > 0 (got {0})")]
    CellSize(f64),
    #[error("origin must be finite (got [{0}, {1}])")]
    Origin(f64, f64),
    #[error("heights has {got} values, expected rows x cols = {expected}")]
    Length { got: usize, expected: usize },
    #[error(
        "heights[{index}] (row {row}, col {col}) is {value}: heights must be finite or missing"
    )]
    NonFinite {
        index: usize,
        row: usize,
        col: usize,
        value: f64,
    },
}

impl Grid {
    /// Builds a grid; `heights` is row-major with NaN for missing cells.
    /// Infinite heights are rejected: a missing cell must be said to be missing.
    pub fn new(
        rows: usize,
        cols: usize,
        cell_size: f64,
        origin: [f64; 2],
        heights: Vec<f64>,
    ) -> Result<Self, GridError> {
        check_shape(rows, cols, HARD_MAX_CELLS)?;
        if !(cell_size.is_finite() && cell_size > 0.0) {
            return Err(GridError::CellSize(cell_size));
        }
        if !(origin[0].is_finite() && origin[1].is_finite()) {
            return Err(GridError::Origin(origin[0], origin[1]));
        }
        if heights.len() != rows * cols {
            return Err(GridError::Length {
                got: heights.len(),
                expected: rows * cols,
            });
        }
        // The first infinite height, in order. Chunked: rayon's per-item
        // `position_first` synchronises on every element and is slower than a plain
        // loop; whole chunks are scanned (vectorised) in parallel instead.
        const CHUNK: usize = 1 << 16;
        let first = heights
            .par_chunks(CHUNK)
            .position_first(|chunk| chunk.iter().any(|h| h.is_infinite()))
            .map(|k| {
                let start = k * CHUNK;
                start
                    + heights[start..]
                        .iter()
                        .position(|h| h.is_infinite())
                        .expect("the chunk has one")
            });
        if let Some(index) = first {
            return Err(GridError::NonFinite {
                index,
                row: index / cols,
                col: index % cols,
                value: heights[index],
            });
        }
        Ok(Self {
            rows,
            cols,
            cell_size,
            origin,
            heights,
            crs: None,
        })
    }

    /// The grid with its coordinates declared to be in `crs`.
    pub fn with_crs(mut self, crs: Option<Crs>) -> Self {
        self.crs = crs.map(Arc::new);
        self
    }

    /// The coordinate reference system of x/y, if the terrain has one.
    pub fn crs(&self) -> Option<&Crs> {
        self.crs.as_deref()
    }

    /// Builds a grid by evaluating `f(x, y)` at every cell centre.
    pub fn from_fn(
        rows: usize,
        cols: usize,
        cell_size: f64,
        origin: [f64; 2],
        f: impl Fn(f64, f64) -> f64,
    ) -> Result<Self, GridError> {
        check_shape(rows, cols, HARD_MAX_CELLS)?;
        let mut heights = Vec::with_capacity(rows * cols);
        for r in 0..rows {
            let y = origin[1] + r as f64 * cell_size;
            for c in 0..cols {
                heights.push(f(origin[0] + c as f64 * cell_size, y));
            }
        }
        Self::new(rows, cols, cell_size, origin, heights)
    }

    pub fn rows(&self) -> usize {
        self.rows
    }
    pub fn cols(&self) -> usize {
        self.cols
    }
    pub fn len(&self) -> usize {
        self.heights.len()
    }
    pub fn is_empty(&self) -> bool {
        self.heights.is_empty()
    }
    pub fn cell_size(&self) -> f64 {
        self.cell_size
    }
    pub fn origin(&self) -> [f64; 2] {
        self.origin
    }
    /// Row-major heights, NaN where missing.
    pub fn heights(&self) -> &[f64] {
        &self.heights
    }

    #[inline]
    pub fn index(&self, row: usize, col: usize) -> usize {
        row * self.cols + col
    }

    #[inline]
    pub fn cell_of(&self, index: usize) -> (usize, usize) {
        (index / self.cols, index % self.cols)
    }

    /// Height at (row, col), `None` where missing.
    pub fn height(&self, row: usize, col: usize) -> Option<f64> {
        let h = self.heights[self.index(row, col)];
        (!h.is_nan()).then_some(h)
    }

    /// World coordinates of a cell centre.
    pub fn xy(&self, row: usize, col: usize) -> (f64, f64) {
        (
            self.origin[0] + col as f64 * self.cell_size,
            self.origin[1] + row as f64 * self.cell_size,
        )
    }

    /// Fractional (row, col) of a world point; the point may lie outside the grid.
    pub fn fractional_cell(&self, x: f64, y: f64) -> (f64, f64) {
        (
            (y - self.origin[1]) / self.cell_size,
            (x - self.origin[0]) / self.cell_size,
        )
    }

    /// The cell whose centre is nearest to (x, y), if it lies on the grid.
    pub fn nearest_cell(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        let (fr, fc) = self.fractional_cell(x, y);
        let (r, c) = (fr.round(), fc.round());
        (r >= 0.0 && c >= 0.0 && (r as usize) < self.rows && (c as usize) < self.cols)
            .then_some((r as usize, c as usize))
    }

    /// Number of missing cells.
    pub fn missing_count(&self) -> usize {
        self.heights.iter().filter(|h| h.is_nan()).count()
    }

    /// Marks cells as missing (obstacles are modelled as cells with no ground).
    pub fn set_missing(&mut self, index: usize) {
        self.heights[index] = f64::NAN;
    }
}

/// Checks dimensions before anything is allocated for them.
pub fn check_shape(rows: usize, cols: usize, limit: usize) -> Result<(), GridError> {
    if rows == 0 || cols == 0 {
        return Err(GridError::Empty { rows, cols });
    }
    let cells = rows as u128 * cols as u128;
    if cells > limit.min(HARD_MAX_CELLS) as u128 {
        return Err(GridError::TooLarge {
            cells,
            limit: limit.min(HARD_MAX_CELLS),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_shapes_and_values() {
        assert!(matches!(
            Grid::new(0, 3, 1.0, [0.0; 2], vec![]),
            Err(GridError::Empty { .. })
        ));
        assert!(matches!(
            Grid::new(2, 2, 0.0, [0.0; 2], vec![0.0; 4]),
            Err(GridError::CellSize(_))
        ));
        assert!(matches!(
            Grid::new(2, 2, 1.0, [0.0; 2], vec![0.0; 3]),
            Err(GridError::Length {
                got: 3,
                expected: 4
            })
        ));
        assert!(matches!(
            Grid::new(2, 2, 1.0, [0.0; 2], vec![0.0, 0.0, f64::INFINITY, 0.0]),
            Err(GridError::NonFinite { row: 1, col: 0, .. })
        ));
        assert!(matches!(
            check_shape(1_000_000_000, 1_000_000_000, 1 << 30),
            Err(GridError::TooLarge { .. })
        ));
    }

    #[test]
    fn coordinates_follow_the_cost_model_convention() {
        let g = Grid::from_fn(3, 4, 0.5, [10.0, 20.0], |x, y| x + 100.0 * y).unwrap();
        assert_eq!(g.xy(2, 3), (11.5, 21.0));
        assert_eq!(g.height(2, 3), Some(11.5 + 2100.0));
        assert_eq!(g.nearest_cell(11.4, 20.9), Some((2, 3)));
        assert_eq!(g.nearest_cell(9.0, 20.0), None);
    }
}
