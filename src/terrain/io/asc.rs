//! ESRI ASCII grids (`.asc`): a header of `KEY value` lines (NCOLS, NROWS,
//! XLLCORNER or XLLCENTER, YLLCORNER or YLLCENTER, CELLSIZE, optional
//! NODATA_VALUE; keys in any case and order), then NROWS x NCOLS numbers with the
//! north row first.
//!
//! The header is read and the size checked before any data is parsed. Data rows are
//! usually one per line; the format also allows wrapped lines, so the count that
//! must be right is the total. When it is not, the first line of the wrong length
//! is named, which is where a hand-edited or truncated file goes wrong.

use super::error::{ImportError, grid, positive_cell_size, shape};
use crate::terrain::grid::Grid;

/// The header fields, before they are turned into a geometry.
#[derive(Default)]
struct Header {
    ncols: Option<usize>,
    nrows: Option<usize>,
    xll: Option<(f64, bool)>,
    yll: Option<(f64, bool)>,
    cellsize: Option<f64>,
    nodata: Option<f64>,
}

/// A header key's value, naming the key and line on failure.
fn header_number(key: &str, value: &str, line: usize) -> Result<f64, ImportError> {
    let v: f64 = value.parse().map_err(|_| {
        ImportError::malformed(key, format!("line {line}: `{value}` is not a number"))
    })?;
    if !v.is_finite() {
        return Err(ImportError::invalid(
            key,
            format!("line {line}: must be finite (got {value})"),
        ));
    }
    Ok(v)
}

fn header_count(key: &str, value: &str, line: usize) -> Result<usize, ImportError> {
    value.parse::<usize>().map_err(|_| {
        ImportError::malformed(
            key,
            format!("line {line}: `{value}` is not a whole number > 0"),
        )
    })
}

fn set<T>(slot: &mut Option<T>, value: T, key: &str, line: usize) -> Result<(), ImportError> {
    if slot.is_some() {
        return Err(ImportError::malformed(
            key,
            format!("line {line}: {key} (or its corner/centre twin) is given twice"),
        ));
    }
    *slot = Some(value);
    Ok(())
}

/// Whether a line starts the data: its first token looks like a number.
fn is_data(first: &str) -> bool {
    first
        .bytes()
        .next()
        .is_some_and(|b| b.is_ascii_digit() || matches!(b, b'-' | b'+' | b'.'))
        || first.parse::<f64>().is_ok()
}

