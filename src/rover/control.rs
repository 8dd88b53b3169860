//! Path followers and the speed loop: the path as a polyline with arc length,
//! pure pursuit (adaptive lookahead, Nav2 RPP-like regulation), Stanley, and a PID.
//! Controllers only compute commands; the simulation owns the rover's state.

use super::settings::ControllerSettings;
use std::f64::consts::PI;

/// Wraps an angle into (-pi, pi].
pub fn wrap(a: f64) -> f64 {
    let mut a = a % (2.0 * PI);
    if a > PI {
        a -= 2.0 * PI;
    } else if a <= -PI {
        a += 2.0 * PI;
    }
    a
}

/// A 2-D polyline with cumulative arc length; consecutive duplicates removed.
#[derive(Debug, Clone)]
pub struct Track {
    pts: Vec<[f64; 2]>,
    cum: Vec<f64>,
}

/// Where a point lies relative to the track.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// Arc length of the nearest point, clamped to [0, length].
    pub s: f64,
    /// Signed distance, positive when the point is left of the direction of travel.
    pub cross_track: f64,
    /// Direction of the segment there, radians.
    pub heading: f64,
    /// Along-track distance past the end (positive once beyond the last point).
    pub beyond_end: f64,
}

impl Track {
    /// `None` unless there are at least two distinct points.
    pub fn new(points: impl IntoIterator<Item = [f64; 2]>) -> Option<Self> {
        let mut pts: Vec<[f64; 2]> = Vec::new();
        for p in points {
            if pts.last() != Some(&p) {
                pts.push(p);
            }
        }
        if pts.len() < 2 {
            return None;
        }
        let mut cum = Vec::with_capacity(pts.len());
        cum.push(0.0);
        for w in pts.windows(2) {
            let d = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
            cum.push(cum.last().unwrap() + d);
        }
        Some(Self { pts, cum })
    }

    pub fn length(&self) -> f64 {
        *self.cum.last().unwrap()
    }

    pub fn start(&self) -> [f64; 2] {
        self.pts[0]
    }

    pub fn end(&self) -> [f64; 2] {
        *self.pts.last().unwrap()
    }

    fn segment_of(&self, s: f64) -> usize {
        let i = self.cum.partition_point(|&c| c <= s);
        i.saturating_sub(1).min(self.pts.len() - 2)
    }

    fn seg_heading(&self, i: usize) -> f64 {
        let (a, b) = (self.pts[i], self.pts[i + 1]);
        (b[1] - a[1]).atan2(b[0] - a[0])
    }

    /// Direction of travel at arc length `s`.
    pub fn heading_at(&self, s: f64) -> f64 {
        self.seg_heading(self.segment_of(s))
    }

    /// The point at arc length `s`; beyond either end the end segment is extended,
    /// so a carrot past the goal keeps pointing along the final direction.
    pub fn point_at(&self, s: f64) -> [f64; 2] {
        let i = self.segment_of(s);
        let (a, b) = (self.pts[i], self.pts[i + 1]);
        let len = self.cum[i + 1] - self.cum[i];
        let t = (s - self.cum[i]) / len;
        [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
    }

    /// Projects `p` onto the segments overlapping `[hint - back, hint + ahead]`.
    /// Searching near the last projection keeps the rover's progress on its own
    /// part of a path that passes close to itself.
    pub fn project(&self, p: [f64; 2], hint: f64, back: f64, ahead: f64) -> Projection {
        let first = self.segment_of(hint - back);
        let last_seg = self.pts.len() - 2;
        let mut best: Option<(f64, Projection)> = None;
        let mut i = first;
        loop {
            let (a, b) = (self.pts[i], self.pts[i + 1]);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let len = self.cum[i + 1] - self.cum[i];
            let (px, py) = (p[0] - a[0], p[1] - a[1]);
            let along = (px * dx + py * dy) / len;
            let lo = if i == 0 { f64::NEG_INFINITY } else { 0.0 };
            let hi = if i == last_seg { f64::INFINITY } else { len };
            let t = along.clamp(lo, hi);
            let (qx, qy) = (a[0] + dx * t / len, a[1] + dy * t / len);
            let dist = (p[0] - qx).hypot(p[1] - qy);
            let cross = (dx * py - dy * px) / len;
            let proj = Projection {
                s: (self.cum[i] + t).clamp(0.0, self.length()),
                // Past a vertex this is the distance to the vertex, signed by the side.
                cross_track: dist.copysign(cross),
                heading: dy.atan2(dx),
                beyond_end: self.cum[i] + along - self.length(),
            };
            let key = dist;
            // Ties (outside a vertex, where both segments are nearest at the vertex)
            // go to the later segment: the rover has passed the corner.
            if best.as_ref().is_none_or(|(d, _)| key <= *d) {
                best = Some((key, proj));
            }
            if i == last_seg || self.cum[i + 1] > hint + ahead {
                break;
            }
            i += 1;
        }
        best.expect("at least one segment is searched").1
    }
}

/// What a controller asks for this step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Steer {
    /// Curvature to drive, 1/m (positive = left), within the rover's limit.
    pub kappa: f64,
    /// Speed after curvature and approach regulation, m/s.
    pub speed: f64,
    /// Heading error that decides a turn in place, radians.
    pub heading_error: f64,
}

