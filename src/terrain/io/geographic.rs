//! Degree grids (EPSG:4326 SRTM, Copernicus GLO-30, planetary lon/lat DTMs) onto
//! metres, so slopes, costs and lengths are true.
//!
//! The grid is resampled onto a local transverse Mercator centred on the DEM, with
//! scale 1 on its central meridian, on the source's own ellipsoid and datum. Why
//! this rather than UTM or per-row spacing: every planner assumes square cells of
//! one size in metres, which per-row spacing breaks; UTM's scale is 0.9996 on its
//! central meridian and up to 1.001 at zone edges, so its metres are not ground
//! metres; a local TM's scale error is about x^2 / 2R^2, under 1e-4 within 90 km of
//! the centre, for any DEM anywhere (UTM zones and polar caps alike). The new
//! terrain's CRS is that TM (reported with its PROJ string); lon/lat locations and
//! GeoJSON go through it, so callers never see the difference.

use super::error::{ImportError, positive_cell_size, shape};
use super::resample::Resample;
use crate::terrain::crs::{Between, Crs};
use crate::terrain::grid::Grid;
use rayon::prelude::*;

/// A grid whose axes are degrees, as a file holds it, row 0 = south.
#[derive(Debug, Clone, Copy)]
pub struct DegreeRaster<'a> {
    pub rows: usize,
    pub cols: usize,
    /// Longitude and latitude of the centre of the south-west cell, degrees.
    pub lon0: f64,
    pub lat0: f64,
    /// Degrees per column and per row (both > 0).
    pub dlon: f64,
    pub dlat: f64,
    pub heights: &'a [f64],
    pub crs: &'a Crs,
}

