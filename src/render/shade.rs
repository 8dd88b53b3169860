//! How terrain cells are coloured: an elevation tint, a slope ramp or two slope
//! classes, each lit by a hillshade; and the colours the overlay uses.

use super::raster::Rgb;
use super::ticks;
use crate::terrain::Terrain;

/// Path colour (the thesis's red); tests look for exactly this value.
pub const PATH: Rgb = [255, 0, 0];
/// Start marker colour.
pub const START: Rgb = [0, 200, 0];
/// Goal marker colour.
pub const GOAL: Rgb = [0, 0, 255];
/// Cells with no height (or no normal).
pub const MISSING: Rgb = [40, 40, 40];
/// Slope the continuous slope ramp spans, degrees.
pub const SLOPE_RAMP_DEG: f64 = 45.0;

/// What the map's colours (and its colour bar) stand for.
#[derive(Debug, Clone, PartialEq)]
pub enum Shading {
    /// Height on a tint from `ticks[0]` (bottom of the bar) to the last tick, m.
    Elevation { ticks: Vec<f64> },
    /// Slope on a ramp from 0 to [`SLOPE_RAMP_DEG`], degrees.
    Slope,
    /// Traversable or not at this slope limit, degrees.
    Classes { limit: f64 },
}

impl Shading {
    /// Elevation shading whose bar brackets the terrain's heights.
    pub fn elevation(terrain: &Terrain) -> Self {
        let (lo, hi) = height_range(terrain);
        Shading::Elevation {
            ticks: ticks::bracketing(lo, hi, 6),
        }
    }

    /// The bar's bottom and top values.
    pub fn span(&self) -> (f64, f64) {
        match self {
            Shading::Elevation { ticks } => (ticks[0], ticks[ticks.len() - 1]),
            Shading::Slope => (0.0, SLOPE_RAMP_DEG),
            Shading::Classes { .. } => (0.0, 90.0),
        }
    }

    /// The bar's tick values.
    pub fn ticks(&self) -> Vec<f64> {
        match self {
            Shading::Elevation { ticks } => ticks.clone(),
            Shading::Slope => ticks::within(0.0, SLOPE_RAMP_DEG, 5.0),
            Shading::Classes { .. } => ticks::within(0.0, 90.0, 15.0),
        }
    }

    /// The colour of a value on the bar (before lighting).
    pub fn colour(&self, v: f64) -> Rgb {
        match self {
            Shading::Elevation { .. } => {
                let (lo, hi) = self.span();
                elevation_ramp((v - lo) / (hi - lo))
            }
            Shading::Slope => slope_ramp(v / SLOPE_RAMP_DEG),
            Shading::Classes { limit } => class_colour(v, *limit),
        }
    }

    /// The colour bar's caption, with its unit.
    pub fn caption(&self) -> String {
        match self {
            Shading::Elevation { .. } => "Elevation (m)".into(),
            Shading::Slope => "Slope (°)".into(),
            Shading::Classes { limit } => format!("Slope (°), limit {}°", ticks::short(*limit)),
        }
    }
}

/// Lowest and highest height present (NaN, NaN when every cell is missing).
pub fn height_range(terrain: &Terrain) -> (f64, f64) {
    terrain
        .grid
        .heights()
        .iter()
        .filter(|h| h.is_finite())
        .fold((f64::NAN, f64::NAN), |(lo, hi), &h| (lo.min(h), hi.max(h)))
}

/// Piecewise-linear colour through `stops` at `t` in [0, 1] (NaN as 0).
fn through(stops: &[Rgb], t: f64) -> Rgb {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) } * (stops.len() - 1) as f64;
    let i = (t.floor() as usize).min(stops.len() - 2);
    let f = t - i as f64;
    let (a, b) = (stops[i], stops[i + 1]);
    std::array::from_fn(|k| (a[k] as f64 + (b[k] as f64 - a[k] as f64) * f).round() as u8)
}