/// The pose and progress a controller sees.
#[derive(Debug, Clone, Copy)]
pub struct View {
    pub x: f64,
    pub y: f64,
    pub heading: f64,
    pub speed: f64,
    /// Arc length of the body centre's projection.
    pub s: f64,
}

/// Nav2 RPP-style speed regulation: slower on tight curvature and near the goal.
fn regulate(c: &ControllerSettings, target: f64, kappa: f64, to_goal: f64) -> f64 {
    let mut v = target;
    if c.regulated_min_radius_m > 0.0 && kappa.abs() * c.regulated_min_radius_m > 1.0 {
        v /= kappa.abs() * c.regulated_min_radius_m;
    }
    if c.approach_distance_m > 0.0 && to_goal < c.approach_distance_m {
        let f = (to_goal / c.approach_distance_m).max(c.min_approach_speed_ratio);
        v = v.min(target * f);
    }
    v
}

/// Distance left to the goal: the larger of the remaining arc and the straight
/// line, so neither a loop nor a cut corner fools the approach scaling.
fn to_goal(track: &Track, view: &View) -> f64 {
    let g = track.end();
    (track.length() - view.s).max((g[0] - view.x).hypot(g[1] - view.y))
}

/// Most carrots farther along the path that pure pursuit tries for a reachable one.
const MAX_CARROT_TRIES: u32 = 10_000;

/// Pure pursuit: carrot at `s + L` with `L = clamp(v t, L_min, L_max)`, curvature
/// `2 y_c / (x_c^2 + y_c^2)` in the rover frame; heading error = bearing of the carrot.
///
/// Two departures from the textbook law keep a rover with a minimum turning radius
/// from orbiting its carrot: a carrot behind the rover means "turn as hard as
/// possible towards it", and a carrot ahead that needs more than `kappa_max` is
/// replaced by the first one farther along the path (up to two turning circles
/// on) that the rover can steer to.
pub fn pure_pursuit(
    track: &Track,
    view: &View,
    c: &ControllerSettings,
    target: f64,
    kappa_max: f64,
) -> Steer {
    let (sn, cs) = view.heading.sin_cos();
    // Carrot `l` ahead of the projection, in the rover frame.
    let carrot = |l: f64| -> (f64, f64) {
        let p = track.point_at(view.s + l);
        let (dx, dy) = (p[0] - view.x, p[1] - view.y);
        (cs * dx + sn * dy, -sn * dx + cs * dy)
    };
    let curvature = |(xc, yc): (f64, f64)| {
        let d2 = xc * xc + yc * yc;
        if d2 > 1e-18 { 2.0 * yc / d2 } else { 0.0 }
    };
    let l = (view.speed * c.lookahead_time_s).clamp(c.min_lookahead_m, c.max_lookahead_m);
    let (xc, yc) = carrot(l);
    let mut kappa = curvature((xc, yc));
    if xc <= 0.0 {
        kappa = if yc < 0.0 { -kappa_max } else { kappa_max };
    } else if kappa.abs() > kappa_max {
        let limit = l + 4.0 / kappa_max;
        let step = (0.25 * l).max(0.05);
        let mut extra = l + step;
        // A rover that can barely steer has turning circles of astronomical size;
        // the search then stops after `MAX_CARROT_TRIES` carrots (a 125 m circle at
        // the smallest step), where it once ran for hours.
        let mut tries = 0;
        while extra <= limit && tries < MAX_CARROT_TRIES {
            tries += 1;
            let (x, y) = carrot(extra);
            let k = curvature((x, y));
            if x > 0.0 && k.abs() <= kappa_max {
                kappa = k;
                break;
            }
            extra += step;
        }
    }
    // Regulate on the curvature the rover can drive: an unreachable demand would
    // otherwise slow it to a crawl without turning it any tighter.
    let kappa = kappa.clamp(-kappa_max, kappa_max);
    Steer {
        kappa,
        speed: regulate(c, target, kappa, to_goal(track, view)),
        heading_error: yc.atan2(xc),
    }
}

