//! Raw little-endian f32 heights, row 0 (south) first, with `rows`, `cols` and
//! `cell_size` given beside the file (query parameters, or a `.json` sidecar).
//!
//! NaN is this format's missing value (as in the layers we write), so a grid with
//! holes survives a round trip; an optional `nodata` height means missing too.
//! Infinite values are refused: a missing cell must be said to be missing.

use super::error::{ImportError, grid, shape};
use super::options::ImportOptions;
use crate::terrain::grid::Grid;

/// Decodes raw f32 heights.
pub fn read(bytes: &[u8], o: &ImportOptions, max_cells: usize) -> Result<Grid, ImportError> {
    let (Some(rows), Some(cols)) = (o.rows, o.cols) else {
        let missing = if o.rows.is_none() { "rows" } else { "cols" };
        return Err(ImportError::invalid(
            missing,
            "required: raw f32 has no header, so rows, cols and cell_size must be given",
        ));
    };
    shape("rows", rows, cols, max_cells)?;
    let cell_size = o.required_cell_size("raw f32 has no header")?;
    let cells = rows * cols; // cannot overflow: check_shape bounded it by HARD_MAX_CELLS
    let expected = cells * 4;
    if bytes.len() != expected {
        return Err(ImportError::malformed(
            "body",
            format!(
                "the body has {} bytes; rows x cols x 4 = {rows} x {cols} x 4 = {expected} bytes expected{}",
                bytes.len(),
                if !bytes.len().is_multiple_of(4) {
                    " (not a whole number of f32 values)".to_string()
                } else {
                    format!(" ({} values instead of {cells})", bytes.len() / 4)
                }
            ),
        ));
    }
    let nodata = o.nodata.map(|n| n as f32);
    let mut heights = Vec::with_capacity(cells);
    for (i, b) in bytes.chunks_exact(4).enumerate() {
        let v = f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
        if v.is_infinite() {
            return Err(ImportError::invalid(
                "body",
                format!(
                    "row {} (row 0 = south), column {} (byte offset {}) is {v}: heights must be finite, NaN or the nodata value",
                    i / cols,
                    i % cols,
                    i * 4
                ),
            ));
        }
        heights.push(if Some(v) == nodata {
            f64::NAN
        } else {
            f64::from(v)
        });
    }
    grid(rows, cols, cell_size, o.origin(), heights)
}

/// Encodes values (row 0 first, NaN for missing) as little-endian f32, the format
/// [`read`] takes; used for grids and for layer downloads alike.
pub fn write(values: impl IntoIterator<Item = f64>) -> Vec<u8> {
    let values = values.into_iter();
    let mut out = Vec::with_capacity(values.size_hint().0 * 4);
    for v in values {
        out.extend_from_slice(&(v as f32).to_le_bytes());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::io::error::ImportErrorKind;

    fn opts(rows: usize, cols: usize) -> ImportOptions {
        ImportOptions {
            rows: Some(rows),
            cols: Some(cols),
            cell_size: Some(2.0),
            ..ImportOptions::default()
        }
    }

    #[test]
    fn reads_row_zero_first_with_nan_and_nodata_missing() {
        let bytes = write([1.0, 2.0, f64::NAN, -5.0, 7.5, 9.0]);
        let o = ImportOptions {
            nodata: Some(-5.0),
            x0: Some(10.0),
            ..opts(2, 3)
        };
        let g = read(&bytes, &o, 100).unwrap();
        assert_eq!((g.rows(), g.cols(), g.cell_size()), (2, 3, 2.0));
        assert_eq!(g.origin(), [10.0, 0.0]);
        assert_eq!(g.height(0, 1), Some(2.0));
        assert_eq!(g.height(0, 2), None);
        assert_eq!(g.height(1, 0), None);
        assert_eq!(g.height(1, 2), Some(9.0));
    }

    #[test]
    fn says_what_is_wrong() {
        let e = read(&[0u8; 23], &opts(2, 3), 100).unwrap_err();
        assert_eq!(e.kind, ImportErrorKind::Malformed);
        assert!(e.error.message.contains("23 bytes"), "{e}");
        assert!(e.error.message.contains("24 bytes expected"), "{e}");
        let e = read(&[0u8; 20], &opts(2, 3), 100).unwrap_err();
        assert!(e.error.message.contains("5 values instead of 6"), "{e}");
        let bytes = write([0.0, 0.0, 0.0, 0.0, f64::INFINITY, 0.0]);
        let e = read(&bytes, &opts(2, 3), 100).unwrap_err();
        assert!(e.error.message.contains("row 1"), "{e}");
        assert!(e.error.message.contains("column 1"), "{e}");
        let e = read(&[], &opts(10_000, 10_000), 1000).unwrap_err();
        assert_eq!(e.kind, ImportErrorKind::TooLarge);
        let e = read(
            &[0; 4],
            &ImportOptions {
                cell_size: Some(0.0),
                ..opts(1, 1)
            },
            10,
        )
        .unwrap_err();
        assert_eq!(e.error.field, "cell_size");
        let e = read(&[0; 4], &ImportOptions::default(), 10).unwrap_err();
        assert_eq!(e.error.field, "rows");
    }
}