/// Slope ramp: pale sand (flat) through ochre to dark plum (steep). Chosen to
/// avoid the path/start/goal colours.
pub fn slope_ramp(t: f64) -> Rgb {
    through(
        &[[245, 238, 210], [222, 180, 90], [170, 90, 40], [90, 30, 80]],
        t,
    )
}

/// Elevation tint: slate (low) through olive and sand to near white (high); no
/// pure red, green or blue, so the overlay stands out.
pub fn elevation_ramp(t: f64) -> Rgb {
    through(
        &[
            [62, 76, 94],
            [112, 128, 112],
            [176, 168, 120],
            [214, 190, 150],
            [246, 240, 230],
        ],
        t,
    )
}

/// Two classes at a slope limit: traversable (pale) or not (grey-violet).
pub fn class_colour(slope: f64, limit: f64) -> Rgb {
    if slope <= limit {
        [235, 232, 215]
    } else {
        [130, 100, 150]
    }
}

/// How squarely a surface normal faces the sun: from the north-west, 45 degrees
/// up (the cartographic convention), as every map here lights the terrain.
pub fn sun(n: [f64; 3]) -> f64 {
    let light = [-0.5, 0.5, std::f64::consts::FRAC_1_SQRT_2];
    n[0] * light[0] + n[1] * light[1] + n[2] * light[2]
}

/// For each of `n` pixels, the cell index (of `cells`) under its centre.
pub fn sample_index(n: usize, cells: usize) -> Vec<usize> {
    (0..n)
        .map(|p| (((p as f64 + 0.5) * cells as f64 / n as f64) as usize).min(cells.max(1) - 1))
        .collect()
}

/// The map panel's pixels (`w` x `h`, RGB, top row first): each pixel the
/// colour of the cell under its centre, lit; row 0 of the grid (south) at the
/// bottom.
pub fn terrain_pixels(terrain: &Terrain, w: usize, h: usize, shading: &Shading) -> Vec<u8> {
    let g = &terrain.grid;
    let (rows, cols) = (g.rows(), g.cols());
    let mut out = vec![0u8; w * h * 3];
    if rows == 0 || cols == 0 {
        return out;
    }
    let col_of = sample_index(w, cols);
    let mut row_of = sample_index(h, rows);
    row_of.reverse();
    let heights = g.heights();
    for (py, &r) in row_of.iter().enumerate() {
        for (px, &c) in col_of.iter().enumerate() {
            let i = g.index(r, c);
            let n = terrain.layers.normal(i);
            let slope = crate::terrain::layers::slope_deg_of(n[2]);
            let value = match shading {
                Shading::Elevation { .. } => heights[i],
                _ => slope,
            };
            let colour = if slope.is_nan() || n[2].is_nan() || value.is_nan() {
                MISSING
            } else {
                let k = 0.45 + 0.55 * sun(n).max(0.0);
                shading
                    .colour(value)
                    .map(|v| (v as f64 * k).round().min(255.0) as u8)
            };
            let o = (py * w + px) * 3;
            out[o..o + 3].copy_from_slice(&colour);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramps_are_monotone_in_darkness_and_handle_nan() {
        let lum = |c: Rgb| c.iter().map(|&v| v as u32).sum::<u32>();
        assert!(lum(slope_ramp(0.0)) > lum(slope_ramp(0.5)));
        assert!(lum(slope_ramp(0.5)) > lum(slope_ramp(1.0)));
        assert_eq!(slope_ramp(f64::NAN), slope_ramp(0.0));
        assert_eq!(slope_ramp(7.0), slope_ramp(1.0));
        let steps: Vec<u32> = (0..=10)
            .map(|k| lum(elevation_ramp(k as f64 / 10.0)))
            .collect();
        assert!(steps.windows(2).all(|w| w[0] < w[1]), "{steps:?}");
    }
}