/// Stanley on the front axle: `delta = heading error + atan(-k e / (v + v_soft))`,
/// turned into body curvature `tan(delta) / d3` (the middle axle is the rover's
/// turn centre, so the front axle sits at `d3` ahead of it as on a bicycle).
/// `front` is the projection of the front axle centre; the curvature is clamped to
/// `kappa_max` before the speed is regulated on it.
pub fn stanley(
    track: &Track,
    view: &View,
    front: &Projection,
    c: &ControllerSettings,
    target: f64,
    d3: f64,
    kappa_max: f64,
) -> Steer {
    let heading_error = wrap(front.heading - view.heading);
    let delta = heading_error
        + (-c.stanley_gain * front.cross_track).atan2(view.speed + c.stanley_softening_m_s);
    let delta = delta.clamp(-1.5, 1.5);
    let kappa = (delta.tan() / d3).clamp(-kappa_max, kappa_max);
    Steer {
        kappa,
        speed: regulate(c, target, kappa, to_goal(track, view)),
        heading_error,
    }
}

/// A PID with derivative on the measurement (no kick on a set-point step) and
/// conditional integration (no wind-up while the output is clamped).
#[derive(Debug, Clone, Default)]
pub struct Pid {
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
    integral: f64,
    prev: Option<f64>,
}

impl Pid {
    pub fn new(kp: f64, ki: f64, kd: f64) -> Self {
        Self {
            kp,
            ki,
            kd,
            ..Self::default()
        }
    }

    /// One update; the output is clamped to `[lo, hi]`.
    pub fn update(&mut self, reference: f64, measured: f64, dt: f64, lo: f64, hi: f64) -> f64 {
        let e = reference - measured;
        let d = match self.prev {
            Some(p) => -(measured - p) / dt,
            None => 0.0,
        };
        self.prev = Some(measured);
        let integral = self.integral + e * dt;
        let u = self.kp * e + self.ki * integral + self.kd * d;
        if (lo..=hi).contains(&u) {
            self.integral = integral;
        }
        u.clamp(lo, hi)
    }

    /// Forgets the history (after the rover stopped for a point turn).
    pub fn reset(&mut self) {
        self.integral = 0.0;
        self.prev = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projection_is_signed_and_extends_past_the_end() {
        let t = Track::new([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]]).unwrap();
        assert_eq!(t.length(), 20.0);
        let p = t.project([3.0, 0.5], 0.0, 1.0, 5.0);
        assert!((p.s - 3.0).abs() < 1e-12);
        assert!((p.cross_track - 0.5).abs() < 1e-12);
        assert!(p.heading.abs() < 1e-12);
        // Right of the second segment (heading +y): negative.
        let p = t.project([10.4, 5.0], 14.0, 1.0, 5.0);
        assert!((p.s - 15.0).abs() < 1e-12 && (p.cross_track + 0.4).abs() < 1e-12);
        let p = t.project([10.0, 12.0], 19.0, 1.0, 5.0);
        assert!((p.beyond_end - 2.0).abs() < 1e-12 && p.s == 20.0);
        assert_eq!(t.point_at(22.0), [10.0, 12.0]);
    }

    #[test]
    fn pure_pursuit_curvature_matches_the_circle_through_the_carrot() {
        // Carrot 1 m ahead and 1 m left of a rover facing +x: 2*1/(1+1) = 1.
        let t = Track::new([[0.0, 1.0], [10.0, 1.0]]).unwrap();
        let c = ControllerSettings {
            min_lookahead_m: 1.0,
            max_lookahead_m: 1.0,
            ..ControllerSettings::default()
        };
        let v = View {
            x: 0.0,
            y: 0.0,
            heading: 0.0,
            speed: 0.0,
            s: 0.0,
        };
        let s = pure_pursuit(&t, &v, &c, 0.2, 10.0);
        assert!((s.kappa - 1.0).abs() < 1e-12);
        // Radius 1 m < regulated_min_radius 3 m: speed scaled by 1/3.
        assert!((s.speed - 0.2 / 3.0).abs() < 1e-12);
        assert!((s.heading_error - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
    }

    #[test]
    fn pid_does_not_wind_up_while_clamped() {
        let mut pid = Pid::new(1.0, 1.0, 0.0);
        for _ in 0..100 {
            assert_eq!(pid.update(10.0, 0.0, 0.1, -1.0, 1.0), 1.0);
        }
        // Once the error vanishes the output is the (unwound) integral only.
        let u = pid.update(0.0, 0.0, 0.1, -1.0, 1.0);
        assert!(u.abs() < 1e-12, "{u}");
    }
}
