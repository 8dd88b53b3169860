//! Closed-form shapes: the thesis preset, planes, ramps, sine waves, MATLAB's peaks
//! and Gaussian hills. Each is evaluated at cell centres and added to the heights.

use super::layer::{GenerateError, Geometry, Layer, finite, param, positive};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// Evaluates `f(row, col)` at every cell and adds it, one row per task.
fn add_fn(g: &Geometry, z: &mut [f64], f: impl Fn(usize, usize) -> f64 + Sync) {
    z.par_chunks_mut(g.cols).enumerate().for_each(|(r, row)| {
        for (c, out) in row.iter_mut().enumerate() {
            *out += f(r, c);
        }
    });
}

/// A tilt in degrees as its tangent; must lie strictly between -90 and 90.
fn tilt(field: &str, deg: Option<f64>) -> Result<f64, GenerateError> {
    let d = deg.unwrap_or(0.0);
    if !(d.is_finite() && d.abs() < 90.0) {
        return Err(param(
            field,
            format!("must lie strictly between -90 and 90 degrees (got {d})"),
        ));
    }
    Ok(d.to_radians().tan())
}

/// The source thesis's A* terrain: sin X + cos Y + MATLAB peaks + four Gaussian
/// hills over X, Y in [0, 10], laid on `extent_m` x `extent_m` metres
/// (`terrain-presets.md`). As a base, cells are square, so `rows` must equal
/// `cols`; as an added layer it is stretched over the base grid.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ThesisParams {}

/// MATLAB's `peaks(u, v)`.
pub fn peaks(u: f64, v: f64) -> f64 {
    3.0 * (1.0 - u).powi(2) * (-u * u - (v + 1.0).powi(2)).exp()
        - 10.0 * (u / 5.0 - u.powi(3) - v.powi(5)) * (-u * u - v * v).exp()
        - (1.0 / 3.0) * (-(u + 1.0).powi(2) - v * v).exp()
}

/// The thesis preset's four hills: (x_i, y_i, h_i, s_i) in unit coordinates.
const THESIS_HILLS: [(f64, f64, f64, f64); 4] = [
    (2.5, 7.5, 3.0, 0.8),
    (7.5, 2.5, 3.0, 0.8),
    (5.0, 5.0, 2.5, 1.0),
    (8.0, 8.0, 2.0, 0.7),
];

/// Height of the thesis shape at unit coordinates (X, Y) in [0, 10]^2.
pub fn thesis_height(x: f64, y: f64) -> f64 {
    let (u, v) = (0.6 * (x - 5.0), 0.6 * (y - 5.0));
    let hills: f64 = THESIS_HILLS
        .iter()
        .map(|&(xi, yi, hi, si)| {
            hi * (-((x - xi).powi(2) + (y - yi).powi(2)) / (2.0 * si * si)).exp()
        })
        .sum();
    x.sin() + y.cos() + peaks(u, v) + hills
}

struct Thesis;
impl Layer for Thesis {
    fn add_to(&self, g: &Geometry, z: &mut [f64]) {
        let (nr, nc) = ((g.rows - 1) as f64, (g.cols - 1) as f64);
        // Y = 10 r / (rows - 1) exactly as the preset says, not via y / extent.
        add_fn(g, z, |r, c| {
            thesis_height(10.0 * c as f64 / nc, 10.0 * r as f64 / nr)
        });
    }
}

impl ThesisParams {
    pub(super) fn resolve(&self, _: &Geometry) -> Result<Box<dyn Layer>, GenerateError> {
        Ok(Box::new(Thesis))
    }
}

/// Flat or tilted ground: `z = z0 + x tan(tilt_x) + y tan(tilt_y)`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PlaneParams {
    /// Rise along +x in degrees (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tilt_x_deg: Option<f64>,
    /// Rise along +y in degrees (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tilt_y_deg: Option<f64>,
    /// Height at x = y = 0 in metres (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z0: Option<f64>,
}

struct Plane {
    tx: f64,
    ty: f64,
    z0: f64,
}
impl Layer for Plane {
    fn add_to(&self, g: &Geometry, z: &mut [f64]) {
        add_fn(g, z, |r, c| self.z0 + g.x(c) * self.tx + g.y(r) * self.ty);
    }
}

impl PlaneParams {
    pub(super) fn resolve(&self, _: &Geometry) -> Result<Box<dyn Layer>, GenerateError> {
        Ok(Box::new(Plane {
            tx: tilt("tilt_x_deg", self.tilt_x_deg)?,
            ty: tilt("tilt_y_deg", self.tilt_y_deg)?,
            z0: finite("z0", self.z0.unwrap_or(0.0))?,
        }))
    }
}

/// Flat ground, a ramp of `slope_deg` rising along `direction_deg`, flat again:
/// a test of slope limits with a known answer.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RampParams {
    /// Ramp slope in degrees, 0 <= slope < 90 (default 15).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slope_deg: Option<f64>,
    /// Direction the ramp rises towards, degrees counter-clockwise from +x
    /// (default 0: rising eastwards).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub direction_deg: Option<f64>,
    /// Where the ramp starts, metres along the direction from the grid's first
    /// cell along it (default: a third of the way across).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_m: Option<f64>,
    /// Horizontal length of the ramp, metres (default: a third of the way across).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length_m: Option<f64>,
    /// Height of the ground before the ramp (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z0: Option<f64>,
}

