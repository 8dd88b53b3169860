//! Craters (bowl and raised rim) and rocks (small steep bumps), placed at random
//! by seed or listed explicitly, to add to any terrain.
//!
//! Random sizes follow the power laws seen on planetary surfaces: the number of
//! craters larger than R falls as R^-2, of rocks as R^-2.5, so small ones dominate.
//! Every feature touches only the cells near it, and the total work is bounded
//! before anything is computed, so a large `count` cannot stall the service.

use super::layer::{GenerateError, Geometry, Layer, finite, param, positive, within};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{RngCore, SeedableRng};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// Most random features one layer may place.
pub const MAX_FEATURES: usize = 1_000_000;

/// How far a crater's ejecta reaches, in crater radii.
const EJECTA_REACH: f64 = 3.0;

const CRATER_SALT: u64 = 0x6372_6174_6572_7300; // "craters\0"
const ROCK_SALT: u64 = 0x726f_636b_7300_0000; // "rocks\0"

fn unit(rng: &mut ChaCha8Rng) -> f64 {
    // 53 random bits in [0, 1).
    (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

/// A radius from a truncated power law N(> R) ~ R^-alpha on [lo, hi].
fn power_law(rng: &mut ChaCha8Rng, lo: f64, hi: f64, alpha: f64) -> f64 {
    if hi <= lo {
        return lo;
    }
    let u = unit(rng);
    let t = 1.0 - u * (1.0 - (lo / hi).powf(alpha));
    lo * t.powf(-1.0 / alpha)
}

/// Count from `count` or `density_per_m2` x area, bounded.
fn feature_count(
    count: Option<usize>,
    density: Option<f64>,
    default_density: f64,
    explicit: bool,
    g: &Geometry,
) -> Result<usize, GenerateError> {
    let n = match (count, density) {
        (Some(n), _) => n,
        (None, Some(d)) => {
            (within("density_per_m2", d, 0.0, 1e6)? * g.width_m() * g.height_m()).round() as usize
        }
        // An explicit list alone means just those features.
        (None, None) if explicit => 0,
        (None, None) => (default_density * g.width_m() * g.height_m()).round() as usize,
    };
    if n > MAX_FEATURES {
        return Err(param(
            if count.is_some() {
                "count"
            } else {
                "density_per_m2"
            },
            format!("{n} features, more than the {MAX_FEATURES} one layer may place"),
        ));
    }
    Ok(n)
}

/// Refuses a feature set whose footprints would cover the grid many times over.
fn bounded_work(
    field: &str,
    g: &Geometry,
    reaches: impl Iterator<Item = f64>,
) -> Result<(), GenerateError> {
    let cells = (g.rows * g.cols) as f64;
    let budget = 64.0 * cells + 16.0 * 1024.0 * 1024.0;
    let mut total = 0.0;
    for reach in reaches {
        let side = 2.0 * reach / g.cell_size + 1.0;
        total += (side * side).min(cells);
        if total > budget {
            return Err(param(
                field,
                "the features' footprints cover the grid more than 64 times over; use fewer or smaller ones",
            ));
        }
    }
    Ok(())
}

/// One crater.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Crater {
    /// Centre x, m (terrain frame).
    pub x: f64,
    /// Centre y, m (terrain frame).
    pub y: f64,
    /// Rim radius in metres.
    pub radius_m: f64,
    /// Rim crest to floor, metres (default `depth_ratio` x diameter).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub depth_m: Option<f64>,
    /// Rim height above the surroundings, metres (default `rim_ratio` x diameter).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rim_m: Option<f64>,
}

/// Impact craters: a parabolic bowl inside the rim, `rim + depth (rho^2 - 1)` at
/// `rho = d / R <= 1`, and ejecta falling off as `rho^-3` out to 3 radii.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CratersParams {
    /// Random seed (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Number of random craters (default: `density_per_m2` x area).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub count: Option<usize>,
    /// Random craters per square metre (default 0.004, ten on the default 50 m grid;
    /// none when only `craters` is given).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub density_per_m2: Option<f64>,
    /// Smallest random rim radius, metres (default 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_radius_m: Option<f64>,
    /// Largest random rim radius, metres (default 8, at most a sixth of the width).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_radius_m: Option<f64>,
    /// Depth over diameter (default 0.15, a degraded simple crater).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub depth_ratio: Option<f64>,
    /// Rim height over diameter (default 0.03).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rim_ratio: Option<f64>,
    /// Craters at given places, in addition to the random ones.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub craters: Option<Vec<Crater>>,
}

