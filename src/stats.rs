//! Order statistics of a sample, shared by the layer that computes a benchmark's
//! summary (`jobs`) and the one that draws it (`render`), so the numbers in the
//! JSON and the boxes in the figure are one computation.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// The `p` quantile (0 <= p <= 1) of `sorted` (ascending, finite, not empty) by
/// linear interpolation between order statistics: at position `h = (n - 1) p`,
/// `x[floor h] + (h - floor h) (x[floor h + 1] - x[floor h])`. This is Hyndman and
/// Fan's definition 7, the default of numpy's `quantile`, R's `quantile` and
/// Excel's `PERCENTILE.INC`.
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    let h = (sorted.len() - 1) as f64 * p.clamp(0.0, 1.0);
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(sorted.len() - 1);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

/// Five-number summary and mean of a sample; quartiles by [`quantile`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Spread {
    /// Smallest value.
    pub min: f64,
    /// First quartile (linear interpolation, numpy's default).
    pub q1: f64,
    /// Median.
    pub median: f64,
    /// Third quartile.
    pub q3: f64,
    /// Largest value.
    pub max: f64,
    /// Arithmetic mean.
    pub mean: f64,
}

impl Spread {
    /// The spread of the finite values among `values`; `None` when there are none.
    pub fn of(values: impl IntoIterator<Item = f64>) -> Option<Self> {
        let mut v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        Some(Self {
            min: v[0],
            q1: quantile(&v, 0.25),
            median: quantile(&v, 0.5),
            q3: quantile(&v, 0.75),
            max: v[v.len() - 1],
            mean: v.iter().sum::<f64>() / v.len() as f64,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Worked by hand from the definition: n = 5, so h = 4 p.
    #[test]
    fn quartiles_interpolate_between_order_statistics() {
        // Sorted: 1 2 4 7 11. q1: h = 1 -> 2. median: h = 2 -> 4. q3: h = 3 -> 7.
        let s = Spread::of([7.0, 1.0, 11.0, 2.0, 4.0]).unwrap();
        assert_eq!(
            (s.min, s.q1, s.median, s.q3, s.max),
            (1.0, 2.0, 4.0, 7.0, 11.0)
        );
        assert_eq!(s.mean, 5.0);
        // n = 4: h = 3 p. Sorted 10 20 30 50. q1: h = 0.75 -> 10 + 0.75 * 10 = 17.5;
        // median: h = 1.5 -> 25; q3: h = 2.25 -> 30 + 0.25 * 20 = 35.
        let s = Spread::of([50.0, 10.0, 30.0, 20.0]).unwrap();
        assert_eq!((s.q1, s.median, s.q3), (17.5, 25.0, 35.0));
        // One value is every quantile; no finite value is no spread.
        let s = Spread::of([3.5]).unwrap();
        assert_eq!(
            (s.min, s.q1, s.median, s.q3, s.max),
            (3.5, 3.5, 3.5, 3.5, 3.5)
        );
        assert_eq!(Spread::of([f64::NAN]), None);
        assert_eq!(Spread::of(std::iter::empty()), None);
    }
}
