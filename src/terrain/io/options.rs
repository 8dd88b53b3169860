//! The parameters a file cannot carry itself, as an upload's query string or an
//! inline file's fields give them, checked against what its format takes.

use super::error::{ImportError, positive_cell_size};
use super::format::Format;
use super::resample::Resample;
use crate::field::FieldError;
use crate::terrain::crs::Crs;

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
    /// The coordinate system of x/y (overrides a GeoTIFF's own keys). A geographic
    /// one (degrees) makes the importer resample onto metres.
    pub crs: Option<Crs>,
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
                "crs" => {
                    o.crs = Some(Crs::parse(v).map_err(|e| FieldError::new("crs", e.0))?);
                }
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

    pub(super) fn origin(&self) -> [f64; 2] {
        [self.x0.unwrap_or(0.0), self.y0.unwrap_or(0.0)]
    }

    /// A required, positive, finite cell size.
    pub(super) fn required_cell_size(&self, why: &str) -> Result<f64, ImportError> {
        match self.cell_size {
            None => Err(ImportError::invalid(
                "cell_size",
                format!("required: {why}"),
            )),
            Some(s) => positive_cell_size("cell_size", s),
        }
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
        let e = ImportOptions::from_pairs(Format::Json, &pairs(&[("rows", "3")])).unwrap_err();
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
}
