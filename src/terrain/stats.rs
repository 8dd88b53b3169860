//! Summary statistics of a terrain, computed once when it is stored, so that
//! describing a terrain costs nothing however large it is.

use super::content::Terrain;
use super::layers::{Limits, Traversability};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// Width of a slope histogram bin, degrees.
pub const SLOPE_BIN_DEG: f64 = 5.0;
/// Bins from 0 to 90 degrees.
pub const SLOPE_BINS: usize = 18;

/// The area the cell centres span, metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Extent {
    /// Smallest cell-centre x (column 0), m.
    pub x_min: f64,
    /// Largest cell-centre x (last column), m.
    pub x_max: f64,
    /// Smallest cell-centre y (row 0), m.
    pub y_min: f64,
    /// Largest cell-centre y (last row), m.
    pub y_max: f64,
    /// `x_max - x_min`, m.
    pub width_m: f64,
    /// `y_max - y_min`, m (a horizontal size, not an elevation).
    pub height_m: f64,
}

/// Cells per slope band: `counts[i]` holds slopes in
/// `[i * bin_deg, (i + 1) * bin_deg)`, the last bin also 90; `undefined` counts
/// cells with a height but no slope.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SlopeHistogram {
    /// Width of one bin, deg (5).
    pub bin_deg: f64,
    /// Cells per bin, from 0 deg up (18 bins to 90 deg); `counts[i]` holds slopes in
    /// `[i * bin_deg, (i + 1) * bin_deg)`.
    pub counts: Vec<usize>,
    /// Cells with a height but no slope (no neighbour along x or y).
    pub undefined: usize,
}

/// What `GET /v1/terrains/{id}` reports besides the size.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct TerrainStats {
    /// The area the cell centres span, m.
    pub extent: Extent,
    /// Lowest height present, m (absent when every cell is missing).
    pub height_min: Option<f64>,
    /// Highest height present, m (absent when every cell is missing).
    pub height_max: Option<f64>,
    /// Mean of the heights present, m (absent when every cell is missing).
    pub height_mean: Option<f64>,
    /// Cells without a height (nodata or obstacles).
    pub nodata_count: usize,
    /// Cells per 5 deg slope band.
    pub slope_histogram: SlopeHistogram,
    /// Largest step between neighbours, metres.
    pub step_max_m: Option<f64>,
    /// Mean roughness over the cells that have one, metres.
    pub roughness_mean_m: Option<f64>,
    /// Side of the roughness window, cells.
    pub roughness_window: usize,
    /// Cells a rover may enter at the default limits (slope <= 30 degrees).
    pub traversability: Traversability,
}

#[derive(Clone, Copy)]
struct Acc {
    lo: f64,
    hi: f64,
    sum: f64,
    n: usize,
    bins: [usize; SLOPE_BINS],
    undefined: usize,
    step_max: f64,
    rough_sum: f64,
    rough_n: usize,
}

impl Acc {
    fn new() -> Self {
        Self {
            lo: f64::INFINITY,
            hi: f64::NEG_INFINITY,
            sum: 0.0,
            n: 0,
            bins: [0; SLOPE_BINS],
            undefined: 0,
            step_max: f64::NEG_INFINITY,
            rough_sum: 0.0,
            rough_n: 0,
        }
    }
    fn merge(mut self, o: Self) -> Self {
        self.lo = self.lo.min(o.lo);
        self.hi = self.hi.max(o.hi);
        self.sum += o.sum;
        self.n += o.n;
        for (a, b) in self.bins.iter_mut().zip(o.bins) {
            *a += b;
        }
        self.undefined += o.undefined;
        self.step_max = self.step_max.max(o.step_max);
        self.rough_sum += o.rough_sum;
        self.rough_n += o.rough_n;
        self
    }
}

impl TerrainStats {
    pub fn compute(t: &Terrain) -> Self {
        let g = &t.grid;
        let l = &t.layers;
        let z = g.heights();
        let (step, rough) = (l.step_m(g), l.roughness_m(g));
        let acc = (0..g.len())
            .into_par_iter()
            .fold(Acc::new, |mut a, i| {
                let h = z[i];
                if h.is_nan() {
                    return a;
                }
                a.lo = a.lo.min(h);
                a.hi = a.hi.max(h);
                a.sum += h;
                a.n += 1;
                let s = l.slope_deg(i);
                if s.is_nan() {
                    a.undefined += 1;
                } else {
                    let b = ((s / SLOPE_BIN_DEG) as usize).min(SLOPE_BINS - 1);
                    a.bins[b] += 1;
                }
                let st = f64::from(step[i]);
                if st > a.step_max {
                    a.step_max = st;
                }
                let ro = rough[i];
                if !ro.is_nan() {
                    a.rough_sum += f64::from(ro);
                    a.rough_n += 1;
                }
                a
            })
            .reduce(Acc::new, Acc::merge);
        let [x0, y0] = g.origin();
        let (w, h) = (
            (g.cols() - 1) as f64 * g.cell_size(),
            (g.rows() - 1) as f64 * g.cell_size(),
        );
        Self {
            extent: Extent {
                x_min: x0,
                x_max: x0 + w,
                y_min: y0,
                y_max: y0 + h,
                width_m: w,
                height_m: h,
            },
            height_min: (acc.n > 0).then_some(acc.lo),
            height_max: (acc.n > 0).then_some(acc.hi),
            height_mean: (acc.n > 0).then(|| acc.sum / acc.n as f64),
            nodata_count: g.len() - acc.n,
            slope_histogram: SlopeHistogram {
                bin_deg: SLOPE_BIN_DEG,
                counts: acc.bins.to_vec(),
                undefined: acc.undefined,
            },
            step_max_m: acc.step_max.is_finite().then_some(acc.step_max),
            roughness_mean_m: (acc.rough_n > 0).then(|| acc.rough_sum / acc.rough_n as f64),
            roughness_window: l.roughness_window,
            traversability: l.traversability(g, &Limits::default()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::grid::Grid;

    #[test]
    fn a_tilted_plane_with_a_hole_has_the_expected_summary() {
        // z = tan(22 deg) x on 4 x 5 cells of 2 m at (10, 20); one hole.
        let t20 = 22f64.to_radians().tan();
        let mut g = Grid::from_fn(4, 5, 2.0, [10.0, 20.0], |x, _| t20 * (x - 10.0)).unwrap();
        g.set_missing(g.index(3, 4));
        let s = TerrainStats::compute(&Terrain::new(g));
        assert_eq!(s.extent.x_min, 10.0);
        assert_eq!(s.extent.x_max, 18.0);
        assert_eq!(s.extent.height_m, 6.0);
        assert_eq!(s.nodata_count, 1);
        assert_eq!(s.height_min, Some(0.0));
        assert!((s.height_max.unwrap() - 8.0 * t20).abs() < 1e-12);
        // Heights 0, 2t, 4t, 6t, 8t per row; the hole removes one 8t.
        let mean = (4.0 * 20.0 * t20 - 8.0 * t20) / 19.0;
        assert!((s.height_mean.unwrap() - mean).abs() < 1e-12);
        // Every cell with a height is at 22 degrees: bin 4 ([20, 25)).
        let mut counts = vec![0; SLOPE_BINS];
        counts[4] = 19;
        assert_eq!(s.slope_histogram.counts, counts);
        assert_eq!(s.traversability.traversable, 19);
        assert_eq!(s.traversability.share, 19.0 / 20.0);
    }
}
