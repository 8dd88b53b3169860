//! Partial extensions: an extension that breaks a limit part way keeps its valid
//! part, as OMPL's "extend" does, instead of being refused whole.
//!
//! Validity along an edge is not monotone in its length (the height limit compares
//! points one window apart, so a shorter edge is checked differently near its
//! end), so there is no exact "last valid state" to compute; the part kept is found
//! by bisection on the fraction of the edge, each candidate traced by the same
//! check as any edge. So a kept part is always a valid edge, and the result depends
//! only on the inputs (deterministic).

use super::validity::{Reject, Trace};

/// The shortest part worth keeping, in cells: shorter ones add nodes that hardly
/// extend the tree.
pub const MIN_PART_CELLS: f64 = 1.0;
/// The bisection stops when the bracket is shorter than this, in cells.
pub const RESOLUTION_CELLS: f64 = 0.5;

/// The edge of length `len` whose prefix of fraction `t` is checked by `check(t)`,
/// already refused whole (`t = 1`) for `reason`: the largest valid fraction the
/// bisection finds and its trace, or `reason` when no part of at least
/// [`MIN_PART_CELLS`] is valid.
pub fn partial<T>(
    len: f64,
    cell: f64,
    reason: Reject,
    mut check: impl FnMut(f64) -> Result<T, Reject>,
) -> Result<(f64, T), Reject> {
    let min = MIN_PART_CELLS * cell;
    // A turn limit does not depend on how far the edge goes.
    if len < 2.0 * min || reason == Reject::Turn {
        return Err(reason);
    }
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    let mut best: Option<(f64, T)> = None;
    while (hi - lo) * len > RESOLUTION_CELLS * cell {
        let mid = 0.5 * (lo + hi);
        if mid * len < min {
            break;
        }
        match check(mid) {
            Ok(t) => {
                lo = mid;
                best = Some((mid, t));
            }
            Err(_) => hi = mid,
        }
    }
    best.ok_or(reason)
}

/// The point at fraction `t` of the segment `a -> b`.
#[inline]
pub fn lerp(a: [f64; 2], b: [f64; 2], t: f64) -> [f64; 2] {
    [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
}

/// A straight partial extension from `a` toward `b` on `segment` (the field's
/// check): the end point kept and the edge's trace.
pub fn straight(
    a: [f64; 2],
    b: [f64; 2],
    cell: f64,
    reason: Reject,
    segment: impl Fn([f64; 2], [f64; 2]) -> Result<Trace, Reject>,
) -> Result<([f64; 2], Trace), Reject> {
    let len = super::run::dist(a, b);
    partial(len, cell, reason, |t| segment(a, lerp(a, b, t))).map(|(t, tr)| (lerp(a, b, t), tr))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_the_valid_prefix_to_the_resolution() {
        // Valid up to 7.3 m of a 10 m edge, cell 0.5.
        let r = partial(10.0, 0.5, Reject::Slope, |t| {
            if t * 10.0 <= 7.3 {
                Ok(t)
            } else {
                Err(Reject::Slope)
            }
        })
        .unwrap();
        assert!(r.0 * 10.0 <= 7.3 && r.0 * 10.0 > 7.3 - 0.25, "{r:?}");
        assert_eq!(r.0, r.1);
    }

    #[test]
    fn refuses_parts_shorter_than_a_cell_and_turns() {
        let fail = |_t: f64| Err::<(), _>(Reject::Missing);
        assert_eq!(
            partial(10.0, 0.5, Reject::Missing, fail).unwrap_err(),
            Reject::Missing
        );
        let short = |t: f64| {
            if t * 10.0 < 0.4 {
                Ok(())
            } else {
                Err(Reject::Slope)
            }
        };
        assert_eq!(
            partial(10.0, 0.5, Reject::Slope, short).unwrap_err(),
            Reject::Slope
        );
        assert_eq!(
            partial(10.0, 0.5, Reject::Turn, |_| Ok(())).unwrap_err(),
            Reject::Turn
        );
        // An edge under two cells is not split.
        assert!(partial(0.9, 0.5, Reject::Slope, |_| Ok(())).is_err());
    }
}