/// A crater ready to draw: centre, radius, depth, rim.
struct Bowl {
    x: f64,
    y: f64,
    r: f64,
    depth: f64,
    rim: f64,
}

impl Bowl {
    /// Height added at distance `d` from the centre.
    fn at(&self, d: f64) -> f64 {
        let rho = d / self.r;
        if rho <= 1.0 {
            self.rim + self.depth * (rho * rho - 1.0)
        } else if rho < EJECTA_REACH {
            let tail = EJECTA_REACH.powi(-3);
            self.rim * (rho.powi(-3) - tail) / (1.0 - tail)
        } else {
            0.0
        }
    }
}

struct Craters(Vec<Bowl>);
impl Layer for Craters {
    fn add_to(&self, g: &Geometry, z: &mut [f64]) {
        for b in &self.0 {
            let Some((rows, cols)) = g.cells_near(b.x, b.y, EJECTA_REACH * b.r) else {
                continue;
            };
            for r in rows {
                let dy = g.y(r) - b.y;
                for c in cols.clone() {
                    let dx = g.x(c) - b.x;
                    z[r * g.cols + c] += b.at((dx * dx + dy * dy).sqrt());
                }
            }
        }
    }
}

impl CratersParams {
    pub(super) fn resolve(&self, g: &Geometry) -> Result<Box<dyn Layer>, GenerateError> {
        let depth_ratio = within("depth_ratio", self.depth_ratio.unwrap_or(0.15), 0.0, 10.0)?;
        let rim_ratio = within("rim_ratio", self.rim_ratio.unwrap_or(0.03), 0.0, 10.0)?;
        let span = g.width_m().max(g.height_m());
        let min_r = positive("min_radius_m", self.min_radius_m.unwrap_or(1.0))?;
        let max_r = positive(
            "max_radius_m",
            self.max_radius_m
                .unwrap_or((span / 6.0).min(8.0).max(min_r)),
        )?;
        if max_r < min_r {
            return Err(param(
                "max_radius_m",
                format!("must be at least min_radius_m = {min_r} (got {max_r})"),
            ));
        }
        if max_r > span.max(g.cell_size) * 10.0 {
            return Err(param(
                "max_radius_m",
                format!("{max_r} m is far larger than the grid ({span} m)"),
            ));
        }
        let explicit = self.craters.as_deref().unwrap_or(&[]);
        let n = feature_count(
            self.count,
            self.density_per_m2,
            0.004,
            !explicit.is_empty(),
            g,
        )?;
        if explicit.len() > MAX_FEATURES {
            return Err(param("craters", format!("at most {MAX_FEATURES} craters")));
        }
        let mut bowls = Vec::with_capacity(n + explicit.len());
        for (i, c) in explicit.iter().enumerate() {
            let f = |n: &str| format!("craters[{i}].{n}");
            let r = positive(&f("radius_m"), c.radius_m)?;
            if r > span.max(g.cell_size) * 10.0 {
                return Err(param(
                    &f("radius_m"),
                    format!("{r} m is far larger than the grid ({span} m)"),
                ));
            }
            bowls.push(Bowl {
                x: finite(&f("x"), c.x)?,
                y: finite(&f("y"), c.y)?,
                r,
                depth: within(
                    &f("depth_m"),
                    c.depth_m.unwrap_or(depth_ratio * 2.0 * r),
                    0.0,
                    1e6,
                )?,
                rim: within(
                    &f("rim_m"),
                    c.rim_m.unwrap_or(rim_ratio * 2.0 * r),
                    0.0,
                    1e6,
                )?,
            });
        }
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed.unwrap_or(0) ^ CRATER_SALT);
        for _ in 0..n {
            let r = power_law(&mut rng, min_r, max_r, 2.0);
            let x = g.origin[0] + unit(&mut rng) * g.width_m();
            let y = g.origin[1] + unit(&mut rng) * g.height_m();
            bowls.push(Bowl {
                x,
                y,
                r,
                depth: depth_ratio * 2.0 * r,
                rim: rim_ratio * 2.0 * r,
            });
        }
        bounded_work(
            if n > 0 { "count" } else { "craters" },
            g,
            bowls.iter().map(|b| EJECTA_REACH * b.r),
        )?;
        Ok(Box::new(Craters(bowls)))
    }
}

/// One rock.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Rock {
    /// Centre x, m (terrain frame).
    pub x: f64,
    /// Centre y, m (terrain frame).
    pub y: f64,
    /// Radius at the base, metres.
    pub radius_m: f64,
    /// Height, metres (default `height_ratio` x diameter).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height_m: Option<f64>,
}

