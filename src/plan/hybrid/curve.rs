//! Paths of at most five steering segments (Dubins and Reeds-Shepp words), lengths
//! in units of the turning radius. Kept allocation-free: the analytic expansion and
//! the heuristic build one per call.

use std::f64::consts::{PI, TAU};

/// Which way the wheels point during a segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Steer {
    Left,
    Straight,
    Right,
}

impl Steer {
    /// Sign of the curvature: +1 left, 0 straight, -1 right.
    pub fn sign(self) -> f64 {
        match self {
            Steer::Left => 1.0,
            Steer::Straight => 0.0,
            Steer::Right => -1.0,
        }
    }

    pub fn mirrored(self) -> Self {
        match self {
            Steer::Left => Steer::Right,
            Steer::Straight => Steer::Straight,
            Steer::Right => Steer::Left,
        }
    }
}

/// One segment: `length` is signed travel in turning radii (negative = reverse).
/// On a left segment the heading changes by `+length`, on a right one by `-length`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    pub steer: Steer,
    pub length: f64,
}

/// A word of up to five segments.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Curve {
    segs: [Segment; 5],
    n: usize,
}

impl Curve {
    pub fn new(steers: &[Steer], lengths: &[f64]) -> Self {
        debug_assert!(steers.len() == lengths.len() && steers.len() <= 5);
        let mut segs = [Segment {
            steer: Steer::Straight,
            length: 0.0,
        }; 5];
        for (i, (&steer, &length)) in steers.iter().zip(lengths).enumerate() {
            segs[i] = Segment { steer, length };
        }
        Self {
            segs,
            n: steers.len(),
        }
    }

    pub fn segments(&self) -> &[Segment] {
        &self.segs[..self.n]
    }

    /// Total travel in turning radii.
    pub fn length(&self) -> f64 {
        self.segments().iter().map(|s| s.length.abs()).sum()
    }

    /// The same word with left and right exchanged (the mirror image in y).
    pub fn mirrored(mut self) -> Self {
        for s in &mut self.segs[..self.n] {
            s.steer = s.steer.mirrored();
        }
        self
    }

    /// The same word driven the other way (time flipped).
    pub fn flipped(mut self) -> Self {
        for s in &mut self.segs[..self.n] {
            s.length = -s.length;
        }
        self
    }

    /// The segments in reverse order.
    pub fn reversed(mut self) -> Self {
        self.segs[..self.n].reverse();
        self
    }

    /// Integrates the word from `pose` (x, y, heading) with turning radius `r`.
    pub fn end_pose(&self, pose: [f64; 3], r: f64) -> [f64; 3] {
        self.segments()
            .iter()
            .fold(pose, |p, s| advance(p, s.steer.sign() / r, s.length * r))
    }
}

/// Pose after travelling signed distance `sigma` with curvature `kappa` (1/m, left
/// positive): heading `theta + kappa * sigma` along a circle or a line.
#[inline]
pub fn advance(p: [f64; 3], kappa: f64, sigma: f64) -> [f64; 3] {
    let [x, y, th] = p;
    if kappa == 0.0 {
        [x + sigma * th.cos(), y + sigma * th.sin(), th]
    } else {
        let th2 = th + kappa * sigma;
        [
            x + (th2.sin() - th.sin()) / kappa,
            y + (th.cos() - th2.cos()) / kappa,
            th2,
        ]
    }
}

/// The goal expressed in the start's frame and scaled by the turning radius.
#[inline]
pub fn local(from: [f64; 3], to: [f64; 3], r: f64) -> (f64, f64, f64) {
    let (dx, dy) = (to[0] - from[0], to[1] - from[1]);
    let (s, c) = from[2].sin_cos();
    (
        (c * dx + s * dy) / r,
        (-s * dx + c * dy) / r,
        wrap_pi(to[2] - from[2]),
    )
}

/// Polar form `(radius, angle)` of a vector.
#[inline]
pub fn polar(x: f64, y: f64) -> (f64, f64) {
    (x.hypot(y), y.atan2(x))
}

/// An angle in (-pi, pi].
#[inline]
pub fn wrap_pi(a: f64) -> f64 {
    let v = a.rem_euclid(TAU);
    if v > PI { v - TAU } else { v }
}

/// An angle in [0, 2 pi); values within 1e-10 of a full turn count as zero, so that
/// rounding never turns "go straight" into a full loop.
#[inline]
pub fn wrap_2pi(a: f64) -> f64 {
    let v = a.rem_euclid(TAU);
    if TAU - v < 1e-10 { 0.0 } else { v }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn advancing_along_a_circle_turns_by_kappa_sigma() {
        // Quarter circle of radius 2 to the left from the origin facing +x.
        let p = advance([0.0, 0.0, 0.0], 0.5, PI);
        assert!((p[0] - 2.0).abs() < 1e-12 && (p[1] - 2.0).abs() < 1e-12);
        assert!((p[2] - PI / 2.0).abs() < 1e-12);
        // Reversing along the same circle comes back.
        let q = advance(p, 0.5, -PI);
        assert!(q[0].abs() < 1e-12 && q[1].abs() < 1e-12 && q[2].abs() < 1e-12);
        assert!((wrap_2pi(-1e-15)).abs() == 0.0);
        assert!((wrap_pi(3.0 * PI) - PI).abs() < 1e-12);
    }
}
