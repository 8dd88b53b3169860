//! Turning a path into what a rover team reads: 3-D points, lengths, and the
//! thesis's waypoint/slope table resampled evenly along the 3-D length.

use crate::terrain::Terrain;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// One row of the waypoint table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Waypoint {
    /// Position x, m (terrain coordinates).
    pub x: f64,
    /// Position y, m (terrain coordinates).
    pub y: f64,
    /// Terrain height here, m.
    pub z: f64,
    /// Arc length along the path's 3-D polyline from the start, metres.
    pub s_m: f64,
    /// Direction of travel, degrees counter-clockwise from +x (east).
    pub heading_deg: f64,
    /// Terrain slope angle at this point, degrees (normal interpolated bilinearly).
    pub slope_deg: f64,
    /// Nose-up angle of a vehicle on the ground here facing `heading_deg`, degrees.
    pub pitch_deg: f64,
    /// Left-side-up angle of that vehicle, degrees.
    pub roll_deg: f64,
    /// Signed curvature of the waypoint polyline here (1/m, left turns positive;
    /// 0 at the ends).
    pub curvature: f64,
}

/// Summary of a path's geometry and what it asks of the vehicle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct PathStats {
    /// Horizontal (2-D) length of the path, m.
    pub length_2d_m: f64,
    /// Length along the ground (3-D) of the path, m.
    pub length_3d_m: f64,
    /// Steepest terrain slope at the path's vertices, deg.
    pub max_slope_deg: f64,
    /// Mean terrain slope at the path's vertices, deg.
    pub mean_slope_deg: f64,
    /// Largest |pitch| along the direction of travel, deg.
    pub max_pitch_deg: f64,
    /// Largest |roll| along the direction of travel, deg.
    pub max_roll_deg: f64,
    /// Total climb, m.
    pub elevation_gain_m: f64,
    /// Total descent, m (positive).
    pub elevation_loss_m: f64,
    /// Largest height change between consecutive vertices, metres.
    pub max_step_m: f64,
}

/// The path as 3-D geometry plus its waypoint table.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    pub points: Vec<[f64; 3]>,
    pub length_2d_m: f64,
    pub length_3d_m: f64,
    pub waypoints: Vec<Waypoint>,
}

/// Builds the trajectory of a cell path with `n >= 2` waypoints.
pub fn from_cells(terrain: &Terrain, cells: &[(usize, usize)], n: usize) -> Trajectory {
    let grid = &terrain.grid;
    let points: Vec<[f64; 3]> = cells
        .iter()
        .map(|&(r, c)| {
            let (x, y) = grid.xy(r, c);
            [x, y, grid.heights()[grid.index(r, c)]]
        })
        .collect();
    from_points(terrain, points, n)
}