/// Rocks: half-ellipsoids `h sqrt(1 - rho^2)`. Where rocks overlap the taller one
/// wins, as a rock lies on the ground and not on another rock's air. A rock
/// narrower than a cell still raises the cell nearest its centre, since that is
/// what a DEM sample landing on it would show, and the step layer must see it.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RocksParams {
    /// Random seed (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Number of random rocks (default: `density_per_m2` x area).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub count: Option<usize>,
    /// Random rocks per square metre (default 0.02; none when only `rocks` is given).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub density_per_m2: Option<f64>,
    /// Smallest random radius, metres (default 0.1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_radius_m: Option<f64>,
    /// Largest random radius, metres (default 0.5).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_radius_m: Option<f64>,
    /// Height over diameter (default 0.5).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height_ratio: Option<f64>,
    /// Rocks at given places, in addition to the random ones.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rocks: Option<Vec<Rock>>,
}

struct Boulder {
    x: f64,
    y: f64,
    r: f64,
    h: f64,
}

struct Rocks(Vec<Boulder>);
impl Layer for Rocks {
    fn add_to(&self, g: &Geometry, z: &mut [f64]) {
        // The tallest rock at each cell, then added once.
        let mut top: std::collections::HashMap<usize, f64> = std::collections::HashMap::new();
        for b in &self.0 {
            let mut hit = false;
            if let Some((rows, cols)) = g.cells_near(b.x, b.y, b.r) {
                for r in rows {
                    let dy = g.y(r) - b.y;
                    for c in cols.clone() {
                        let dx = g.x(c) - b.x;
                        let rho2 = (dx * dx + dy * dy) / (b.r * b.r);
                        if rho2 < 1.0 {
                            let h = b.h * (1.0 - rho2).sqrt();
                            let e = top.entry(r * g.cols + c).or_insert(0.0);
                            *e = e.max(h);
                            hit = true;
                        }
                    }
                }
            }
            if !hit {
                let c = ((b.x - g.origin[0]) / g.cell_size).round();
                let r = ((b.y - g.origin[1]) / g.cell_size).round();
                if r >= 0.0 && c >= 0.0 && (r as usize) < g.rows && (c as usize) < g.cols {
                    let e = top.entry(r as usize * g.cols + c as usize).or_insert(0.0);
                    *e = e.max(b.h);
                }
            }
        }
        for (i, h) in top {
            z[i] += h;
        }
    }
}