/// The source CRS's datum and ellipsoid words, for a TM on the same datum.
fn datum_words(proj: &str) -> String {
    const KEEP: [&str; 9] = [
        "+datum=",
        "+ellps=",
        "+towgs84=",
        "+a=",
        "+b=",
        "+R=",
        "+rf=",
        "+f=",
        "+pm=",
    ];
    proj.split_whitespace()
        .filter(|w| KEEP.iter().any(|k| w.starts_with(k)))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Height at a fractional (row, col) of the source; NaN outside it or where a
/// weighted neighbour is missing.
fn sample(r: &DegreeRaster, fr: f64, fc: f64, method: Resample) -> f64 {
    let (rows, cols) = (r.rows, r.cols);
    let eps = 1e-9;
    if !(fr >= -eps && fc >= -eps && fr <= (rows - 1) as f64 + eps && fc <= (cols - 1) as f64 + eps)
    {
        return f64::NAN;
    }
    let (fr, fc) = (
        fr.clamp(0.0, (rows - 1) as f64),
        fc.clamp(0.0, (cols - 1) as f64),
    );
    let z = |i: usize, j: usize| r.heights[i * cols + j];
    match method {
        Resample::Nearest => z(fr.round() as usize, fc.round() as usize),
        Resample::Bilinear => {
            let i = (fr.floor() as usize).min(rows.saturating_sub(2));
            let j = (fc.floor() as usize).min(cols.saturating_sub(2));
            let (wy, wx) = (fr - i as f64, fc - j as f64);
            let (i1, j1) = ((i + 1).min(rows - 1), (j + 1).min(cols - 1));
            [
                (i, j, (1.0 - wy) * (1.0 - wx)),
                (i, j1, (1.0 - wy) * wx),
                (i1, j, wy * (1.0 - wx)),
                (i1, j1, wy * wx),
            ]
            .iter()
            .filter(|c| c.2 > 0.0)
            .map(|&(a, b, w)| w * z(a, b))
            .sum()
        }
    }
}

/// Resamples a degree grid onto square cells of `cell_size` metres (default: the
/// smaller ground side of a source pixel at the centre) in a local transverse
/// Mercator; the grid's CRS is that TM. Cells outside the source are missing.
pub fn to_metric(
    r: DegreeRaster,
    cell_size: Option<f64>,
    method: Resample,
    max_cells: usize,
) -> Result<Grid, ImportError> {
    let bad = |m: String| ImportError::invalid("crs", m);
    if !(r.dlon > 0.0 && r.dlat > 0.0) {
        return Err(bad(format!(
            "degree pixels must be positive (got {} x {})",
            r.dlon, r.dlat
        )));
    }
    let lon_c = r.lon0 + r.dlon * (r.cols - 1) as f64 / 2.0;
    let lat_c = r.lat0 + r.dlat * (r.rows - 1) as f64 / 2.0;
    let lat_n = r.lat0 + r.dlat * (r.rows - 1) as f64;
    if !(r.lat0 >= -90.0 && lat_n <= 90.0) {
        return Err(bad(format!(
            "the grid spans latitudes {} to {lat_n}, beyond the poles: is the CRS right?",
            r.lat0
        )));
    }
    let proj = format!(
        "+proj=tmerc +lat_0={lat_c} +lon_0={lon_c} +k=1 +x_0=0 +y_0=0 {} +units=m +no_defs",
        datum_words(&r.crs.proj)
    );
    let name = format!(
        "Local transverse Mercator at {lat_c:.6}, {lon_c:.6} (from {})",
        r.crs.name
    );
    let mut local = Crs::from_proj(&proj, Some(&name), None, None).map_err(|e| bad(e.0))?;
    local.body = r.crs.body.clone();
    let to_local = Between::new(r.crs, &local).map_err(|e| bad(e.0))?;
    let to_source = Between::new(&local, r.crs).map_err(|e| bad(e.0))?;
    // The source's cell-centre hull, sampled along its edges, bounds the new grid.
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    let steps = 64;
    for k in 0..=steps {
        let t = k as f64 / steps as f64;
        let lon = r.lon0 + t * r.dlon * (r.cols - 1) as f64;
        let lat = r.lat0 + t * r.dlat * (r.rows - 1) as f64;
        let lon_e = r.lon0 + r.dlon * (r.cols - 1) as f64;
        for (a, b) in [(lon, r.lat0), (lon, lat_n), (r.lon0, lat), (lon_e, lat)] {
            let (x, y) = to_local.apply(a, b).map_err(|e| bad(e.0))?;
            lo = [lo[0].min(x), lo[1].min(y)];
            hi = [hi[0].max(x), hi[1].max(y)];
        }
    }
    let s = match cell_size {
        Some(s) => positive_cell_size("cell_size", s)?,
        None => {
            let (x1, _) = to_local
                .apply(lon_c + r.dlon / 2.0, lat_c)
                .map_err(|e| bad(e.0))?;
            let (x0, _) = to_local
                .apply(lon_c - r.dlon / 2.0, lat_c)
                .map_err(|e| bad(e.0))?;
            let (_, y1) = to_local
                .apply(lon_c, lat_c + r.dlat / 2.0)
                .map_err(|e| bad(e.0))?;
            let (_, y0) = to_local
                .apply(lon_c, lat_c - r.dlat / 2.0)
                .map_err(|e| bad(e.0))?;
            (x1 - x0).abs().min((y1 - y0).abs())
        }
    };
    let count = |span: f64| (span / s + 1e-9).floor() as usize + 1;
    let (rows, cols) = (count(hi[1] - lo[1]), count(hi[0] - lo[0]));
    shape("cell_size", rows, cols, max_cells)?;
    let origin = [lo[0], lo[1]];
    let mut z = vec![f64::NAN; rows * cols];
    z.par_chunks_mut(cols).enumerate().for_each_init(
        || to_source.clone(),
        |t, (row, out)| {
            let y = origin[1] + row as f64 * s;
            for (c, o) in out.iter_mut().enumerate() {
                let x = origin[0] + c as f64 * s;
                if let Ok((lon, lat)) = t.apply(x, y) {
                    let fr = (lat - r.lat0) / r.dlat;
                    let fc = (lon - r.lon0) / r.dlon;
                    *o = sample(&r, fr, fc, method);
                }
            }
        },
    );
    super::error::grid(rows, cols, s, origin, z).map(|g| g.with_crs(Some(local)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_degree_grid_becomes_metres_near_the_ground_size() {
        // 1-arcsecond cells at 60 N: about 30.9 m north-south, 15.5 m east-west.
        let (rows, cols) = (40, 40);
        let d = 1.0 / 3600.0;
        let heights: Vec<f64> = (0..rows * cols).map(|i| (i / cols) as f64).collect();
        let crs = Crs::parse("EPSG:4326").unwrap();
        let raster = DegreeRaster {
            rows,
            cols,
            lon0: 10.0,
            lat0: 60.0,
            dlon: d,
            dlat: d,
            heights: &heights,
            crs: &crs,
        };
        let g = to_metric(raster, None, Resample::Bilinear, 1_000_000).unwrap();
        assert!((g.cell_size() - 15.5).abs() < 0.1, "{}", g.cell_size());
        assert!(g.crs().unwrap().proj.contains("+proj=tmerc"));
        // 39 arcsec of latitude ~ 1205 m: ~78 rows of 15.5 m.
        assert!((75..=80).contains(&g.rows()), "{}", g.rows());
        let e = to_metric(raster, Some(0.01), Resample::Bilinear, 1_000_000).unwrap_err();
        assert_eq!(e.error.field, "cell_size");
    }
}
