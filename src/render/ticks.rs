//! "Nice" tick values (1, 2 or 5 times a power of ten) for axes and colour bars.

/// A step of 1, 2, 2.5 or 5 times a power of ten giving about `target` intervals
/// over `span` (positive and finite; 1 otherwise).
pub fn nice_step(span: f64, target: usize) -> f64 {
    if !(span.is_finite() && span > 0.0) {
        return 1.0;
    }
    let raw = span / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let f = raw / mag;
    let m = if f <= 1.0 {
        1.0
    } else if f <= 2.0 {
        2.0
    } else if f <= 2.5 {
        2.5
    } else if f <= 5.0 {
        5.0
    } else {
        10.0
    };
    m * mag
}

/// Ticks that bracket `[lo, hi]`: multiples of a nice step from the last one at
/// or below `lo` to the first at or above `hi`, so the first and last ticks lie
/// within one step outside the data. A flat or empty range gets a unit span
/// around its value.
pub fn bracketing(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    let (lo, hi) = match (lo.is_finite(), hi.is_finite()) {
        (true, true) if hi > lo => (lo, hi),
        (true, _) => (lo - 0.5, lo + 0.5),
        (false, true) => (hi - 0.5, hi + 0.5),
        _ => (0.0, 1.0),
    };
    let step = nice_step(hi - lo, target);
    let first = (lo / step).floor() as i64;
    let last = (hi / step).ceil() as i64;
    (first..=last.max(first + 1))
        .map(|k| clean(k as f64 * step))
        .collect()
}

/// Multiples of `step` within `[lo, hi]`.
pub fn within(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite() && step > 0.0) || hi < lo || (hi - lo) / step > 1e4 {
        return Vec::new();
    }
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last).map(|k| clean(k as f64 * step)).collect()
}

/// Rounds away the float noise of `k * step` (0.30000000000000004 -> 0.3).
fn clean(v: f64) -> f64 {
    let r = (v * 1e9).round() / 1e9;
    if r == 0.0 { 0.0 } else { r }
}

/// A tick label with as many decimals as the step needs (none for whole steps).
pub fn label(v: f64, step: f64) -> String {
    let decimals = if step >= 1.0 || step <= 0.0 || !step.is_finite() {
        0
    } else {
        ((-step.log10()).ceil() as usize).min(6)
    };
    let decimals = if decimals > 0 && (step * 10f64.powi(decimals as i32)).fract().abs() > 1e-6 {
        decimals + 1
    } else {
        decimals
    };
    format!("{v:.decimals$}")
}

/// An axis label for a value from plotters' own ticks: at most three decimals,
/// trailing zeros dropped (`405`, `2.5`, `0.05`).
pub fn short(v: f64) -> String {
    let s = format!("{:.3}", clean(v));
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.to_string() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_bracket_the_range_within_a_step() {
        for (lo, hi) in [
            (379.659, 410.759),
            (0.0, 1.0),
            (-3.2, 7.9),
            (238.45, 1072.64),
        ] {
            let t = bracketing(lo, hi, 6);
            let step = t[1] - t[0];
            assert!(t[0] <= lo && lo - t[0] < step, "{t:?}");
            assert!(
                *t.last().unwrap() >= hi && t.last().unwrap() - hi < step,
                "{t:?}"
            );
            assert!((3..=13).contains(&t.len()), "{t:?}");
        }
        assert!(bracketing(5.0, 5.0, 6).len() >= 2);
        assert_eq!(
            bracketing(f64::NAN, f64::NAN, 6),
            vec![0.0, 0.2, 0.4, 0.6, 0.8, 1.0]
        );
    }

    #[test]
    fn labels_carry_the_decimals_the_step_needs() {
        assert_eq!(label(380.0, 5.0), "380");
        assert_eq!(label(0.5, 0.5), "0.5");
        assert_eq!(label(0.25, 0.25), "0.25");
        assert_eq!(within(0.0, 90.0, 15.0).len(), 7);
        assert_eq!(short(405.0), "405");
        assert_eq!(short(2.5), "2.5");
        assert_eq!(short(-0.0001), "0");
        assert_eq!(short(12000.0), "12000");
    }
}
