//! Height grids from the files rover teams hold: one module per format, each a pure
//! function from bytes (and the few parameters a format cannot carry itself) to a
//! [`Grid`].
//!
//! Every format ends in the same orientation (`cost-model.md`): row 0 = south, the
//! origin is the centre of the south-west cell, missing heights are NaN. Files that
//! store the north row first (GeoTIFF, ESRI ASCII, PNG) are flipped while decoding,
//! never afterwards, so no format needs a second full-size buffer.
//!
//! Sizes are checked against `max_cells` as soon as a header states them, before the
//! data is decoded or anything is allocated for it. Errors say what is wrong and
//! where ("data row 17 (line 23) has 99 values, expected NCOLS = 100"), and carry a
//! [`ImportErrorKind`] that the service maps to its status code.

pub mod asc;
pub mod f32;
pub mod fuzzing;
pub mod geotiff;
pub mod json;
pub mod png16;

use super::grid::{Grid, GridError, check_shape};
use crate::field::FieldError;

/// A terrain file format, as chosen by the upload's media type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// A JSON grid or generator (`GridJson`, `GeneratorSpec`).
    Json,
    /// ESRI ASCII grid (`.asc`).
    Asc,
    /// GeoTIFF, one band.
    GeoTiff,
    /// 16-bit greyscale PNG heightmap.
    Png16,
    /// Raw little-endian f32, row 0 (south) first.
    F32,
}

impl Format {
    /// The format of a media type (its essence, parameters ignored), if we read it.
    pub fn from_media_type(content_type: &str) -> Option<Format> {
        let essence = content_type
            .split(';')
            .next()
            .unwrap_or("")
            .trim()
            .to_ascii_lowercase();
        match essence.as_str() {
            "application/json" => Some(Format::Json),
            e if e.ends_with("+json") => Some(Format::Json),
            "text/plain" | "application/x-esri-ascii-grid" => Some(Format::Asc),
            "image/tiff" | "image/geotiff" => Some(Format::GeoTiff),
            "image/png" => Some(Format::Png16),
            "application/octet-stream" => Some(Format::F32),
            _ => None,
        }
    }

    /// The media types accepted, for error messages and the API description.
    pub const MEDIA_TYPES: [&'static str; 6] = [
        "application/json",
        "text/plain",
        "application/x-esri-ascii-grid",
        "image/tiff",
        "image/png",
        "application/octet-stream",
    ];

    /// Query parameters this format takes; anything else is refused, so a typo such
    /// as `cellsize` is an error and not a silently ignored default.
    pub fn params(self) -> &'static [&'static str] {
        match self {
            Format::Json | Format::Asc => &[],
            Format::GeoTiff => &["cell_size", "x0", "y0", "resample"],
            Format::Png16 => &["cell_size", "z_scale", "z_offset", "x0", "y0", "nodata"],
            Format::F32 => &["rows", "cols", "cell_size", "x0", "y0", "nodata"],
        }
    }
}

/// Parameters a file cannot carry itself (query parameters of an upload).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ImportOptions {
    pub rows: Option<usize>,
    pub cols: Option<usize>,
    pub cell_size: Option<f64>,
    /// Centre of the south-west cell; either coordinate defaults to 0.
    pub x0: Option<f64>,
    pub y0: Option<f64>,
    /// PNG: metres per grey level (default 1).
    pub z_scale: Option<f64>,
    /// PNG: height of grey level 0 (default 0).
    pub z_offset: Option<f64>,
    /// A stored value that means "missing" (raw f32: a height; PNG: a grey level).
    pub nodata: Option<f64>,
    /// GeoTIFF: resample to square cells of `cell_size` (default: the smaller pixel
    /// side). Without it, non-square pixels are refused rather than silently stretched.
    pub resample: Option<Resample>,
}

/// How heights are taken at the centres of resampled cells.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Resample {
    /// The nearest source sample.
    Nearest,
    /// Bilinear between the four surrounding samples; missing if any of them is.
    Bilinear,
}

impl Resample {
    fn parse(v: &str) -> Option<Resample> {
        match v.trim() {
            "nearest" => Some(Resample::Nearest),
            "bilinear" => Some(Resample::Bilinear),
            _ => None,
        }
    }
}

