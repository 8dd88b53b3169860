//! The tags of a GeoTIFF that place it: the affine geometry, the GeoKeys and
//! GDAL's nodata value (the pixels are decoded in `geotiff.rs`).

use super::error::{ImportError, ImportErrorKind};
use crate::terrain::crs::geokeys::GeoKeys;
use std::io::Cursor;
use tiff::decoder::Decoder;
use tiff::tags::Tag;
use tiff::{TiffError, TiffFormatError};

pub(super) fn tiff_error(e: TiffError) -> ImportError {
    match e {
        TiffError::UnsupportedError(u) => ImportError::unsupported(
            "body",
            format!("the TIFF uses what this reader does not support: {u}"),
        ),
        TiffError::LimitsExceeded => ImportError::new(
            ImportErrorKind::TooLarge,
            "body",
            "decoding the TIFF needs more memory than the cell limit allows",
        ),
        TiffError::IoError(io) if io.kind() == std::io::ErrorKind::UnexpectedEof => {
            ImportError::malformed("body", "the TIFF ends early (truncated file)")
        }
        TiffError::FormatError(TiffFormatError::TiffSignatureNotFound)
        | TiffError::FormatError(TiffFormatError::TiffSignatureInvalid) => {
            ImportError::malformed("body", "not a TIFF file (no II*/MM* signature)")
        }
        e => ImportError::malformed("body", format!("damaged TIFF: {e}")),
    }
}

/// GDAL's private tag holding the nodata value as ASCII text.
pub(super) const GDAL_NODATA: u16 = 42113;

/// The affine geometry of a file, reduced to what a terrain can use.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Affine {
    /// x of pixel corner (0, 0) and metres per column.
    pub(super) x_corner: f64,
    pub(super) dx: f64,
    /// y of pixel corner (0, 0) and signed metres per file row (negative: north-up).
    pub(super) y_corner: f64,
    pub(super) dy: f64,
}

fn tag_f64s(dec: &mut Decoder<Cursor<&[u8]>>, tag: Tag) -> Result<Option<Vec<f64>>, ImportError> {
    match dec.find_tag(tag).map_err(tiff_error)? {
        None => Ok(None),
        Some(v) => v
            .into_f64_vec()
            .map(Some)
            .map_err(|_| ImportError::malformed(format!("{tag:?}"), "expected a list of doubles")),
    }
}

fn finite(field: &str, values: &[f64]) -> Result<(), ImportError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(ImportError::invalid(
            field,
            format!("has non-finite values {values:?}"),
        ))
    }
}

/// Reads the georeferencing tags, if any.
pub(super) fn affine(dec: &mut Decoder<Cursor<&[u8]>>) -> Result<Option<Affine>, ImportError> {
    if let Some(m) = tag_f64s(dec, Tag::ModelTransformationTag)? {
        let f = "ModelTransformationTag";
        if m.len() != 16 {
            return Err(ImportError::malformed(
                f,
                format!("has {} values, expected 16", m.len()),
            ));
        }
        finite(f, &m)?;
        // Row-major 4 x 4: x = m0 i + m1 j + m3, y = m4 i + m5 j + m7.
        if m[1] != 0.0 || m[4] != 0.0 {
            return Err(ImportError::invalid(
                f,
                format!(
                    "the raster is rotated or sheared (x += {} per row, y += {} per column); only north-up or south-up grids can be read",
                    m[1], m[4]
                ),
            ));
        }
        return Ok(Some(Affine {
            x_corner: m[3],
            dx: m[0],
            y_corner: m[7],
            dy: m[5],
        }));
    }
    let scale = tag_f64s(dec, Tag::ModelPixelScaleTag)?;
    let tie = tag_f64s(dec, Tag::ModelTiepointTag)?;
    match (scale, tie) {
        (None, None) => Ok(None),
        (Some(_), None) => Err(ImportError::malformed(
            "ModelTiepointTag",
            "ModelPixelScaleTag is given without a tie point, so the grid has no position",
        )),
        (None, Some(_)) => Err(ImportError::unsupported(
            "ModelTiepointTag",
            "tie points without ModelPixelScaleTag (control-point georeferencing) are not supported",
        )),
        (Some(s), Some(t)) => {
            if s.len() < 2 {
                return Err(ImportError::malformed(
                    "ModelPixelScaleTag",
                    format!("has {} values, expected 3", s.len()),
                ));
            }
            if t.len() < 6 {
                return Err(ImportError::malformed(
                    "ModelTiepointTag",
                    format!("has {} values, expected 6 per tie point", t.len()),
                ));
            }
            finite("ModelPixelScaleTag", &s)?;
            finite("ModelTiepointTag", &t)?;
            // Tie point (I, J, K) -> (X, Y, Z); scale (Sx, Sy) with y falling as
            // the row grows when Sy > 0 (the usual north-up case).
            let (i, j, x, y) = (t[0], t[1], t[3], t[4]);
            let (sx, sy) = (s[0], s[1]);
            Ok(Some(Affine {
                x_corner: x - i * sx,
                dx: sx,
                y_corner: y + j * sy,
                dy: -sy,
            }))
        }
    }
}

/// The GeoKeys, if the file has any (directory, double and ASCII parameters).
pub(super) fn geokeys(dec: &mut Decoder<Cursor<&[u8]>>) -> Result<GeoKeys, ImportError> {
    let Some(v) = dec.find_tag(Tag::GeoKeyDirectoryTag).map_err(tiff_error)? else {
        return Ok(GeoKeys::default());
    };
    let dir = v
        .into_u16_vec()
        .map_err(|_| ImportError::malformed("GeoKeyDirectoryTag", "expected a list of shorts"))?;
    let doubles = tag_f64s(dec, Tag::GeoDoubleParamsTag)?.unwrap_or_default();
    let ascii = match dec.find_tag(Tag::GeoAsciiParamsTag).map_err(tiff_error)? {
        Some(v) => v
            .into_string()
            .map_err(|_| ImportError::malformed("GeoAsciiParamsTag", "expected ASCII text"))?,
        None => String::new(),
    };
    GeoKeys::parse(&dir, &doubles, &ascii)
        .map_err(|m| ImportError::malformed("GeoKeyDirectoryTag", m))
}

pub(super) fn nodata(dec: &mut Decoder<Cursor<&[u8]>>) -> Result<Option<f64>, ImportError> {
    let Some(v) = dec
        .find_tag(Tag::Unknown(GDAL_NODATA))
        .map_err(tiff_error)?
    else {
        return Ok(None);
    };
    let text = v
        .into_string()
        .map_err(|_| ImportError::malformed("GDAL_NODATA", "expected ASCII text"))?;
    let t = text.trim_matches(|c: char| c == '\0' || c.is_whitespace());
    t.parse::<f64>()
        .map(Some)
        .map_err(|_| ImportError::invalid("GDAL_NODATA", format!("`{t}` is not a number")))
}
