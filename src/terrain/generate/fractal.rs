//! Fractal (fBm) ground by diamond-square midpoint displacement.
//!
//! Diamond-square is O(cells), needs no FFT and no power-of-two padding (parents
//! outside the grid are simply left out of the average), so a 4096 x 4096 field
//! takes a fraction of a second and no memory beyond its own heights.
//!
//! Scaling is physical rather than per-grid: the RMS height difference between two
//! points `d` metres apart is about `amplitude_m * (d / scale_m)^H`, with the Hurst
//! exponent `H = -log2(roughness)`. A grid of the same cell size therefore has the
//! same slope statistics whatever its extent, which is what lets one default give
//! rover-scale ground both on a 100 x 100 test grid and on a 4096 x 4096 one.
//!
//! Randomness is ChaCha8 with one stream per (level, step, row), so the field is
//! the same for a seed whatever the number of threads.

use super::layer::{GenerateError, Geometry, Layer, param, positive, within};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{RngCore, SeedableRng};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// Defaults chosen for Mars-like ground at rover scale (half-metre cells): RMS
/// slopes of a few degrees, with most (about 85 %) of the cells under 30 degrees.
const DEFAULT_AMPLITUDE_M: f64 = 1.6;
const DEFAULT_SCALE_M: f64 = 10.0;
const DEFAULT_ROUGHNESS: f64 = 0.6;

/// Stream salt, so that a fractal and a crater field with the same seed differ.
const SALT: u64 = 0x6672_6163_7461_6c00; // "fractal\0"

/// fBm ground.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FractalParams {
    /// Random seed (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// RMS height difference, metres, between points `scale_m` apart (default 1.6).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub amplitude_m: Option<f64>,
    /// Horizontal distance at which `amplitude_m` holds, metres (default 10).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale_m: Option<f64>,
    /// How much the displacement shrinks each time the scale halves, in (0, 1]:
    /// 0.5 is smooth (H = 1), 0.7 about Brownian (H = 0.5), 1 very rough (H = 0)
    /// (default 0.6, H = 0.74).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub roughness: Option<f64>,
}

struct Fractal {
    seed: u64,
    amplitude: f64,
    scale: f64,
    hurst: f64,
}

impl FractalParams {
    pub(super) fn resolve(&self, _: &Geometry) -> Result<Box<dyn Layer>, GenerateError> {
        let roughness = self.roughness.unwrap_or(DEFAULT_ROUGHNESS);
        if !(roughness > 0.0 && roughness <= 1.0) {
            return Err(param(
                "roughness",
                format!("must lie in 0 < roughness <= 1 (got {roughness})"),
            ));
        }
        let amplitude = within(
            "amplitude_m",
            self.amplitude_m.unwrap_or(DEFAULT_AMPLITUDE_M),
            0.0,
            1e6,
        )?;
        Ok(Box::new(Fractal {
            seed: self.seed.unwrap_or(0),
            amplitude,
            scale: positive("scale_m", self.scale_m.unwrap_or(DEFAULT_SCALE_M))?,
            hurst: -roughness.log2(),
        }))
    }
}

/// An approximately standard-normal deviate from one 64-bit draw: the sum of four
/// 16-bit uniforms (Irwin-Hall), rescaled to unit variance. Its tails stop at
/// 3.46 sigma, which suits terrain (no isolated spikes) and costs no logarithm.
#[inline]
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let b = rng.next_u64();
    let sum: u64 = (b & 0xffff) + ((b >> 16) & 0xffff) + ((b >> 32) & 0xffff) + (b >> 48);
    // Each term is uniform on {0..65535}: mean 2 * 65535, variance 4 * (65536^2 - 1) / 12.
    const MEAN: f64 = 2.0 * 65535.0;
    const SD: f64 = 37_837.226_7; // sqrt(4 * (65536^2 - 1) / 12)
    (sum as f64 - MEAN) / SD
}

impl Fractal {
    /// RMS height difference between points `d` metres apart.
    fn sigma(&self, d: f64) -> f64 {
        self.amplitude * (d / self.scale).powf(self.hurst)
    }