/// Builds the trajectory of any 3-D polyline (at least one point) with `n >= 2` waypoints.
pub fn from_points(terrain: &Terrain, points: Vec<[f64; 3]>, n: usize) -> Trajectory {
    assert!(!points.is_empty() && n >= 2);
    let mut cum = Vec::with_capacity(points.len());
    cum.push(0.0);
    let mut length_2d = 0.0;
    for w in points.windows(2) {
        let (dx, dy, dz) = (w[1][0] - w[0][0], w[1][1] - w[0][1], w[1][2] - w[0][2]);
        length_2d += (dx * dx + dy * dy).sqrt();
        cum.push(cum.last().unwrap() + (dx * dx + dy * dy + dz * dz).sqrt());
    }
    let total = *cum.last().unwrap();
    let mut waypoints = Vec::with_capacity(n);
    let mut seg = 0usize;
    for j in 0..n {
        let target = if j == n - 1 {
            total
        } else {
            total * j as f64 / (n - 1) as f64
        };
        while seg + 2 < points.len() && cum[seg + 1] < target {
            seg += 1;
        }
        let (p, q) = if points.len() == 1 {
            (points[0], points[0])
        } else {
            (points[seg], points[seg + 1])
        };
        let seg_len = if points.len() == 1 {
            0.0
        } else {
            cum[seg + 1] - cum[seg]
        };
        let t = if seg_len > 0.0 {
            ((target - cum[seg]) / seg_len).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let pos = [
            p[0] + t * (q[0] - p[0]),
            p[1] + t * (q[1] - p[1]),
            p[2] + t * (q[2] - p[2]),
        ];
        let heading = if q[0] == p[0] && q[1] == p[1] {
            0.0
        } else {
            (q[1] - p[1]).atan2(q[0] - p[0]).to_degrees()
        };
        let (pitch, roll) = tilt_at(terrain, pos[0], pos[1], heading.to_radians());
        waypoints.push(Waypoint {
            x: pos[0],
            y: pos[1],
            z: pos[2],
            s_m: target,
            heading_deg: heading,
            slope_deg: slope_at(terrain, pos[0], pos[1]),
            pitch_deg: pitch,
            roll_deg: roll,
            curvature: 0.0,
        });
    }
    for j in 1..waypoints.len().saturating_sub(1) {
        let (a, b, c) = (&waypoints[j - 1], &waypoints[j], &waypoints[j + 1]);
        waypoints[j].curvature = menger([a.x, a.y], [b.x, b.y], [c.x, c.y]);
    }
    Trajectory {
        points,
        length_2d_m: length_2d,
        length_3d_m: total,
        waypoints,
    }
}

/// Signed curvature of the circle through three points (0 when degenerate).
fn menger(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    let cross = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
    let d = |p: [f64; 2], q: [f64; 2]| ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt();
    let denom = d(a, b) * d(b, c) * d(a, c);
    if denom == 0.0 {
        0.0
    } else {
        2.0 * cross / denom
    }
}

/// Pitch and roll (degrees) of a vehicle at (x, y) facing `heading` (radians), from
/// the terrain gradient there (`anchors.md`): with g_f, g_l the gradient along the
/// heading and to its left, pitch = atan(g_f) and
/// roll = asin(g_l / sqrt((1 + g_f^2 + g_l^2)(1 + g_f^2))).
pub fn tilt_at(terrain: &Terrain, x: f64, y: f64, heading: f64) -> (f64, f64) {
    let Some(n) = normal_at(terrain, x, y) else {
        return (f64::NAN, f64::NAN);
    };
    let (gx, gy) = (-n[0] / n[2], -n[1] / n[2]);
    tilt_from_gradient(gx, gy, heading)
}

/// The tilt formulas for a known gradient.
pub fn tilt_from_gradient(gx: f64, gy: f64, heading: f64) -> (f64, f64) {
    let (sin, cos) = heading.sin_cos();
    let gf = gx * cos + gy * sin;
    let gl = -gx * sin + gy * cos;
    let pitch = gf.atan();
    let roll = (gl / ((1.0 + gf * gf + gl * gl) * (1.0 + gf * gf)).sqrt())
        .clamp(-1.0, 1.0)
        .asin();
    (pitch.to_degrees(), roll.to_degrees())
}

/// Statistics of a 3-D polyline on the terrain.
pub fn path_stats(terrain: &Terrain, points: &[[f64; 3]]) -> PathStats {
    let mut st = PathStats {
        length_2d_m: 0.0,
        length_3d_m: 0.0,
        max_slope_deg: 0.0,
        mean_slope_deg: 0.0,
        max_pitch_deg: 0.0,
        max_roll_deg: 0.0,
        elevation_gain_m: 0.0,
        elevation_loss_m: 0.0,
        max_step_m: 0.0,
    };
    let mut slope_sum = 0.0;
    let mut slope_n = 0usize;
    for p in points {
        let sl = slope_at(terrain, p[0], p[1]);
        if sl.is_finite() {
            st.max_slope_deg = st.max_slope_deg.max(sl);
            slope_sum += sl;
            slope_n += 1;
        }
    }
    st.mean_slope_deg = if slope_n > 0 {
        slope_sum / slope_n as f64
    } else {
        0.0
    };
    for w in points.windows(2) {
        let (dx, dy, dz) = (w[1][0] - w[0][0], w[1][1] - w[0][1], w[1][2] - w[0][2]);
        let h = (dx * dx + dy * dy).sqrt();
        st.length_2d_m += h;
        st.length_3d_m += (h * h + dz * dz).sqrt();
        if dz > 0.0 {
            st.elevation_gain_m += dz;
        } else {
            st.elevation_loss_m -= dz;
        }
        st.max_step_m = st.max_step_m.max(dz.abs());
        if h > 0.0 {
            let heading = dy.atan2(dx);
            for p in w {
                let (pitch, roll) = tilt_at(terrain, p[0], p[1], heading);
                if pitch.is_finite() {
                    st.max_pitch_deg = st.max_pitch_deg.max(pitch.abs());
                    st.max_roll_deg = st.max_roll_deg.max(roll.abs());
                }
            }
        }
    }
    st
}

/// The waypoint table as CSV (one header line, then one row per waypoint).
pub fn waypoints_csv(waypoints: &[Waypoint]) -> String {
    let mut out = String::from(
        "index,x_m,y_m,z_m,s_m,heading_deg,slope_deg,pitch_deg,roll_deg,curvature_1_m\n",
    );
    for (i, w) in waypoints.iter().enumerate() {
        out.push_str(&format!(
            "{i},{},{},{},{},{},{},{},{},{}\n",
            w.x, w.y, w.z, w.s_m, w.heading_deg, w.slope_deg, w.pitch_deg, w.roll_deg, w.curvature
        ));
    }
    out
}

/// Terrain slope at a world point: the normals of the (up to four) surrounding
/// cells that have one, blended bilinearly and renormalised. At a cell centre this
/// is exactly that cell's slope.
pub fn slope_at(terrain: &Terrain, x: f64, y: f64) -> f64 {
    match normal_at(terrain, x, y) {
        Some(n) => n[2].clamp(-1.0, 1.0).acos().to_degrees(),
        None => f64::NAN,
    }
}

/// The unit normal at a world point, blended as [`slope_at`] describes.
pub fn normal_at(terrain: &Terrain, x: f64, y: f64) -> Option<[f64; 3]> {
    let grid = &terrain.grid;
    let (fr, fc) = grid.fractional_cell(x, y);
    let fr = fr.clamp(0.0, (grid.rows() - 1) as f64);
    let fc = fc.clamp(0.0, (grid.cols() - 1) as f64);
    let (r0, c0) = (fr.floor() as usize, fc.floor() as usize);
    let (tr, tc) = (fr - r0 as f64, fc - c0 as f64);
    let mut n = [0.0f64; 3];
    for (dr, wr) in [(0usize, 1.0 - tr), (1, tr)] {
        for (dc, wc) in [(0usize, 1.0 - tc), (1, tc)] {
            let w = wr * wc;
            let (r, c) = (r0 + dr, c0 + dc);
            if w == 0.0 || r >= grid.rows() || c >= grid.cols() {
                continue;
            }
            let m = terrain.layers.normal(grid.index(r, c));
            if m[2].is_nan() {
                continue;
            }
            for k in 0..3 {
                n[k] += w * m[k];
            }
        }
    }
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    if len == 0.0 {
        return None;
    }
    Some([n[0] / len, n[1] / len, n[2] / len])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::{Grid, Terrain};

    #[test]
    fn resamples_evenly_along_3d_length() {
        let g = Grid::from_fn(3, 5, 1.0, [0.0, 0.0], |x, _| 0.75 * x).unwrap();
        let t = Terrain::new(g);
        let cells: Vec<_> = (0..5).map(|c| (1, c)).collect();
        let tr = from_cells(&t, &cells, 9);
        assert_eq!(tr.waypoints.len(), 9);
        // Each unit step rises 0.75: 3-D length = 4 * 1.25 = 5.
        assert!((tr.length_3d_m - 5.0).abs() < 1e-12);
        assert!((tr.length_2d_m - 4.0).abs() < 1e-12);
        for (j, w) in tr.waypoints.iter().enumerate() {
            assert!((w.s_m - 5.0 * j as f64 / 8.0).abs() < 1e-12);
            assert!((w.x - 0.5 * j as f64).abs() < 1e-12);
            assert!((w.z - 0.75 * w.x).abs() < 1e-12);
            assert!(w.heading_deg.abs() < 1e-12);
            assert!((w.slope_deg - 0.75f64.atan().to_degrees()).abs() < 1e-9);
            // Driving straight up the slope: all pitch, no roll, no curvature.
            assert!((w.pitch_deg - 0.75f64.atan().to_degrees()).abs() < 1e-9);
            assert!(w.roll_deg.abs() < 1e-9);
            assert!(w.curvature.abs() < 1e-12);
        }
        let st = path_stats(&t, &tr.points);
        assert!((st.elevation_gain_m - 3.0).abs() < 1e-12);
        assert_eq!(st.elevation_loss_m, 0.0);
        assert!((st.max_step_m - 0.75).abs() < 1e-12);
    }

    #[test]
    fn tilt_across_a_slope_is_roll() {
        // Gradient 0.5 along +x; heading north (+y): the slope rises to the right.
        let (pitch, roll) = tilt_from_gradient(0.5, 0.0, std::f64::consts::FRAC_PI_2);
        assert!(pitch.abs() < 1e-12);
        // A plane of slope atan(0.5) seen sideways rolls by exactly that angle.
        assert!((roll + 0.5f64.atan().to_degrees()).abs() < 1e-9, "{roll}");
        // At 45 degrees to the fall line the two share the tilt.
        let (p, r) = tilt_from_gradient(1.0, 0.0, std::f64::consts::FRAC_PI_4);
        assert!((p - (0.5f64.sqrt()).atan().to_degrees()).abs() < 1e-9);
        assert!(r < 0.0);
    }

    #[test]
    fn menger_curvature_of_a_circle() {
        let r = 2.0f64;
        let pt = |a: f64| [r * a.cos(), r * a.sin()];
        let k = menger(pt(0.0), pt(0.3), pt(0.6));
        assert!((k - 1.0 / r).abs() < 1e-12);
        assert!((menger(pt(0.6), pt(0.3), pt(0.0)) + 1.0 / r).abs() < 1e-12);
    }

    #[test]
    fn single_cell_path_repeats_the_point() {
        let t = Terrain::new(Grid::from_fn(2, 2, 1.0, [0.0, 0.0], |_, _| 1.0).unwrap());
        let tr = from_cells(&t, &[(0, 0)], 3);
        assert_eq!(tr.waypoints.len(), 3);
        assert_eq!(tr.length_3d_m, 0.0);
    }
}
