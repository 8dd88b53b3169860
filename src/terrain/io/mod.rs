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
//!
//! JSON terrains are descriptions (a grid or a generator), not files: they are
//! decoded by `terrain::source`, which also picks between the two for an upload.
//! Here: the formats by media type (`format.rs`), the import parameters
//! (`options.rs`), the errors and checks every importer shares (`error.rs`), and
//! resampling to square cells (`resample.rs`).

pub mod asc;
mod error;
pub mod f32;
mod format;
mod geographic;
pub mod geotiff;
mod geotiff_tags;
pub mod geotiff_write;
mod options;
pub mod png16;
pub mod raster;
mod resample;

pub use error::{ImportError, ImportErrorKind};
pub use format::{FileFormat, Format};
pub use options::ImportOptions;
pub use resample::Resample;

use super::grid::Grid;

/// Reads a terrain file of `format`.
pub fn import(
    format: FileFormat,
    bytes: &[u8],
    options: &ImportOptions,
    max_cells: usize,
) -> Result<Grid, ImportError> {
    let grid = match format {
        FileFormat::Asc => asc::read(bytes, max_cells),
        // The GeoTIFF reader applies `crs` itself: it decides how pixels are read.
        FileFormat::Geotiff => {
            return geotiff::read(bytes, options, max_cells).and_then(has_heights);
        }
        FileFormat::Png16 => png16::read(bytes, options, max_cells),
        FileFormat::F32 => f32::read(bytes, options, max_cells),
    }?;
    let method = options.resample.unwrap_or(Resample::Bilinear);
    georeference(grid, options.crs.as_ref(), method, max_cells).and_then(has_heights)
}

/// Applies an explicit `crs` to a grid whose format cannot carry one; a degree grid
/// (cell size and origin in degrees) is resampled onto metres.
pub fn georeference(
    grid: Grid,
    crs: Option<&crate::terrain::crs::Crs>,
    method: Resample,
    max_cells: usize,
) -> Result<Grid, ImportError> {
    let Some(crs) = crs else { return Ok(grid) };
    if !crs.is_geographic() {
        return Ok(grid.with_crs(Some(crs.clone())));
    }
    let raster = geographic::DegreeRaster {
        rows: grid.rows(),
        cols: grid.cols(),
        lon0: grid.origin()[0],
        lat0: grid.origin()[1],
        dlon: grid.cell_size(),
        dlat: grid.cell_size(),
        heights: grid.heights(),
        crs,
    };
    geographic::to_metric(raster, None, method, max_cells)
}

/// Refuses a terrain with no height at all: nothing could be planned on it, and it
/// is almost always a nodata value or CRS given wrongly.
pub fn has_heights(grid: Grid) -> Result<Grid, ImportError> {
    if grid.missing_count() == grid.len() {
        return Err(ImportError::invalid(
            "body",
            format!(
                "the terrain has no valid height: all {} cells are missing (nodata)",
                grid.len()
            ),
        ));
    }
    Ok(grid)
}
