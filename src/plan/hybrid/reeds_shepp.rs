//! Reeds-Shepp curves: the shortest paths of bounded curvature between two poses when
//! the vehicle may also reverse (Reeds & Shepp 1990). The 48 words come from the
//! paper's formulas 8.1-8.11 for the base families (CSC, C|C|C, CC|CC, C|CSC, C|CSC|C)
//! and three symmetries: time flip (drive the word backwards: solve for
//! (-x, y, -phi), negate lengths), reflection (solve for (x, -y, -phi), swap left and
//! right) and, for the asymmetric families, the word read backwards (solve for the
//! start seen from the goal, reverse the segment order).

use super::curve::{Curve, Steer, local, polar, wrap_pi};
use std::f64::consts::{FRAC_PI_2, PI};

use Steer::{Left as L, Right as R, Straight as S};

/// Slack for the sign tests of the formulas.
const ZERO: f64 = 1e-10;

/// 8.1: L+ S+ L+.
fn lp_sp_lp(x: f64, y: f64, phi: f64) -> Option<[f64; 3]> {
    let (u, t) = polar(x - phi.sin(), y - 1.0 + phi.cos());
    let v = wrap_pi(phi - t);
    (t >= -ZERO && v >= -ZERO).then_some([t, u, v])
}

/// 8.2: L+ S+ R+.
fn lp_sp_rp(x: f64, y: f64, phi: f64) -> Option<[f64; 3]> {
    let (d, a) = polar(x + phi.sin(), y - 1.0 - phi.cos());
    let d2 = d * d;
    if d2 < 4.0 {
        return None;
    }
    let u = (d2 - 4.0).sqrt();
    let t = wrap_pi(a + 2.0f64.atan2(u));
    let v = wrap_pi(t - phi);
    (t >= -ZERO && v >= -ZERO).then_some([t, u, v])
}

/// 8.3: L+ R- L.
fn lp_rm_l(x: f64, y: f64, phi: f64) -> Option<[f64; 3]> {
    let (d, a) = polar(x - phi.sin(), y - 1.0 + phi.cos());
    if d > 4.0 {
        return None;
    }
    let u = -2.0 * (d / 4.0).asin();
    let t = wrap_pi(a + 0.5 * u + PI);
    let v = wrap_pi(phi - t + u);
    (t >= -ZERO && u <= ZERO).then_some([t, u, v])
}

/// The two arcs that close a CCCC word once its middle arcs `u`, `v` are known.
fn tau_omega(u: f64, v: f64, xi: f64, eta: f64, phi: f64) -> (f64, f64) {
    let delta = wrap_pi(u - v);
    let a = u.sin() - delta.sin();
    let b = u.cos() - delta.cos() - 1.0;
    let t1 = (eta * a - xi * b).atan2(xi * a + eta * b);
    let t2 = 2.0 * (delta.cos() - v.cos() - u.cos()) + 3.0;
    let tau = if t2 < 0.0 {
        wrap_pi(t1 + PI)
    } else {
        wrap_pi(t1)
    };
    (tau, wrap_pi(tau - u + v - phi))
}

/// 8.7: L+ R+ L- R- (lengths t, u, -u, v).
fn lp_rup_lum_rm(x: f64, y: f64, phi: f64) -> Option<[f64; 3]> {
    let (xi, eta) = (x + phi.sin(), y - 1.0 - phi.cos());
    let rho = 0.25 * (2.0 + xi.hypot(eta));
    if rho > 1.0 {
        return None;
    }
    let u = rho.acos();
    let (t, v) = tau_omega(u, -u, xi, eta, phi);
    (t >= -ZERO && v <= ZERO).then_some([t, u, v])
}

/// 8.8: L+ R- L- R+ (lengths t, u, u, v).
fn lp_rum_lum_rp(x: f64, y: f64, phi: f64) -> Option<[f64; 3]> {
    let (xi, eta) = (x + phi.sin(), y - 1.0 - phi.cos());
    let rho = (20.0 - xi * xi - eta * eta) / 16.0;
    if !(0.0..=1.0).contains(&rho) {
        return None;
    }
    let u = -rho.acos();
    if u < -FRAC_PI_2 {
        return None;
    }
    let (t, v) = tau_omega(u, u, xi, eta, phi);
    (t >= -ZERO && v >= -ZERO).then_some([t, u, v])
}

