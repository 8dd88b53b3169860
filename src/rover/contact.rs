//! Where the rover's six wheels meet the ground: bilinear heights under each wheel
//! and a least-squares plane through them, giving the body's height, pitch, roll
//! and tilt.

use crate::terrain::Grid;
use nalgebra::{Matrix3, Vector3};

/// Height under a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Ground {
    /// Bilinear height of the four surrounding cell centres; `outside` when the
    /// point lies beyond the outermost cell centres (the edge is extended there).
    Height { z: f64, outside: bool },
    /// A surrounding cell is missing (NaN): there is no ground to stand on.
    Missing,
}

/// Bilinear height at world `(x, y)`. Points within half a cell outside the
/// outermost centres still belong to the edge cells; farther out the edge is
/// extended and the point flagged `outside`.
pub fn height_at(grid: &Grid, x: f64, y: f64) -> Ground {
    let (fr, fc) = grid.fractional_cell(x, y);
    let (rows, cols) = (grid.rows() as f64, grid.cols() as f64);
    let outside = fr < -0.5 || fc < -0.5 || fr > rows - 0.5 || fc > cols - 0.5;
    let fr = fr.clamp(0.0, rows - 1.0);
    let fc = fc.clamp(0.0, cols - 1.0);
    let (r0, c0) = (fr.floor() as usize, fc.floor() as usize);
    let (r1, c1) = ((r0 + 1).min(grid.rows() - 1), (c0 + 1).min(grid.cols() - 1));
    let (tr, tc) = (fr - r0 as f64, fc - c0 as f64);
    let z = grid.heights();
    let mut sum = 0.0;
    for (r, wr) in [(r0, 1.0 - tr), (r1, tr)] {
        for (c, wc) in [(c0, 1.0 - tc), (c1, tc)] {
            let w = wr * wc;
            if w == 0.0 {
                continue;
            }
            let h = z[grid.index(r, c)];
            if h.is_nan() {
                return Ground::Missing;
            }
            sum += w * h;
        }
    }
    Ground::Height { z: sum, outside }
}

/// The ground plane under the rover, `z = z0 + gx (x - xc) + gy (y - yc)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    /// Height under the body centre, m.
    pub z: f64,
    /// Gradient dz/dx, dz/dy.
    pub gx: f64,
    pub gy: f64,
}

/// Body attitude on a plane for a heading (radians from +x).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Attitude {
    /// Nose up positive, radians: `atan(g_f)`.
    pub pitch: f64,
    /// Left side up positive, radians:
    /// `asin(g_l / sqrt((1 + g_f^2 + g_l^2)(1 + g_f^2)))`.
    pub roll: f64,
    /// Angle of the plane's normal to vertical, radians.
    pub tilt: f64,
}

impl Plane {
    pub fn attitude(&self, heading: f64) -> Attitude {
        let (s, c) = heading.sin_cos();
        let gf = self.gx * c + self.gy * s;
        let gl = -self.gx * s + self.gy * c;
        let roll_arg = gl / ((1.0 + gf * gf + gl * gl) * (1.0 + gf * gf)).sqrt();
        Attitude {
            pitch: gf.atan(),
            roll: roll_arg.clamp(-1.0, 1.0).asin(),
            tilt: self.gx.hypot(self.gy).atan(),
        }
    }
}

/// What the wheels found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// `None` when fewer than three wheels stand on ground in a non-degenerate
    /// pattern.
    pub plane: Option<Plane>,
    /// Wheels over missing cells.
    pub missing: usize,
    /// Wheels beyond the terrain's edge.
    pub outside: usize,
}

/// Fits the ground plane through the wheels' contact points given in world
/// coordinates, centred on `(xc, yc)` to keep the normal equations well scaled.
pub fn fit(grid: &Grid, centre: [f64; 2], wheels: &[[f64; 2]]) -> Contact {
    let mut ata = Matrix3::<f64>::zeros();
    let mut atb = Vector3::<f64>::zeros();
    let (mut missing, mut outside, mut used) = (0, 0, 0);
    for w in wheels {
        match height_at(grid, w[0], w[1]) {
            Ground::Missing => missing += 1,
            Ground::Height { z, outside: o } => {
                outside += usize::from(o);
                used += 1;
                let row = Vector3::new(1.0, w[0] - centre[0], w[1] - centre[1]);
                ata += row * row.transpose();
                atb += row * z;
            }
        }
    }
    let plane = if used >= 3 {
        // A collinear set has a singular matrix; its smallest pivot tells.
        let scale = ata.diagonal().max().max(1e-300);
        ata.cholesky().and_then(|ch| {
            let l = ch.l();
            let min_pivot = (0..3)
                .map(|i| l[(i, i)] * l[(i, i)])
                .fold(f64::MAX, f64::min);
            (min_pivot > 1e-9 * scale).then(|| {
                let sol = ch.solve(&atb);
                Plane {
                    z: sol[0],
                    gx: sol[1],
                    gy: sol[2],
                }
            })
        })
    } else {
        None
    };
    Contact {
        plane,
        missing,
        outside,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bilinear_is_exact_on_a_plane_and_sees_missing_cells() {
        let mut g = Grid::from_fn(4, 4, 0.5, [1.0, 2.0], |x, y| 2.0 * x - y + 3.0).unwrap();
        let Ground::Height { z, outside } = height_at(&g, 1.3, 2.9) else {
            panic!()
        };
        assert!((z - (2.6 - 2.9 + 3.0)).abs() < 1e-12 && !outside);
        assert!(matches!(
            height_at(&g, -5.0, 2.0),
            Ground::Height { outside: true, .. }
        ));
        g.set_missing(g.index(1, 1));
        assert_eq!(height_at(&g, 1.6, 2.6), Ground::Missing);
    }

    #[test]
    fn plane_fit_recovers_the_gradient() {
        let g = Grid::from_fn(20, 20, 0.25, [0.0, 0.0], |x, y| 0.3 * x + 0.1 * y).unwrap();
        let wheels = [
            [1.0, 1.0],
            [1.0, 2.0],
            [2.0, 1.0],
            [2.0, 2.0],
            [1.5, 1.2],
            [1.6, 1.9],
        ];
        let c = fit(&g, [1.5, 1.5], &wheels);
        let p = c.plane.unwrap();
        assert!((p.gx - 0.3).abs() < 1e-12 && (p.gy - 0.1).abs() < 1e-12);
        assert!((p.z - 0.6).abs() < 1e-12);
        let collinear = [[1.0, 1.0], [1.5, 1.5], [2.0, 2.0]];
        assert!(fit(&g, [1.5, 1.5], &collinear).plane.is_none());
    }
}
