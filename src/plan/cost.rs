//! The terrain's cost and validity, shared by every node type: which cells may be
//! entered (`cell_verdict`), the eight moves, `reference-v1`'s move cost and the
//! normal-z bound that makes the slope test one comparison in hot loops.

use crate::terrain::Terrain;
use crate::terrain::layers::slope_deg_of;

/// Why a cell may not be entered under the given limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CellVerdict {
    Ok,
    Missing,
    NoNormal,
    TooSteep { slope_deg: f64 },
}

/// Classifies one cell; the planner's passability is exactly `== Ok`.
pub fn cell_verdict(terrain: &Terrain, max_slope_deg: f64, index: usize) -> CellVerdict {
    if terrain.grid.heights()[index].is_nan() {
        return CellVerdict::Missing;
    }
    let slope = terrain.layers.slope_deg(index);
    if slope.is_nan() {
        CellVerdict::NoNormal
    } else if slope > max_slope_deg {
        CellVerdict::TooSteep { slope_deg: slope }
    } else {
        CellVerdict::Ok
    }
}

impl CellVerdict {
    /// A sentence fragment for error messages: "has slope 34.1 deg > max_slope_deg 30".
    pub fn describe(&self, max_slope_deg: f64) -> String {
        match self {
            CellVerdict::Ok => "is traversable".into(),
            CellVerdict::Missing => "has no height (missing, nodata or an obstacle)".into(),
            CellVerdict::NoNormal => {
                "has no surface normal (no neighbour with a height along x or y)".into()
            }
            CellVerdict::TooSteep { slope_deg } => {
                format!("has slope {slope_deg:.1} deg > max_slope_deg {max_slope_deg}")
            }
        }
    }
}

/// The eight moves of `reference-v1`: (dr, dc). The first four are straight.
pub(crate) const MOVES: [(isize, isize); 8] = [
    (0, 1),
    (1, 0),
    (0, -1),
    (-1, 0),
    (1, 1),
    (1, -1),
    (-1, 1),
    (-1, -1),
];

/// `reference-v1`'s cost of a move of squared horizontal length `d2` from `a` to `b`
/// (normal and height of each, [`crate::terrain::layers::normal_and_z`]): `sqrt(d^2 + dz^2) * (1 + k (1 - n_a.n_b))`.
/// Symmetric bit for bit: the reverse move squares `-dz` and multiplies the same
/// pairs (multiplication commutes exactly), summed in the same order.
#[inline(always)]
pub(crate) fn move_cost(d2: f64, k: f64, a: ([f64; 3], f64), b: ([f64; 3], f64)) -> f64 {
    let ((na, za), (nb, zb)) = (a, b);
    let dz = zb - za;
    let dot = na[0] * nb[0] + na[1] * nb[1] + na[2] * nb[2];
    (d2 + dz * dz).sqrt() * (1.0 + k * (1.0 - dot))
}

/// The smallest normal z whose slope passes: `nz >= min_normal_z(max)` holds exactly
/// when `acos(nz).to_degrees() <= max`, the cost model's test, because that slope is
/// a non-increasing function of nz (acos is monotone and correctly rounded, and so
/// is the scaling to degrees). Found by bisection over the bit patterns of [0, 1],
/// which order like the values; infinity when no slope passes.
pub(crate) fn min_normal_z(max_slope_deg: f64) -> f64 {
    let passes = |nz: f64| slope_deg_of(nz) <= max_slope_deg;
    if !passes(1.0) {
        return f64::INFINITY;
    }
    let (mut lo, mut hi) = (0u64, 1.0f64.to_bits());
    if passes(0.0) {
        return 0.0;
    }
    // Invariant: `lo` fails, `hi` passes.
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        if passes(f64::from_bits(mid)) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    f64::from_bits(hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn passes(nz: f64, max: f64) -> bool {
        nz.acos().to_degrees() <= max
    }

    /// Every nz within 5,000 representable values of the threshold, both sides.
    fn check_around(max: f64) {
        let t = min_normal_z(max);
        if t.is_infinite() {
            assert!(!passes(1.0, max), "max {max}: 1.0 passes but bound is inf");
            return;
        }
        let b = t.to_bits() as i64;
        for d in -5000i64..=5000 {
            let bits = b + d;
            if bits < 0 || bits > 1.0f64.to_bits() as i64 {
                continue;
            }
            let nz = f64::from_bits(bits as u64);
            assert_eq!(
                nz >= t,
                passes(nz, max),
                "max {max}, nz {nz:e}, bound {t:e}"
            );
        }
    }

    #[test]
    fn normal_z_bound_is_the_slope_test_at_the_edges() {
        for max in [
            0.0,
            1e-9,
            1.0,
            29.999_999_999,
            30.0,
            30.000_000_001,
            45.0,
            89.999,
            90.0,
            180.0,
            -1.0,
        ] {
            check_around(max);
        }
        assert_eq!(min_normal_z(-1.0), f64::INFINITY);
        assert_eq!(min_normal_z(90.0), 0.0);
        // A missing cell's NaN normal never passes.
        let nan_nz = [f64::NAN; 3][2];
        assert_eq!(nan_nz.partial_cmp(&min_normal_z(30.0)), None);
    }

    proptest! {
        /// Random limits and random normals: the bound and the slope test agree.
        #[test]
        fn normal_z_bound_is_the_slope_test(max in 0.0f64..90.0, nz in prop::collection::vec(0.0f64..=1.0, 64)) {
            let t = min_normal_z(max);
            for z in nz {
                prop_assert_eq!(z >= t, passes(z, max));
            }
            check_around(max);
        }
    }
}