/// 8.9: L+ R-(pi/2) S- L-.
fn lp_rm_sm_lm(x: f64, y: f64, phi: f64) -> Option<[f64; 3]> {
    let (rho, theta) = polar(x - phi.sin(), y - 1.0 + phi.cos());
    if rho < 2.0 {
        return None;
    }
    let r = (rho * rho - 4.0).sqrt();
    let u = 2.0 - r;
    let t = wrap_pi(theta + r.atan2(-2.0));
    let v = wrap_pi(phi - FRAC_PI_2 - t);
    (t >= -ZERO && u <= ZERO && v <= ZERO).then_some([t, u, v])
}

/// 8.10: L+ R-(pi/2) S- R-.
fn lp_rm_sm_rm(x: f64, y: f64, phi: f64) -> Option<[f64; 3]> {
    let (xi, eta) = (x + phi.sin(), y - 1.0 - phi.cos());
    let (rho, theta) = polar(-eta, xi);
    if rho < 2.0 {
        return None;
    }
    let t = theta;
    let u = 2.0 - rho;
    let v = wrap_pi(t + FRAC_PI_2 - phi);
    (t >= -ZERO && u <= ZERO && v <= ZERO).then_some([t, u, v])
}

/// 8.11: L+ R-(pi/2) S- L-(pi/2) R+.
fn lp_rm_s_lm_rp(x: f64, y: f64, phi: f64) -> Option<[f64; 3]> {
    let (xi, eta) = (x + phi.sin(), y - 1.0 - phi.cos());
    let (rho, _) = polar(xi, eta);
    if rho < 2.0 {
        return None;
    }
    let u = 4.0 - (rho * rho - 4.0).sqrt();
    if u > ZERO {
        return None;
    }
    let t = wrap_pi(((4.0 - u) * xi - 2.0 * eta).atan2(-2.0 * xi + (u - 4.0) * eta));
    let v = wrap_pi(t - phi);
    (t >= -ZERO && v >= -ZERO).then_some([t, u, v])
}

type Formula = fn(f64, f64, f64) -> Option<[f64; 3]>;

/// A base family: its formula, its steering pattern, how the formula's (t, u, v)
/// become segment lengths, and whether its backwards reading is a distinct family.
struct Family {
    formula: Formula,
    steers: &'static [Steer],
    lengths: fn([f64; 3]) -> [f64; 5],
    backwards: bool,
}

const H: f64 = FRAC_PI_2;

const FAMILIES: [Family; 8] = [
    Family {
        formula: lp_sp_lp,
        steers: &[L, S, L],
        lengths: |[t, u, v]| [t, u, v, 0.0, 0.0],
        backwards: false,
    },
    Family {
        formula: lp_sp_rp,
        steers: &[L, S, R],
        lengths: |[t, u, v]| [t, u, v, 0.0, 0.0],
        backwards: false,
    },
    Family {
        formula: lp_rm_l,
        steers: &[L, R, L],
        lengths: |[t, u, v]| [t, u, v, 0.0, 0.0],
        backwards: true,
    },
    Family {
        formula: lp_rup_lum_rm,
        steers: &[L, R, L, R],
        lengths: |[t, u, v]| [t, u, -u, v, 0.0],
        backwards: false,
    },
    Family {
        formula: lp_rum_lum_rp,
        steers: &[L, R, L, R],
        lengths: |[t, u, v]| [t, u, u, v, 0.0],
        backwards: false,
    },
    Family {
        formula: lp_rm_sm_lm,
        steers: &[L, R, S, L],
        lengths: |[t, u, v]| [t, -H, u, v, 0.0],
        backwards: true,
    },
    Family {
        formula: lp_rm_sm_rm,
        steers: &[L, R, S, R],
        lengths: |[t, u, v]| [t, -H, u, v, 0.0],
        backwards: true,
    },
    Family {
        formula: lp_rm_s_lm_rp,
        steers: &[L, R, S, L, R],
        lengths: |[t, u, v]| [t, -H, u, -H, v],
        backwards: false,
    },
];