struct Ramp {
    cos: f64,
    sin: f64,
    d0: f64,
    start: f64,
    length: f64,
    tan: f64,
    z0: f64,
}
impl Layer for Ramp {
    fn add_to(&self, g: &Geometry, z: &mut [f64]) {
        add_fn(g, z, |r, c| {
            let d = g.x(c) * self.cos + g.y(r) * self.sin - self.d0;
            self.z0 + self.tan * (d - self.start).clamp(0.0, self.length)
        });
    }
}

impl RampParams {
    pub(super) fn resolve(&self, g: &Geometry) -> Result<Box<dyn Layer>, GenerateError> {
        let slope = self.slope_deg.unwrap_or(15.0);
        if !(slope.is_finite() && (0.0..90.0).contains(&slope)) {
            return Err(param(
                "slope_deg",
                format!("must lie in 0 <= slope < 90 degrees (got {slope})"),
            ));
        }
        let dir = finite("direction_deg", self.direction_deg.unwrap_or(0.0))?.to_radians();
        let (sin, cos) = dir.sin_cos();
        // Distances along the direction of the four corner centres.
        let along = |x: f64, y: f64| x * cos + y * sin;
        let (x1, y1) = (g.x(g.cols - 1), g.y(g.rows - 1));
        let corners = [
            along(g.origin[0], g.origin[1]),
            along(x1, g.origin[1]),
            along(g.origin[0], y1),
            along(x1, y1),
        ];
        let d0 = corners.iter().copied().fold(f64::INFINITY, f64::min);
        let span = corners.iter().copied().fold(f64::NEG_INFINITY, f64::max) - d0;
        let start = finite("start_m", self.start_m.unwrap_or(span / 3.0))?;
        let length = self.length_m.unwrap_or(span / 3.0);
        if !(length.is_finite() && length >= 0.0) {
            return Err(param(
                "length_m",
                format!("must be a finite number >= 0 (got {length})"),
            ));
        }
        Ok(Box::new(Ramp {
            cos,
            sin,
            d0,
            start,
            length,
            tan: slope.to_radians().tan(),
            z0: finite("z0", self.z0.unwrap_or(0.0))?,
        }))
    }
}

/// Sine waves: `z = A sin(2 pi d / wavelength + phase)` along `direction_deg`, plus
/// the same wave across it when `crossed` (an egg-crate).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SineParams {
    /// Amplitude in metres (default 0.5).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub amplitude_m: Option<f64>,
    /// Wavelength in metres (default 10).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wavelength_m: Option<f64>,
    /// Direction of travel of the wave, degrees from +x (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub direction_deg: Option<f64>,
    /// Phase in degrees (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phase_deg: Option<f64>,
    /// Add the perpendicular wave too (default false).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub crossed: Option<bool>,
}

struct Sine {
    a: f64,
    k: f64,
    cos: f64,
    sin: f64,
    phase: f64,
    crossed: bool,
}
impl Layer for Sine {
    fn add_to(&self, g: &Geometry, z: &mut [f64]) {
        add_fn(g, z, |r, c| {
            let (x, y) = (g.x(c), g.y(r));
            let along = x * self.cos + y * self.sin;
            let mut h = self.a * (self.k * along + self.phase).sin();
            if self.crossed {
                let across = -x * self.sin + y * self.cos;
                h += self.a * (self.k * across + self.phase).sin();
            }
            h
        });
    }
}

impl SineParams {
    pub(super) fn resolve(&self, _: &Geometry) -> Result<Box<dyn Layer>, GenerateError> {
        let dir = finite("direction_deg", self.direction_deg.unwrap_or(0.0))?.to_radians();
        Ok(Box::new(Sine {
            a: finite("amplitude_m", self.amplitude_m.unwrap_or(0.5))?,
            k: std::f64::consts::TAU / positive("wavelength_m", self.wavelength_m.unwrap_or(10.0))?,
            cos: dir.cos(),
            sin: dir.sin(),
            phase: finite("phase_deg", self.phase_deg.unwrap_or(0.0))?.to_radians(),
            crossed: self.crossed.unwrap_or(false),
        }))
    }
}

/// MATLAB's `peaks` over u, v in [-3, 3] stretched across the grid, times `scale`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PeaksParams {
    /// Height multiplier (default 1: heights about -6.5 ... 8.1 m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<f64>,
}

struct Peaks {
    scale: f64,
}
impl Layer for Peaks {
    fn add_to(&self, g: &Geometry, z: &mut [f64]) {
        let (nr, nc) = ((g.rows - 1) as f64, (g.cols - 1) as f64);
        add_fn(g, z, |r, c| {
            self.scale * peaks(-3.0 + 6.0 * c as f64 / nc, -3.0 + 6.0 * r as f64 / nr)
        });
    }
}

