//! A raster as a file holds it (pixels square or not, in any CRS) and its
//! resampling onto a terrain's grid: how an uploaded hazard or cost layer of
//! another resolution, extent or coordinate system comes to have one value per
//! terrain cell.
//!
//! The rule, so a test can re-derive it (and GDAL's `reproject` agrees with it when
//! the layer is coarser than the terrain): each terrain cell centre is carried into
//! the raster's CRS (exactly, point by point; no approximate transformer) and
//! sampled there. Pixel (r, c) has its centre at `origin + (c dx, r dy)` and covers
//! half a pixel around it; a centre outside every pixel gets `outside`. `nearest`
//! takes the pixel containing the point; `bilinear` blends the four nearest pixel
//! centres (clamped at the raster's edge), renormalising over those that are not
//! missing. A point on a missing pixel is missing either way: NaN blocks, and a
//! blocked pixel blocks all of its area.

use super::error::ImportError;
use super::resample::Resample;
use crate::terrain::crs::{Between, Crs};
use crate::terrain::grid::Grid;
use rayon::prelude::*;

/// Samples on an axis-aligned lattice, row 0 = south, NaN where missing.
#[derive(Debug, Clone, PartialEq)]
pub struct Raster {
    pub rows: usize,
    pub cols: usize,
    /// Centre of the south-west pixel, in `crs` (or the terrain's frame).
    pub origin: [f64; 2],
    /// Pixel width (x per column) and height (y per row), both > 0.
    pub dx: f64,
    pub dy: f64,
    pub values: Vec<f64>,
    /// The raster's CRS; `None` means it is in the frame of whatever it is laid on.
    pub crs: Option<Crs>,
    /// Whether the file placed itself (GeoTIFF tags, an ASCII grid's corner), as
    /// opposed to having been given a place.
    pub georeferenced: bool,
}

impl Raster {
    /// A terrain-shaped grid as a raster (ASCII, PNG and raw layers).
    pub fn from_grid(g: &Grid, georeferenced: bool) -> Raster {
        Raster {
            rows: g.rows(),
            cols: g.cols(),
            origin: g.origin(),
            dx: g.cell_size(),
            dy: g.cell_size(),
            values: g.heights().to_vec(),
            crs: g.crs().cloned(),
            georeferenced,
        }
    }

    /// Whether the raster's pixels are exactly the cells of `g` (same shape, and
    /// the same origin and cell size to 1e-9 of a cell), so no resampling is needed.
    pub fn matches(&self, g: &Grid) -> bool {
        let s = g.cell_size();
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * s.max(1.0);
        let same_crs = match (&self.crs, g.crs()) {
            (Some(a), Some(b)) => a.proj == b.proj,
            _ => true,
        };
        self.rows == g.rows()
            && self.cols == g.cols()
            && same_crs
            && close(self.dx, s)
            && close(self.dy, s)
            && close(self.origin[0], g.origin()[0])
            && close(self.origin[1], g.origin()[1])
    }

    /// The fractional (row, col) of (x, y) in the raster's frame, if it lies on
    /// one of its pixels.
    fn locate(&self, x: f64, y: f64) -> Option<(f64, f64)> {
        let fc = (x - self.origin[0]) / self.dx;
        let fr = (y - self.origin[1]) / self.dy;
        let (rows, cols) = (self.rows as f64, self.cols as f64);
        (fc >= -0.5 && fr >= -0.5 && fc <= cols - 0.5 && fr <= rows - 0.5).then_some((fr, fc))
    }

    /// The value at (x, y) in the raster's frame, `None` off its pixels.
    pub fn sample(&self, x: f64, y: f64, method: Resample) -> Option<f64> {
        let (fr, fc) = self.locate(x, y)?;
        let at = |r: usize, c: usize| self.values[r * self.cols + c];
        // The pixel under the point. Missing there is missing either way: a blocked
        // pixel blocks all of its area, whatever its neighbours hold.
        let r = (fr.round().max(0.0) as usize).min(self.rows - 1);
        let c = (fc.round().max(0.0) as usize).min(self.cols - 1);
        let under = at(r, c);
        match method {
            _ if under.is_nan() => Some(f64::NAN),
            Resample::Nearest => Some(under),
            Resample::Bilinear => {
                let (r0, c0) = (fr.floor(), fc.floor());
                let (wy, wx) = (fr - r0, fc - c0);
                let clamp = |k: f64, n: usize| (k.max(0.0) as usize).min(n - 1);
                let (ra, rb) = (clamp(r0, self.rows), clamp(r0 + 1.0, self.rows));
                let (ca, cb) = (clamp(c0, self.cols), clamp(c0 + 1.0, self.cols));
                let mut sum = 0.0;
                let mut weight = 0.0;
                for (r, c, w) in [
                    (ra, ca, (1.0 - wy) * (1.0 - wx)),
                    (ra, cb, (1.0 - wy) * wx),
                    (rb, ca, wy * (1.0 - wx)),
                    (rb, cb, wy * wx),
                ] {
                    let v = at(r, c);
                    if w > 0.0 && !v.is_nan() {
                        sum += w * v;
                        weight += w;
                    }
                }
                // The pixel under the point is one of the four and carries weight.
                Some(sum / weight)
            }
        }
    }
}

/// What resampling did, for the layer's description.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WarpReport {
    /// Terrain cells whose centre fell on the raster's pixels.
    pub covered: usize,
}

/// The raster's value at every cell centre of `target` (row 0 = south), carried
/// into the raster's CRS when both have one and they differ. A raster with a CRS
/// cannot be laid on a terrain without one (there is nothing to transform into).
pub fn warp(
    src: &Raster,
    target: &Grid,
    method: Resample,
    outside: f64,
) -> Result<(Vec<f64>, WarpReport), ImportError> {
    let transform = match (target.crs(), &src.crs) {
        (Some(t), Some(s)) if t.proj != s.proj => Some(Between::new(t, s).map_err(|e| {
            ImportError::invalid(
                "crs",
                format!(
                    "cannot transform from the terrain's {} to the layer's {}: {}",
                    t.name, s.name, e.0
                ),
            )
        })?),
        (None, Some(s)) => {
            return Err(ImportError::invalid(
                "crs",
                format!(
                    "the layer is in {} but the terrain has no CRS, so the two cannot be aligned; upload the terrain with its crs, or the layer without one (it is then taken to be in the terrain's frame)",
                    s.name
                ),
            ));
        }
        _ => None,
    };
    let (rows, cols) = (target.rows(), target.cols());
    let mut out = vec![0.0; rows * cols];
    let covered = out
        .par_chunks_mut(cols)
        .enumerate()
        .map(|(r, row)| {
            let mut covered = 0usize;
            for (c, o) in row.iter_mut().enumerate() {
                let (x, y) = target.xy(r, c);
                let p = match &transform {
                    None => Some((x, y)),
                    Some(t) => t.apply(x, y).ok(),
                };
                let v = p
                    .filter(|(x, y)| x.is_finite() && y.is_finite())
                    .and_then(|(x, y)| src.sample(x, y, method));
                covered += usize::from(v.is_some());
                *o = v.unwrap_or(outside);
            }
            covered
        })
        .sum::<usize>();
    Ok((out, WarpReport { covered }))
}