impl RocksParams {
    pub(super) fn resolve(&self, g: &Geometry) -> Result<Box<dyn Layer>, GenerateError> {
        let ratio = within("height_ratio", self.height_ratio.unwrap_or(0.5), 0.0, 100.0)?;
        let min_r = positive("min_radius_m", self.min_radius_m.unwrap_or(0.1))?;
        let max_r = positive(
            "max_radius_m",
            self.max_radius_m.unwrap_or(0.5_f64.max(min_r)),
        )?;
        if max_r < min_r {
            return Err(param(
                "max_radius_m",
                format!("must be at least min_radius_m = {min_r} (got {max_r})"),
            ));
        }
        let span = g.width_m().max(g.height_m());
        if max_r > span.max(g.cell_size) * 10.0 {
            return Err(param(
                "max_radius_m",
                format!("{max_r} m is far larger than the grid ({span} m)"),
            ));
        }
        let explicit = self.rocks.as_deref().unwrap_or(&[]);
        let n = feature_count(
            self.count,
            self.density_per_m2,
            0.02,
            !explicit.is_empty(),
            g,
        )?;
        if explicit.len() > MAX_FEATURES {
            return Err(param("rocks", format!("at most {MAX_FEATURES} rocks")));
        }
        let mut rocks = Vec::with_capacity(n + explicit.len());
        for (i, k) in explicit.iter().enumerate() {
            let f = |n: &str| format!("rocks[{i}].{n}");
            let r = positive(&f("radius_m"), k.radius_m)?;
            if r > span.max(g.cell_size) * 10.0 {
                return Err(param(
                    &f("radius_m"),
                    format!("{r} m is far larger than the grid ({span} m)"),
                ));
            }
            rocks.push(Boulder {
                x: finite(&f("x"), k.x)?,
                y: finite(&f("y"), k.y)?,
                r,
                h: within(
                    &f("height_m"),
                    k.height_m.unwrap_or(ratio * 2.0 * r),
                    0.0,
                    1e6,
                )?,
            });
        }
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed.unwrap_or(0) ^ ROCK_SALT);
        for _ in 0..n {
            let r = power_law(&mut rng, min_r, max_r, 2.5);
            let x = g.origin[0] + unit(&mut rng) * g.width_m();
            let y = g.origin[1] + unit(&mut rng) * g.height_m();
            rocks.push(Boulder {
                x,
                y,
                r,
                h: ratio * 2.0 * r,
            });
        }
        bounded_work(
            if n > 0 { "count" } else { "rocks" },
            g,
            rocks.iter().map(|b| b.r),
        )?;
        Ok(Box::new(Rocks(rocks)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn geom(n: usize, s: f64) -> Geometry {
        Geometry {
            rows: n,
            cols: n,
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
    fn a_listed_crater_has_its_floor_rim_and_ejecta() {
        // 41 x 41 cells of 1 m; crater at (20, 20), R = 8, depth 2, rim 0.5.
        let g = geom(41, 1.0);
        let p = CratersParams {
            craters: Some(vec![Crater {
                x: 20.0,
                y: 20.0,
                radius_m: 8.0,
                depth_m: Some(2.0),
                rim_m: Some(0.5),
            }]),
            ..CratersParams::default()
        };
        let z = eval(p.resolve(&g).unwrap(), &g);
        let at = |r: usize, c: usize| z[r * 41 + c];
        // Floor: rim - depth.
        assert!((at(20, 20) + 1.5).abs() < 1e-12);
        // Rho = 0.5: 0.5 + 2 (0.25 - 1) = -1.
        assert!((at(20, 24) + 1.0).abs() < 1e-12);
        // On the rim crest.
        assert!((at(20, 28) - 0.5).abs() < 1e-12);
        // Rho = 2: 0.5 (1/8 - 1/27) / (1 - 1/27).
        let t = 1.0 / 27.0;
        assert!((at(20, 36) - 0.5 * (0.125 - t) / (1.0 - t)).abs() < 1e-12);
        // Beyond three radii: untouched.
        assert_eq!(at(0, 0), 0.0);
        // Listed craters alone: no random ones. Exactly the cells closer than three
        // radii (24 m) to the centre are touched.
        let near = (0..41 * 41)
            .filter(|i| {
                let (dr, dc) = (i / 41, i % 41);
                let (dy, dx) = (dr as f64 - 20.0, dc as f64 - 20.0);
                dx * dx + dy * dy < 24.0 * 24.0
            })
            .count();
        assert_eq!(z.iter().filter(|v| **v != 0.0).count(), near);
    }

    #[test]
    fn a_listed_rock_is_a_half_ellipsoid_and_a_thin_one_still_shows() {
        let g = geom(11, 0.5);
        let p = RocksParams {
            rocks: Some(vec![
                Rock {
                    x: 1.0,
                    y: 1.0,
                    radius_m: 1.0,
                    height_m: Some(0.8),
                },
                // Narrower than half a cell and off-centre: raises the nearest cell.
                Rock {
                    x: 4.1,
                    y: 4.1,
                    radius_m: 0.05,
                    height_m: Some(0.3),
                },
            ]),
            ..RocksParams::default()
        };
        let z = eval(p.resolve(&g).unwrap(), &g);
        let at = |r: usize, c: usize| z[r * 11 + c];
        assert!((at(2, 2) - 0.8).abs() < 1e-12);
        // 0.5 m from the centre: rho = 0.5.
        assert!((at(2, 3) - 0.8 * 0.75f64.sqrt()).abs() < 1e-12);
        assert_eq!(at(2, 4), 0.0);
        assert!((at(8, 8) - 0.3).abs() < 1e-12);
    }

    #[test]
    fn random_features_follow_count_density_and_bounds() {
        let g = geom(101, 0.5);
        let p = CratersParams {
            count: Some(5),
            seed: Some(2),
            ..CratersParams::default()
        };
        let a = eval(p.resolve(&g).unwrap(), &g);
        assert!(
            a.iter().any(|v| *v < 0.0),
            "bowls dig below the surroundings"
        );
        let p = CratersParams {
            count: Some(0),
            ..CratersParams::default()
        };
        assert!(eval(p.resolve(&g).unwrap(), &g).iter().all(|v| *v == 0.0));
        let p = RocksParams {
            count: Some(MAX_FEATURES + 1),
            ..RocksParams::default()
        };
        assert!(p.resolve(&g).is_err());
        let p = CratersParams {
            count: Some(5000),
            min_radius_m: Some(40.0),
            max_radius_m: Some(40.0),
            ..CratersParams::default()
        };
        let Err(GenerateError::Param { field, .. }) = p.resolve(&g) else {
            panic!()
        };
        assert_eq!(field, "count");
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        for _ in 0..1000 {
            let r = power_law(&mut rng, 1.0, 8.0, 2.0);
            assert!((1.0..=8.0).contains(&r));
        }
    }
}