    fn rng(&self, level: u32, kind: u64, row: usize) -> ChaCha8Rng {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed ^ SALT);
        rng.set_stream((u64::from(level) << 34) | (kind << 32) | row as u64);
        rng
    }

    /// Computes the field (mean zero) on the geometry.
    fn field(&self, g: &Geometry) -> Vec<f64> {
        let (rows, cols, s) = (g.rows, g.cols, g.cell_size);
        let mut f = vec![0.0; rows * cols];
        let n = rows.max(cols) - 1;
        let mut step = 1usize;
        while step * 2 <= n {
            step *= 2;
        }
        // Coarse lattice: independent values whose neighbours differ by sigma(step).
        let sd = self.sigma(step as f64 * s) / std::f64::consts::SQRT_2;
        f.par_chunks_mut(cols)
            .enumerate()
            .filter(|(r, _)| r % step == 0)
            .for_each(|(r, row)| {
                let mut rng = self.rng(0, 0, r);
                for c in (0..cols).step_by(step) {
                    row[c] = sd * normal(&mut rng);
                }
            });
        // Midpoint displacement adds the variance the average of the parents lacks:
        // for fBm, sigma(d)^2 (1 - 2^(2H - 2)) at parent distance d.
        let shrink = (1.0 - 2f64.powf(2.0 * self.hurst - 2.0)).max(0.0).sqrt();
        let mut half = step / 2;
        let mut level = 1u32;
        while half >= 1 {
            let sp = 2 * half;
            let at = |f: &[f64], r: isize, c: isize| -> Option<f64> {
                (r >= 0 && c >= 0 && (r as usize) < rows && (c as usize) < cols)
                    .then(|| f[r as usize * cols + c as usize])
            };
            let h = half as isize;
            // Diamond step: centres of squares, from their four corners.
            let sd_d = self.sigma(half as f64 * s * std::f64::consts::SQRT_2) * shrink;
            let updates: Vec<(usize, Vec<f64>)> = (half..rows)
                .step_by(sp)
                .collect::<Vec<_>>()
                .into_par_iter()
                .map(|r| {
                    let mut rng = self.rng(level, 0, r);
                    let ri = r as isize;
                    let vals = (half..cols)
                        .step_by(sp)
                        .map(|c| {
                            let ci = c as isize;
                            mean_of([
                                at(&f, ri - h, ci - h),
                                at(&f, ri - h, ci + h),
                                at(&f, ri + h, ci - h),
                                at(&f, ri + h, ci + h),
                            ]) + sd_d * normal(&mut rng)
                        })
                        .collect();
                    (r, vals)
                })
                .collect();
            for (r, vals) in updates {
                for (k, v) in vals.into_iter().enumerate() {
                    f[r * cols + half + k * sp] = v;
                }
            }
            // Square step: edge midpoints, from the two corners and two centres.
            let sd_s = self.sigma(half as f64 * s) * shrink;
            let updates: Vec<(usize, usize, Vec<f64>)> = (0..rows)
                .step_by(half)
                .collect::<Vec<_>>()
                .into_par_iter()
                .map(|r| {
                    let first = if r % sp == 0 { half } else { 0 };
                    let mut rng = self.rng(level, 1, r);
                    let ri = r as isize;
                    let vals = (first..cols)
                        .step_by(sp)
                        .map(|c| {
                            let ci = c as isize;
                            mean_of([
                                at(&f, ri - h, ci),
                                at(&f, ri + h, ci),
                                at(&f, ri, ci - h),
                                at(&f, ri, ci + h),
                            ]) + sd_s * normal(&mut rng)
                        })
                        .collect();
                    (r, first, vals)
                })
                .collect();
            for (r, first, vals) in updates {
                for (k, v) in vals.into_iter().enumerate() {
                    f[r * cols + first + k * sp] = v;
                }
            }
            half /= 2;
            level += 1;
        }
        // Row sums in row order: a parallel `sum` would depend on the thread count.
        let row_sums: Vec<f64> = f.par_chunks(cols).map(|r| r.iter().sum()).collect();
        let mean = row_sums.iter().sum::<f64>() / f.len() as f64;
        f.par_iter_mut().for_each(|v| *v -= mean);
        f
    }
}

/// Mean of the parents that lie on the grid (at least one always does).
#[inline]
fn mean_of(vals: [Option<f64>; 4]) -> f64 {
    let (mut sum, mut n) = (0.0, 0u32);
    for v in vals.into_iter().flatten() {
        sum += v;
        n += 1;
    }
    if n == 0 { 0.0 } else { sum / f64::from(n) }
}

impl Layer for Fractal {
    fn add_to(&self, g: &Geometry, z: &mut [f64]) {
        let f = self.field(g);
        z.par_iter_mut()
            .zip(f.par_iter())
            .for_each(|(z, f)| *z += f);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field(rows: usize, cols: usize, s: f64, p: FractalParams) -> Vec<f64> {
        let g = Geometry {
            rows,
            cols,
            cell_size: s,
            origin: [0.0, 0.0],
        };
        let mut z = vec![0.0; rows * cols];
        p.resolve(&g).unwrap().add_to(&g, &mut z);
        z
    }

    #[test]
    fn normal_deviates_have_unit_variance() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|_| normal(&mut rng)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.01, "{mean}");
        assert!((var - 1.0).abs() < 0.02, "{var}");
    }

    #[test]
    fn rms_difference_at_the_scale_is_about_the_amplitude() {
        // 0.5 m cells, 10 m = 20 cells: measure horizontal and vertical pairs.
        let (n, s) = (257, 0.5);
        let mut sum = 0.0;
        let mut count = 0usize;
        for seed in 0..4 {
            let z = field(
                n,
                n,
                s,
                FractalParams {
                    seed: Some(seed),
                    amplitude_m: Some(2.0),
                    ..FractalParams::default()
                },
            );
            for r in 0..n - 20 {
                for c in 0..n - 20 {
                    let a = z[r * n + c];
                    sum += (z[r * n + c + 20] - a).powi(2) + (z[(r + 20) * n + c] - a).powi(2);
                    count += 2;
                }
            }
        }
        let rms = (sum / count as f64).sqrt();
        assert!(
            (1.4..2.8).contains(&rms),
            "rms difference at 10 m = {rms}, expected about 2"
        );
    }

    #[test]
    fn every_cell_is_filled_on_odd_shapes_and_threads_do_not_matter() {
        for (rows, cols) in [(2, 2), (2, 37), (37, 2), (33, 33), (100, 61)] {
            let z = field(
                rows,
                cols,
                1.0,
                FractalParams {
                    seed: Some(3),
                    ..FractalParams::default()
                },
            );
            assert!(z.iter().all(|v| v.is_finite()));
            // Mean zero, and not constant.
            assert!(z.iter().sum::<f64>().abs() < 1e-9 * z.len() as f64);
            assert!(z.iter().any(|v| (v - z[0]).abs() > 1e-6), "{rows}x{cols}");
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let one = pool.install(|| field(65, 65, 1.0, FractalParams::default()));
        assert_eq!(one, field(65, 65, 1.0, FractalParams::default()));
    }
}
