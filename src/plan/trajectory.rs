//! Turning a path into what a rover team reads: 3-D points, lengths, and the
//! thesis's waypoint/slope table resampled evenly along the 3-D length.

use crate::terrain::Terrain;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// One row of the waypoint table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Waypoint {
    /// Position in metres (terrain coordinates).
    pub x: f64,
    pub y: f64,
    pub z: f64,
    /// Arc length along the path's 3-D polyline from the start, metres.
    pub s_m: f64,
    /// Direction of travel, degrees counter-clockwise from +x (east).
    pub heading_deg: f64,
    /// Terrain slope angle at this point, degrees (normal interpolated bilinearly).
    pub slope_deg: f64,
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
        waypoints.push(Waypoint {
            x: pos[0],
            y: pos[1],
            z: pos[2],
            s_m: target,
            heading_deg: heading,
            slope_deg: slope_at(terrain, pos[0], pos[1]),
        });
    }
    Trajectory {
        points,
        length_2d_m: length_2d,
        length_3d_m: total,
        waypoints,
    }
}

/// Terrain slope at a world point: the normals of the (up to four) surrounding
/// cells that have one, blended bilinearly and renormalised. At a cell centre this
/// is exactly that cell's slope.
pub fn slope_at(terrain: &Terrain, x: f64, y: f64) -> f64 {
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
            let m = terrain.layers.normals[grid.index(r, c)];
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
        return f64::NAN;
    }
    (n[2] / len).clamp(-1.0, 1.0).acos().to_degrees()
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
        }
    }

    #[test]
    fn single_cell_path_repeats_the_point() {
        let t = Terrain::new(Grid::from_fn(2, 2, 1.0, [0.0, 0.0], |_, _| 1.0).unwrap());
        let tr = from_cells(&t, &[(0, 0)], 3);
        assert_eq!(tr.waypoints.len(), 3);
        assert_eq!(tr.length_3d_m, 0.0);
    }
}