fn each(from: [f64; 3], to: [f64; 3], r: f64, mut f: impl FnMut(Curve)) {
    let (x, y, phi) = local(from, to, r);
    // The start as seen from the goal, for words read backwards.
    let (s, c) = phi.sin_cos();
    let (xb, yb) = (x * c + y * s, x * s - y * c);
    for fam in &FAMILIES {
        let n = fam.steers.len();
        for backwards in [false, true] {
            if backwards && !fam.backwards {
                continue;
            }
            let (bx, by) = if backwards { (xb, yb) } else { (x, y) };
            for (flip, mirror) in [(false, false), (true, false), (false, true), (true, true)] {
                let qx = if flip { -bx } else { bx };
                let qy = if mirror { -by } else { by };
                let qphi = if flip != mirror { -phi } else { phi };
                let Some(tuv) = (fam.formula)(qx, qy, qphi) else {
                    continue;
                };
                let mut curve = Curve::new(fam.steers, &(fam.lengths)(tuv)[..n]);
                if backwards {
                    curve = curve.reversed();
                }
                if flip {
                    curve = curve.flipped();
                }
                if mirror {
                    curve = curve.mirrored();
                }
                f(curve);
            }
        }
    }
}

/// Every Reeds-Shepp word the formulas produce for the two poses (for tests).
pub fn candidates(from: [f64; 3], to: [f64; 3], r: f64) -> Vec<Curve> {
    let mut out = Vec::new();
    each(from, to, r, |c| out.push(c));
    out
}

/// The shortest Reeds-Shepp curve from `from` to `to` with turning radius `r` (m).
pub fn shortest(from: [f64; 3], to: [f64; 3], r: f64) -> Option<Curve> {
    let mut best: Option<Curve> = None;
    each(from, to, r, |c| {
        if best.is_none_or(|b| c.length() < b.length()) {
            best = Some(c);
        }
    });
    best
}

/// Length in metres of the shortest Reeds-Shepp curve (infinite if none was found,
/// which the CSC families rule out for any pair of poses).
pub fn distance(from: [f64; 3], to: [f64; 3], r: f64) -> f64 {
    shortest(from, to, r).map_or(f64::INFINITY, |c| c.length() * r)
}

#[cfg(test)]
mod tests {
    use super::super::{curve::wrap_pi, dubins};
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn close(a: [f64; 3], b: [f64; 3]) -> bool {
        (a[0] - b[0]).abs() < 1e-7
            && (a[1] - b[1]).abs() < 1e-7
            && wrap_pi(a[2] - b[2]).abs() < 1e-7
    }

    fn random_pose(rng: &mut ChaCha8Rng) -> [f64; 3] {
        [
            rng.gen_range(-4.0..4.0),
            rng.gen_range(-4.0..4.0),
            rng.gen_range(-4.0..4.0),
        ]
    }

    #[test]
    fn every_candidate_reaches_the_goal_and_the_best_beats_dubins() {
        let mut rng = ChaCha8Rng::seed_from_u64(60);
        let mut families_seen = std::collections::BTreeSet::new();
        for _ in 0..3000 {
            let r = rng.gen_range(0.2..2.0);
            let (a, b) = (random_pose(&mut rng), random_pose(&mut rng));
            for c in candidates(a, b, r) {
                assert!(close(c.end_pose(a, r), b), "{c:?} from {a:?} to {b:?}");
                families_seen.insert(format!(
                    "{:?}",
                    c.segments().iter().map(|s| s.steer).collect::<Vec<_>>()
                ));
            }
            let rs = distance(a, b, r);
            let du = dubins::distance(a, b, r);
            let euclid = (b[0] - a[0]).hypot(b[1] - a[1]);
            assert!(rs <= du + 1e-9, "rs {rs} > dubins {du}");
            assert!(rs + 1e-9 >= euclid);
            // Reeds-Shepp distance is a metric: symmetric.
            let back = distance(b, a, r);
            assert!(
                (rs - back).abs() < 1e-7,
                "{rs} vs {back} for {a:?} {b:?} r {r}"
            );
        }
        // All five-segment and four-segment families were exercised.
        assert!(families_seen.len() >= 12, "{families_seen:?}");
    }

    #[test]
    fn known_lengths() {
        // Straight behind: just back up.
        assert!((distance([0.0; 3], [-2.5, 0.0, 0.0], 1.0) - 2.5).abs() < 1e-9);
        // Sideways by a small amount needs cusps but stays short (far below Dubins).
        let rs = distance([0.0; 3], [0.0, 0.3, 0.0], 1.0);
        let du = dubins::distance([0.0; 3], [0.0, 0.3, 0.0], 1.0);
        assert!(rs < du && rs < 2.5, "rs {rs} dubins {du}");
    }
}
