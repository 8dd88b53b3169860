//! What an import failure is, and the checks every importer shares: a header's
//! size against the cell limit, a cell size, the final grid.

use crate::field::FieldError;
use crate::terrain::grid::{Grid, GridError, check_shape};

/// What kind of wrong an import error is; the service picks the status from it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImportErrorKind {
    /// Not a file of this format, or a damaged or truncated one (400).
    Malformed,
    /// A well-formed file in a variant this service does not read: several bands,
    /// an unsupported sample type or compression (415).
    Unsupported,
    /// Readable, but its values or geometry cannot be a terrain: a rotated
    /// transform, non-square cells, infinite heights, a bad parameter (422).
    Invalid,
    /// Its header declares more cells than the configured limit (413).
    TooLarge,
}

/// An import failure: what kind, and the field (header key, tag, parameter or
/// `body`) with a message that says where.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{error}")]
pub struct ImportError {
    pub kind: ImportErrorKind,
    pub error: FieldError,
}

impl ImportError {
    pub fn new(
        kind: ImportErrorKind,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Self {
            kind,
            error: FieldError::new(field, message),
        }
    }
    pub fn malformed(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self::new(ImportErrorKind::Malformed, field, message)
    }
    pub fn unsupported(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self::new(ImportErrorKind::Unsupported, field, message)
    }
    pub fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self::new(ImportErrorKind::Invalid, field, message)
    }
}

/// Checks a header's dimensions against `max_cells`, before any allocation.
pub(super) fn shape(
    field: &str,
    rows: usize,
    cols: usize,
    max_cells: usize,
) -> Result<(), ImportError> {
    check_shape(rows, cols, max_cells).map_err(|e| match e {
        GridError::TooLarge { .. } => {
            ImportError::new(ImportErrorKind::TooLarge, field, e.to_string())
        }
        e => ImportError::invalid(field, e.to_string()),
    })
}

/// Maps the final grid check; the importers have already named the cell of any
/// infinite value, so what is left here is about the geometry.
pub(super) fn grid(
    rows: usize,
    cols: usize,
    cell_size: f64,
    origin: [f64; 2],
    heights: Vec<f64>,
) -> Result<Grid, ImportError> {
    Grid::new(rows, cols, cell_size, origin, heights).map_err(|e| {
        let field = match &e {
            GridError::CellSize(_) => "cell_size",
            GridError::Origin(..) => "origin",
            _ => "body",
        };
        ImportError::invalid(field, e.to_string())
    })
}

pub(super) fn positive_cell_size(field: &str, s: f64) -> Result<f64, ImportError> {
    if s.is_finite() && s > 0.0 {
        Ok(s)
    } else {
        Err(ImportError::invalid(
            field,
            format!("must be a finite number > 0 (got {s})"),
        ))
    }
}