/// Decodes an ESRI ASCII grid.
pub fn read(bytes: &[u8], max_cells: usize) -> Result<Grid, ImportError> {
    let mut lines = bytes.split(|&b| b == b'\n').enumerate().peekable();
    let mut h = Header::default();
    // Header: lines until the first one that starts with a number.
    while let Some(&(i, raw)) = lines.peek() {
        let line = i + 1;
        let text = std::str::from_utf8(raw).map_err(|_| {
            ImportError::malformed("body", format!("line {line} is not ASCII text"))
        })?;
        let mut tokens = text.split_ascii_whitespace();
        let Some(key) = tokens.next() else {
            lines.next();
            continue;
        };
        if is_data(key) {
            break;
        }
        let value = tokens.next().ok_or_else(|| {
            ImportError::malformed(key, format!("line {line}: `{key}` has no value"))
        })?;
        if let Some(extra) = tokens.next() {
            return Err(ImportError::malformed(
                key,
                format!("line {line}: unexpected `{extra}` after the value of {key}"),
            ));
        }
        match key.to_ascii_uppercase().as_str() {
            "NCOLS" => set(
                &mut h.ncols,
                header_count("NCOLS", value, line)?,
                "NCOLS",
                line,
            )?,
            "NROWS" => set(
                &mut h.nrows,
                header_count("NROWS", value, line)?,
                "NROWS",
                line,
            )?,
            k @ ("XLLCORNER" | "XLLCENTER") => set(
                &mut h.xll,
                (header_number(k, value, line)?, k == "XLLCENTER"),
                "XLLCORNER",
                line,
            )?,
            k @ ("YLLCORNER" | "YLLCENTER") => set(
                &mut h.yll,
                (header_number(k, value, line)?, k == "YLLCENTER"),
                "YLLCORNER",
                line,
            )?,
            "CELLSIZE" => set(
                &mut h.cellsize,
                header_number("CELLSIZE", value, line)?,
                "CELLSIZE",
                line,
            )?,
            "NODATA_VALUE" => set(
                &mut h.nodata,
                header_number("NODATA_VALUE", value, line)?,
                "NODATA_VALUE",
                line,
            )?,
            "DX" | "DY" => {
                return Err(ImportError::invalid(
                    key,
                    format!(
                        "line {line}: separate DX/DY cell sizes (non-square cells) are not supported; cells must be square (CELLSIZE)"
                    ),
                ));
            }
            _ => {
                return Err(ImportError::malformed(
                    key,
                    format!(
                        "line {line}: unknown header key `{key}` (expected NCOLS, NROWS, XLLCORNER/XLLCENTER, YLLCORNER/YLLCENTER, CELLSIZE, NODATA_VALUE)"
                    ),
                ));
            }
        }
        lines.next();
    }
    let need = |name: &str| ImportError::malformed(name, format!("the header has no {name} line"));
    let ncols = h.ncols.ok_or_else(|| need("NCOLS"))?;
    let nrows = h.nrows.ok_or_else(|| need("NROWS"))?;
    let (xll, x_centre) = h.xll.ok_or_else(|| need("XLLCORNER"))?;
    let (yll, y_centre) = h.yll.ok_or_else(|| need("YLLCORNER"))?;
    let s = positive_cell_size("CELLSIZE", h.cellsize.ok_or_else(|| need("CELLSIZE"))?)?;
    shape("NROWS", nrows, ncols, max_cells)?;
    let origin = [
        if x_centre { xll } else { xll + s / 2.0 },
        if y_centre { yll } else { yll + s / 2.0 },
    ];
    let cells = nrows * ncols;
    let mut heights = vec![f64::NAN; cells];
    // Values per data line, kept only to name the line of a wrong count; bounded by
    // `cells` because reading stops at the first value too many.
    let mut per_line: Vec<(usize, usize)> = Vec::new();
    let mut k = 0usize;
    for (i, raw) in lines {
        let line = i + 1;
        let mut n = 0usize;
        for token in raw
            .split(|b| b.is_ascii_whitespace())
            .filter(|t| !t.is_empty())
        {
            if k == cells {
                return Err(ImportError::malformed(
                    "body",
                    format!(
                        "line {line}: more values than NROWS x NCOLS = {nrows} x {ncols} = {cells}"
                    ),
                ));
            }
            let (file_row, col) = (k / ncols, k % ncols);
            let where_ = || {
                format!(
                    "data row {} (line {line}), column {}",
                    file_row + 1,
                    col + 1
                )
            };
            let text = std::str::from_utf8(token)
                .map_err(|_| ImportError::malformed("body", format!("{}: not ASCII", where_())))?;
            // Rust also parses `nan` and `inf`; the format has no such values, and a
            // missing cell is written as NODATA_VALUE.
            let v: f64 = match text.parse::<f64>() {
                Ok(v) if v.is_finite() => v,
                Ok(_) => {
                    return Err(ImportError::invalid(
                        "body",
                        format!(
                            "{}: `{text}` is not a finite height (missing cells are written as NODATA_VALUE{})",
                            where_(),
                            h.nodata.map_or(String::new(), |n| format!(" = {n}"))
                        ),
                    ));
                }
                Err(_) => {
                    return Err(ImportError::malformed(
                        "body",
                        format!("{}: `{text}` is not a number", where_()),
                    ));
                }
            };
            // North row first in the file, row 0 = south in the grid.
            let r = nrows - 1 - file_row;
            heights[r * ncols + col] = if Some(v) == h.nodata { f64::NAN } else { v };
            k += 1;
            n += 1;
        }
        if n > 0 {
            per_line.push((line, n));
        }
    }
    if k != cells {
        let detail = match per_line.iter().enumerate().find(|(_, (_, n))| *n != ncols) {
            Some((row, (line, n))) => format!(
                "data row {} (line {line}) has {n} values, expected NCOLS = {ncols}",
                row + 1
            ),
            None => format!(
                "the data has {} rows of {ncols} values, expected NROWS = {nrows}",
                per_line.len()
            ),
        };
        return Err(ImportError::malformed(
            "body",
            format!("{detail} ({k} values in all, expected {cells})"),
        ));
    }
    grid(nrows, ncols, s, origin, heights)
}

