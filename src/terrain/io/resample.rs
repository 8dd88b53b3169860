//! Resampling onto square cells, for files whose pixels are not square.

use super::error::{ImportError, shape};

/// How heights are taken at the centres of resampled cells.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum Resample {
    /// The nearest source sample.
    Nearest,
    /// Bilinear between the four surrounding samples; missing if any of them is.
    Bilinear,
}

impl Resample {
    pub(super) fn parse(v: &str) -> Option<Resample> {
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
