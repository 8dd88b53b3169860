//! Motion primitives: arcs at the minimum turning radius, gentler arcs, straight
//! segments, their reverse twins and turns in place, each turning by whole heading
//! bins so that headings stay on the start heading's lattice.

use std::f64::consts::SQRT_2;

/// How a motion moves the rover.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Forward,
    Reverse,
    TurnInPlace,
}

/// One motion, relative to the pose it starts from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    pub kind: Kind,
    /// Steering curvature (1/m, left positive); 0 when straight or turning in place.
    pub kappa: f64,
    /// Signed travel in metres (negative in reverse; 0 for a turn in place).
    pub sigma: f64,
    /// Heading change in radians.
    pub dtheta: f64,
    /// Samples after the start pose at which the motion is checked and reported.
    pub samples: u32,
    /// Every `stride`-th sample closes one piece of the `reference-v1` cost.
    pub stride: u32,
}

/// Largest heading step (radians) between the checked headings of a turn in place.
pub const TURN_STEP: f64 = std::f64::consts::PI / 180.0;

impl Motion {
    /// A driving motion with its samples at most `ds_max` apart and cost pieces of at
    /// most one cell (`s`), so that the surface-normal term of `reference-v1` sees
    /// the same scale as a grid move does.
    pub fn drive(kind: Kind, kappa: f64, sigma: f64, s: f64, ds_max: f64) -> Self {
        let len = sigma.abs();
        let pieces = ((len / s - 1e-9).ceil() as u32).max(1);
        let stride = ((len / pieces as f64 / ds_max - 1e-9).ceil() as u32).max(1);
        Self {
            kind,
            kappa,
            sigma,
            dtheta: kappa * sigma,
            samples: pieces * stride,
            stride,
        }
    }

    /// A turn in place by `dtheta`, checked at least every [`TURN_STEP`].
    pub fn turn(dtheta: f64) -> Self {
        Self {
            kind: Kind::TurnInPlace,
            kappa: 0.0,
            sigma: 0.0,
            dtheta,
            samples: ((dtheta.abs() / TURN_STEP - 1e-9).ceil() as u32).max(1),
            stride: 1,
        }
    }

    /// Sign of the steering: -1, 0 or 1 (0 for straight and for turns in place).
    pub fn steer(&self) -> i8 {
        if self.kind == Kind::TurnInPlace || self.kappa == 0.0 {
            0
        } else if self.kappa > 0.0 {
            1
        } else {
            -1
        }
    }

    /// The pose at sample `j` of `self.samples` (j = samples is the end pose).
    #[inline]
    pub fn at(&self, from: [f64; 3], j: u32) -> [f64; 3] {
        let frac = j as f64 / self.samples as f64;
        let [x, y, th] = from;
        let th2 = th + self.dtheta * frac;
        match self.kind {
            Kind::TurnInPlace => [x, y, th2],
            _ if self.kappa == 0.0 => {
                let d = self.sigma * frac;
                [x + d * th.cos(), y + d * th.sin(), th]
            }
            _ => [
                x + (th2.sin() - th.sin()) / self.kappa,
                y + (th.cos() - th2.cos()) / self.kappa,
                th2,
            ],
        }
    }
}

/// Which primitives a search uses.
#[derive(Debug, Clone, Copy)]
pub struct Spec {
    pub min_turning_radius_m: f64,
    pub heading_bins: u32,
    pub allow_reverse: bool,
    pub allow_point_turn: bool,
}

/// Bins the tightest arc turns by: enough for its chord to leave the cell (as in
/// Nav2's Hybrid-A*), at least one bin and at most a quarter turn.
pub fn tight_bins(spec: &Spec, s: f64) -> u32 {
    let bin = std::f64::consts::TAU / spec.heading_bins as f64;
    let want = (SQRT_2 * s / (spec.min_turning_radius_m * bin) - 1e-9).ceil();
    (want.max(1.0) as u32).min((spec.heading_bins / 4).max(1))
}