/// Encodes values (row 0 = south first, NaN missing) as an ESRI ASCII grid with the
/// centre convention, north row first: the form [`read`] takes. Values are written
/// with the shortest representation that reads back to the same f64.
pub fn write(
    rows: usize,
    cols: usize,
    cell_size: f64,
    origin: [f64; 2],
    values: &[f64],
    nodata: f64,
) -> String {
    use std::fmt::Write;
    let mut out = String::with_capacity(values.len() * 10 + 128);
    let _ = write!(
        out,
        "NCOLS {cols}\nNROWS {rows}\nXLLCENTER {:?}\nYLLCENTER {:?}\nCELLSIZE {:?}\nNODATA_VALUE {:?}\n",
        origin[0], origin[1], cell_size, nodata
    );
    for r in (0..rows).rev() {
        for (c, v) in values[r * cols..(r + 1) * cols].iter().enumerate() {
            if c > 0 {
                out.push(' ');
            }
            let v = if v.is_nan() { nodata } else { *v };
            let _ = write!(out, "{v:?}");
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::io::error::ImportErrorKind;

    #[test]
    fn north_row_first_and_corner_origin() {
        let text = "ncols 3\nnrows 2\nxllcorner 100\nyllcorner 200\ncellsize 2\nnodata_value -9999\n\
                    1 2 3\n4 -9999 6\n";
        let g = read(text.as_bytes(), 100).unwrap();
        // The last file line is the south row.
        assert_eq!(g.height(0, 0), Some(4.0));
        assert_eq!(g.height(0, 1), None);
        assert_eq!(g.height(1, 2), Some(3.0));
        // Corner (100, 200) plus half a cell.
        assert_eq!(g.origin(), [101.0, 201.0]);
        assert_eq!(g.cell_size(), 2.0);
    }

    #[test]
    fn centre_origin_wrapped_lines_and_crlf() {
        let text =
            "NCOLS 2\r\nNROWS 2\r\nXLLCENTER 5\r\nYLLCENTER 6\r\nCELLSIZE 1\r\n1\r\n2 3\r\n4\r\n";
        let g = read(text.as_bytes(), 100).unwrap();
        assert_eq!(g.origin(), [5.0, 6.0]);
        assert_eq!(g.heights(), &[3.0, 4.0, 1.0, 2.0]);
    }

    #[test]
    fn names_the_short_row() {
        let mut text = String::from("ncols 3\nnrows 3\nxllcorner 0\nyllcorner 0\ncellsize 1\n");
        text.push_str("1 2 3\n1 2\n1 2 3\n");
        let e = read(text.as_bytes(), 100).unwrap_err();
        assert_eq!(e.kind, ImportErrorKind::Malformed);
        assert!(
            e.error
                .message
                .contains("data row 2 (line 7) has 2 values, expected NCOLS = 3"),
            "{e}"
        );
        let text = "ncols 2\nnrows 3\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2\n3 4\n";
        let e = read(text.as_bytes(), 100).unwrap_err();
        assert!(
            e.error
                .message
                .contains("2 rows of 2 values, expected NROWS = 3"),
            "{e}"
        );
        let text = "ncols 2\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n";
        let e = read(text.as_bytes(), 100).unwrap_err();
        assert!(e.error.message.contains("more values"), "{e}");
    }

    #[test]
    fn header_errors_name_the_key() {
        let base = "ncols 2\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2\n";
        let cases = [
            (base.replace("ncols 2\n", ""), "NCOLS"),
            (base.replace("cellsize 1", "cellsize 0"), "CELLSIZE"),
            (base.replace("cellsize 1", "cellsize nan"), "CELLSIZE"),
            (base.replace("nrows 1", "nrows x"), "NROWS"),
            (
                base.replace("yllcorner 0", "yllcenter 0\nyllcorner 0"),
                "YLLCORNER",
            ),
            (base.replace("cellsize 1", "dx 1"), "dx"),
            (base.replace("cellsize 1", "cellsize 1\nfoo 3"), "foo"),
        ];
        for (text, field) in cases {
            let e = read(text.as_bytes(), 100).unwrap_err();
            assert_eq!(e.error.field, field, "{text}: {e}");
        }
        let e = read(base.replace("1 2\n", "1 inf\n").as_bytes(), 100).unwrap_err();
        assert_eq!(e.kind, ImportErrorKind::Invalid);
        assert!(
            e.error.message.contains("data row 1 (line 6), column 2"),
            "{e}"
        );
        let e = read(base.replace("1 2\n", "1 x\n").as_bytes(), 100).unwrap_err();
        assert_eq!(e.kind, ImportErrorKind::Malformed);
        let big = "ncols 100000\nnrows 100000\nxllcorner 0\nyllcorner 0\ncellsize 1\n1\n";
        let e = read(big.as_bytes(), 1 << 20).unwrap_err();
        assert_eq!(e.kind, ImportErrorKind::TooLarge);
    }

    #[test]
    fn write_reads_back() {
        let values = [0.1, f64::NAN, 1e-7, -3.25, 12345.678, 2.0];
        let text = write(2, 3, 0.5, [1.5, -2.0], &values, -9999.0);
        let g = read(text.as_bytes(), 100).unwrap();
        assert_eq!(
            (g.rows(), g.cols(), g.cell_size(), g.origin()),
            (2, 3, 0.5, [1.5, -2.0])
        );
        for (a, b) in g.heights().iter().zip(values) {
            assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()));
        }
    }
}