/// Resamples `heights` (row 0 = south, `cols` samples a row, centres `dx` apart in x
/// and `dy` in y) onto square cells of side `s`. The centre of sample (0, 0) stays
/// the centre of cell (0, 0), and no cell extends past the last sample centre, so
/// nothing is extrapolated. Returns `(rows, cols, heights)`; the new shape is checked
/// against `max_cells` before it is allocated.
#[allow(clippy::too_many_arguments)]
pub(crate) fn resample_square(
    heights: &[f64],
    rows: usize,
    cols: usize,
    dx: f64,
    dy: f64,
    s: f64,
    method: Resample,
    max_cells: usize,
) -> Result<(usize, usize, Vec<f64>), ImportError> {
    use rayon::prelude::*;
    // A hair of slack so that a span that is a whole number of new cells keeps its
    // last one despite rounding.
    let count = |n: usize, d: f64| ((n - 1) as f64 * d / s + 1e-9).floor() as usize + 1;
    let (new_rows, new_cols) = (count(rows, dy), count(cols, dx));
    shape("cell_size", new_rows, new_cols, max_cells)?;
    let sample = |r: usize, c: usize| heights[r * cols + c];
    // Fractional source index of a new centre, and the lower neighbour with its weight.
    let split = |k: usize, d: f64, n: usize| {
        let f = (k as f64 * s / d).min((n - 1) as f64);
        let i = (f.floor() as usize).min(n.saturating_sub(2));
        (f, i, f - i as f64)
    };
    let mut out = vec![0.0; new_rows * new_cols];
    out.par_chunks_mut(new_cols)
        .enumerate()
        .for_each(|(r, row)| {
            let (fy, i, wy) = split(r, dy, rows);
            for (c, o) in row.iter_mut().enumerate() {
                let (fx, j, wx) = split(c, dx, cols);
                *o = match method {
                    Resample::Nearest => sample(
                        (fy.round() as usize).min(rows - 1),
                        (fx.round() as usize).min(cols - 1),
                    ),
                    Resample::Bilinear => {
                        let (i1, j1) = ((i + 1).min(rows - 1), (j + 1).min(cols - 1));
                        let corners = [
                            (i, j, (1.0 - wy) * (1.0 - wx)),
                            (i, j1, (1.0 - wy) * wx),
                            (i1, j, wy * (1.0 - wx)),
                            (i1, j1, wy * wx),
                        ];
                        // A missing (NaN) corner that carries weight makes the cell
                        // missing; one with no weight (the centres coincide) does not.
                        corners
                            .iter()
                            .filter(|&&(_, _, w)| w > 0.0)
                            .map(|&(a, b, w)| w * sample(a, b))
                            .sum()
                    }
                };
            }
        });
    Ok((new_rows, new_cols, out))
}

impl ImportOptions {
    /// Parses `key=value` pairs for `format`, naming the parameter of any error.
    pub fn from_pairs(format: Format, pairs: &[(String, String)]) -> Result<Self, FieldError> {
        let allowed = format.params();
        let mut o = ImportOptions::default();
        for (k, v) in pairs {
            if !allowed.contains(&k.as_str()) {
                return Err(FieldError::new(
                    k.as_str(),
                    if allowed.is_empty() {
                        "unknown query parameter: this format takes none (its header says everything)"
                            .to_string()
                    } else {
                        format!("unknown query parameter, expected one of {allowed:?}")
                    },
                ));
            }
            let number = || -> Result<f64, FieldError> {
                let x: f64 = v
                    .trim()
                    .parse()
                    .map_err(|_| FieldError::new(k.as_str(), format!("`{v}` is not a number")))?;
                if !x.is_finite() {
                    return Err(FieldError::new(k.as_str(), "must be finite"));
                }
                Ok(x)
            };
            let count = || -> Result<usize, FieldError> {
                v.trim().parse().map_err(|_| {
                    FieldError::new(k.as_str(), format!("`{v}` is not a whole number >= 0"))
                })
            };
            match k.as_str() {
                "rows" => o.rows = Some(count()?),
                "cols" => o.cols = Some(count()?),
                "cell_size" => o.cell_size = Some(number()?),
                "x0" => o.x0 = Some(number()?),
                "y0" => o.y0 = Some(number()?),
                "z_scale" => o.z_scale = Some(number()?),
                "z_offset" => o.z_offset = Some(number()?),
                "nodata" => o.nodata = Some(number()?),
                "resample" => {
                    o.resample = Some(Resample::parse(v).ok_or_else(|| {
                        FieldError::new(
                            "resample",
                            format!("`{v}` is not a method: expected `nearest` or `bilinear`"),
                        )
                    })?)
                }
                _ => unreachable!("checked against the allowed list"),
            }
        }
        Ok(o)
    }