/// The primitive set for cells of size `s`. Forward: straight (one cell diagonal,
/// so it always leaves its cell) and left and right arcs at the minimum turning
/// radius turning `tight_bins`. When those turn by more than one bin, two more pairs
/// keep every heading bin reachable without sweeping through all the headings in
/// between (which a roll limit may forbid): one-bin arcs over the straight's length
/// (radius above the minimum) and one-bin arcs at the minimum radius (a short,
/// sharp correction that may end in the same cell, in the next bin). Reverse
/// repeats the driving ones backwards; turns in place turn by the tight arcs' angle.
pub fn table(spec: &Spec, s: f64, ds_max: f64) -> Vec<Motion> {
    let bin = std::f64::consts::TAU / spec.heading_bins as f64;
    let r = spec.min_turning_radius_m;
    let nt = tight_bins(spec, s);
    let straight = SQRT_2 * s;
    let tight = r * nt as f64 * bin;
    let mut out = Vec::new();
    let mut kinds = vec![(Kind::Forward, 1.0)];
    if spec.allow_reverse {
        kinds.push((Kind::Reverse, -1.0));
    }
    for (kind, dir) in kinds {
        out.push(Motion::drive(kind, 0.0, dir * straight, s, ds_max));
        for side in [1.0, -1.0] {
            out.push(Motion::drive(kind, side / r, dir * tight, s, ds_max));
        }
        if nt > 1 {
            for side in [1.0, -1.0] {
                out.push(Motion::drive(
                    kind,
                    side * bin / straight,
                    dir * straight,
                    s,
                    ds_max,
                ));
            }
            for side in [1.0, -1.0] {
                out.push(Motion::drive(kind, side / r, dir * r * bin, s, ds_max));
            }
        }
    }
    if spec.allow_point_turn {
        for side in [1.0, -1.0] {
            out.push(Motion::turn(side * nt as f64 * bin));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(r: f64, reverse: bool, turn: bool) -> Spec {
        Spec {
            min_turning_radius_m: r,
            heading_bins: 72,
            allow_reverse: reverse,
            allow_point_turn: turn,
        }
    }

    #[test]
    fn arcs_respect_the_radius_and_turn_by_whole_bins() {
        let bin = std::f64::consts::TAU / 72.0;
        for (r, s) in [(0.4, 0.05), (0.4, 0.505), (2.0, 0.1), (50.0, 0.1)] {
            for m in table(&spec(r, true, true), s, (s / 2.0).min(0.25)) {
                assert!(m.kappa.abs() <= 1.0 / r + 1e-12, "{m:?}");
                let bins = m.dtheta / bin;
                assert!((bins - bins.round()).abs() < 1e-9, "{m:?}");
                if m.kind != Kind::TurnInPlace {
                    let step = m.sigma.abs() / m.samples as f64;
                    assert!(step <= (s / 2.0).min(0.25) + 1e-12);
                    assert!(m.samples.is_multiple_of(m.stride));
                    assert!(m.sigma.abs() / (m.samples / m.stride) as f64 <= s + 1e-12);
                }
                // The end pose is consistent with the heading change.
                let end = m.at([0.0, 0.0, 0.3], m.samples);
                assert!((end[2] - 0.3 - m.dtheta).abs() < 1e-12);
            }
        }
        // Nav2's setting (radius 8 cells): 3 bins; a small radius is capped at 90 deg.
        assert_eq!(tight_bins(&spec(0.4, false, false), 0.05), 3);
        assert_eq!(tight_bins(&spec(0.4, false, false), 0.505), 18);
        assert_eq!(tight_bins(&spec(50.0, false, false), 0.1), 1);
        assert_eq!(table(&spec(0.4, false, false), 0.05, 0.025).len(), 7);
        assert_eq!(table(&spec(0.4, true, true), 0.05, 0.025).len(), 16);
        assert_eq!(table(&spec(50.0, false, false), 0.1, 0.05).len(), 3);
    }

    #[test]
    fn samples_lie_on_the_arc() {
        let m = Motion::drive(Kind::Reverse, 1.0 / 0.4, -0.3, 0.1, 0.05);
        let c = [0.0, 0.4]; // left circle of the pose (0, 0, 0)
        for j in 0..=m.samples {
            let p = m.at([0.0, 0.0, 0.0], j);
            assert!(((p[0] - c[0]).hypot(p[1] - c[1]) - 0.4).abs() < 1e-12);
        }
        // Reversing while steering left: the heading decreases.
        assert!(m.at([0.0; 3], m.samples)[2] < 0.0);
    }
}