impl PeaksParams {
    pub(super) fn resolve(&self, _: &Geometry) -> Result<Box<dyn Layer>, GenerateError> {
        Ok(Box::new(Peaks {
            scale: finite("scale", self.scale.unwrap_or(1.0))?,
        }))
    }
}

/// One Gaussian hill (a negative height makes a hollow).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Hill {
    /// Centre x, m (terrain frame).
    pub x: f64,
    /// Centre y, m (terrain frame).
    pub y: f64,
    /// Height at the centre, metres.
    pub height_m: f64,
    /// Standard deviation of the Gaussian, metres.
    pub sigma_m: f64,
}

/// A sum of Gaussian hills `h exp(-d^2 / (2 sigma^2))`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct HillsParams {
    /// The hills (default: one 5 m hill in the middle, sigma a sixth of the width).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hills: Option<Vec<Hill>>,
}

struct Hills(Vec<Hill>);
impl Layer for Hills {
    fn add_to(&self, g: &Geometry, z: &mut [f64]) {
        for h in &self.0 {
            // Beyond 8 sigma a hill adds less than 1e-13 of its height.
            let reach = 8.0 * h.sigma_m;
            let Some((rows, cols)) = g.cells_near(h.x, h.y, reach) else {
                continue;
            };
            let k = -1.0 / (2.0 * h.sigma_m * h.sigma_m);
            for r in rows {
                let dy = g.y(r) - h.y;
                for c in cols.clone() {
                    let dx = g.x(c) - h.x;
                    z[r * g.cols + c] += h.height_m * ((dx * dx + dy * dy) * k).exp();
                }
            }
        }
    }
}

impl HillsParams {
    pub(super) fn resolve(&self, g: &Geometry) -> Result<Box<dyn Layer>, GenerateError> {
        let hills = match &self.hills {
            Some(h) => h.clone(),
            None => vec![Hill {
                x: g.origin[0] + g.width_m() / 2.0,
                y: g.origin[1] + g.height_m() / 2.0,
                height_m: 5.0,
                sigma_m: g.width_m().max(g.height_m()) / 6.0,
            }],
        };
        for (i, h) in hills.iter().enumerate() {
            let f = |n: &str| format!("hills[{i}].{n}");
            finite(&f("x"), h.x)?;
            finite(&f("y"), h.y)?;
            finite(&f("height_m"), h.height_m)?;
            positive(&f("sigma_m"), h.sigma_m)?;
        }
        if hills.len() > 100_000 {
            return Err(param("hills", "at most 100000 hills"));
        }
        Ok(Box::new(Hills(hills)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn geom(rows: usize, cols: usize, s: f64) -> Geometry {
        Geometry {
            rows,
            cols,
            cell_size: s,
            origin: [0.0, 0.0],
        }
    }

    fn eval(layer: Box<dyn Layer>, g: &Geometry) -> Vec<f64> {
        let mut z = vec![0.0; g.rows * g.cols];
        layer.add_to(g, &mut z);
        z
    }

    #[test]
    fn ramp_is_flat_then_at_its_slope_then_flat() {
        // 31 columns of 1 m: span 30 m, ramp from 10 m to 20 m at 30 degrees.
        let g = geom(3, 31, 1.0);
        let p = RampParams {
            slope_deg: Some(30.0),
            ..RampParams::default()
        };
        let z = eval(p.resolve(&g).unwrap(), &g);
        let t = 30f64.to_radians().tan();
        assert_eq!(z[5], 0.0);
        assert!((z[15] - 5.0 * t).abs() < 1e-12);
        assert!((z[25] - 10.0 * t).abs() < 1e-12);
        assert_eq!(z[31 + 15], z[15], "constant across the ramp");
    }

    #[test]
    fn sine_and_hills_have_their_hand_computed_values() {
        let g = geom(2, 11, 1.0);
        let p = SineParams {
            amplitude_m: Some(2.0),
            wavelength_m: Some(4.0),
            ..SineParams::default()
        };
        let z = eval(p.resolve(&g).unwrap(), &g);
        // x = 1 is a quarter wavelength: the crest; x = 3 the trough.
        assert!((z[1] - 2.0).abs() < 1e-12);
        assert!((z[3] + 2.0).abs() < 1e-12);
        let h = HillsParams {
            hills: Some(vec![Hill {
                x: 5.0,
                y: 0.0,
                height_m: 3.0,
                sigma_m: 2.0,
            }]),
        };
        let z = eval(h.resolve(&g).unwrap(), &g);
        assert!((z[5] - 3.0).abs() < 1e-12);
        // 2 m away: 3 exp(-4/8).
        assert!((z[7] - 3.0 * (-0.5f64).exp()).abs() < 1e-12);
        // One row up (1 m) and 2 m across: 3 exp(-5/8).
        assert!((z[11 + 7] - 3.0 * (-5.0f64 / 8.0).exp()).abs() < 1e-12);
    }
}