    fn origin(&self) -> [f64; 2] {
        [self.x0.unwrap_or(0.0), self.y0.unwrap_or(0.0)]
    }

    /// A required, positive, finite cell size.
    fn required_cell_size(&self, why: &str) -> Result<f64, ImportError> {
        match self.cell_size {
            None => Err(ImportError::invalid(
                "cell_size",
                format!("required: {why}"),
            )),
            Some(s) => positive_cell_size("cell_size", s),
        }
    }
}

fn positive_cell_size(field: &str, s: f64) -> Result<f64, ImportError> {
    if s.is_finite() && s > 0.0 {
        Ok(s)
    } else {
        Err(ImportError::invalid(
            field,
            format!("must be a finite number > 0 (got {s})"),
        ))
    }
}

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
fn shape(field: &str, rows: usize, cols: usize, max_cells: usize) -> Result<(), ImportError> {
    check_shape(rows, cols, max_cells).map_err(|e| match e {
        GridError::TooLarge { .. } => {
            ImportError::new(ImportErrorKind::TooLarge, field, e.to_string())
        }
        e => ImportError::invalid(field, e.to_string()),
    })
}

/// Maps the final grid check; the importers have already named the cell of any
/// infinite value, so what is left here is about the geometry.
fn grid(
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

/// Reads a terrain file of `format`. JSON bodies go through the same decoder as
/// inline job terrains (a grid or a generator).
pub fn import(
    format: Format,
    bytes: &[u8],
    options: &ImportOptions,
    max_cells: usize,
) -> Result<Grid, ImportError> {
    match format {
        Format::Json => json::read(bytes, max_cells),
        Format::Asc => asc::read(bytes, max_cells),
        Format::GeoTiff => geotiff::read(bytes, options, max_cells),
        Format::Png16 => png16::read(bytes, options, max_cells),
        Format::F32 => f32::read(bytes, options, max_cells),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pairs(p: &[(&str, &str)]) -> Vec<(String, String)> {
        p.iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect()
    }

    #[test]
    fn options_name_the_bad_parameter() {
        let e = ImportOptions::from_pairs(Format::F32, &pairs(&[("cellsize", "1")])).unwrap_err();
        assert_eq!(e.field, "cellsize");
        let e = ImportOptions::from_pairs(Format::F32, &pairs(&[("rows", "-3")])).unwrap_err();
        assert_eq!(e.field, "rows");
        let e =
            ImportOptions::from_pairs(Format::Png16, &pairs(&[("z_scale", "inf")])).unwrap_err();
        assert_eq!(e.field, "z_scale");
        let e = ImportOptions::from_pairs(Format::Asc, &pairs(&[("rows", "3")])).unwrap_err();
        assert!(e.message.contains("takes none"), "{e}");
        let o = ImportOptions::from_pairs(
            Format::F32,
            &pairs(&[
                ("rows", "2"),
                ("cols", "3"),
                ("cell_size", "0.5"),
                ("x0", "-1"),
            ]),
        )
        .unwrap();
        assert_eq!((o.rows, o.cols, o.cell_size), (Some(2), Some(3), Some(0.5)));
        assert_eq!(o.origin(), [-1.0, 0.0]);
    }

    #[test]
    fn media_types_pick_formats() {
        assert_eq!(
            Format::from_media_type("Application/JSON; charset=utf-8"),
            Some(Format::Json)
        );
        assert_eq!(Format::from_media_type("text/plain"), Some(Format::Asc));
        assert_eq!(Format::from_media_type("image/tiff"), Some(Format::GeoTiff));
        assert_eq!(Format::from_media_type("image/png"), Some(Format::Png16));
        assert_eq!(
            Format::from_media_type("application/octet-stream"),
            Some(Format::F32)
        );
        assert_eq!(Format::from_media_type("image/jpeg"), None);
        for t in Format::MEDIA_TYPES {
            assert!(Format::from_media_type(t).is_some(), "{t}");
        }
    }
}
