//! Between a terrain's x/y and longitude/latitude in degrees: WGS 84 on the Earth,
//! planetocentric degrees of the same body elsewhere.

use super::system::{Crs, CrsError};
use proj4rs::Proj;
use proj4rs::transform::transform;

/// Converts one point between two systems, in degrees where a side is angular.
fn convert(from: &Proj, to: &Proj, x: f64, y: f64) -> Result<(f64, f64), CrsError> {
    let mut p = if from.is_latlong() {
        (x.to_radians(), y.to_radians(), 0.0)
    } else {
        (x, y, 0.0)
    };
    transform(from, to, &mut p)
        .map_err(|e| CrsError(format!("cannot transform ({x}, {y}): {e}")))?;
    let out = if to.is_latlong() {
        (p.0.to_degrees(), p.1.to_degrees())
    } else {
        (p.0, p.1)
    };
    if out.0.is_finite() && out.1.is_finite() {
        Ok(out)
    } else {
        Err(CrsError(format!(
            "({x}, {y}) has no image in the target system"
        )))
    }
}

/// The transform between a system and its body's longitude/latitude.
#[derive(Clone)]
pub struct LonLat {
    native: Proj,
    geo: Proj,
    /// (a, b) of a non-Earth ellipsoid: latitudes are reported planetocentric.
    ocentric: Option<(f64, f64)>,
}

impl std::fmt::Debug for LonLat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LonLat").finish_non_exhaustive()
    }
}

impl LonLat {
    pub fn new(crs: &Crs) -> Result<Self, CrsError> {
        let native = Proj::from_proj_string(&crs.proj)
            .map_err(|e| CrsError(format!("PROJ string `{}` is not usable: {e}", crs.proj)))?;
        let (a, b) = native.ellipse_parameters();
        let (geo, ocentric) = if crs.is_earth() {
            ("+proj=longlat +datum=WGS84 +no_defs".to_string(), None)
        } else {
            let oc = ((a - b).abs() > 1e-9 * a).then_some((a, b));
            (format!("+proj=longlat +a={a} +b={b} +no_defs"), oc)
        };
        let geo = Proj::from_proj_string(&geo)
            .map_err(|e| CrsError(format!("no geographic system for `{}`: {e}", crs.proj)))?;
        Ok(Self {
            native,
            geo,
            ocentric,
        })
    }

    /// Longitude and latitude (degrees) of a point in the system.
    pub fn to_lonlat(&self, x: f64, y: f64) -> Result<(f64, f64), CrsError> {
        let (lon, lat) = convert(&self.native, &self.geo, x, y)?;
        Ok(match self.ocentric {
            // tan(centric) = (b/a)^2 tan(graphic).
            Some((a, b)) => (
                lon,
                ((b / a).powi(2) * lat.to_radians().tan())
                    .atan()
                    .to_degrees(),
            ),
            None => (lon, lat),
        })
    }

    /// The point of the system at a longitude and latitude (degrees).
    pub fn from_lonlat(&self, lon: f64, lat: f64) -> Result<(f64, f64), CrsError> {
        if !(lon.is_finite() && lat.is_finite() && (-90.0..=90.0).contains(&lat)) {
            return Err(CrsError(format!(
                "({lon}, {lat}) is not a longitude and latitude in degrees"
            )));
        }
        let lat = match self.ocentric {
            Some((a, b)) => ((a / b).powi(2) * lat.to_radians().tan())
                .atan()
                .to_degrees(),
            None => lat,
        };
        convert(&self.geo, &self.native, lon, lat)
    }
}

impl Crs {
    /// The lon/lat transform for this system, or why there is none.
    pub fn lonlat(&self) -> Result<LonLat, CrsError> {
        LonLat::new(self)
    }
}

/// A transform between two systems, for reprojecting grids.
#[derive(Clone)]
pub struct Between {
    from: Proj,
    to: Proj,
}

impl Between {
    pub fn new(from: &Crs, to: &Crs) -> Result<Self, CrsError> {
        let p = |c: &Crs| {
            Proj::from_proj_string(&c.proj)
                .map_err(|e| CrsError(format!("PROJ string `{}` is not usable: {e}", c.proj)))
        };
        Ok(Self {
            from: p(from)?,
            to: p(to)?,
        })
    }

    pub fn apply(&self, x: f64, y: f64) -> Result<(f64, f64), CrsError> {
        convert(&self.from, &self.to, x, y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_and_refuses_non_angles() {
        let c = Crs::parse("EPSG:26915").unwrap();
        let t = c.lonlat().unwrap();
        let (lon, lat) = t.to_lonlat(429_452.0, 5_150_685.0).unwrap();
        assert!(
            (-94.0..-93.0).contains(&lon) && (46.0..47.0).contains(&lat),
            "{lon} {lat}"
        );
        let (x, y) = t.from_lonlat(lon, lat).unwrap();
        assert!((x - 429_452.0).abs() < 1e-6 && (y - 5_150_685.0).abs() < 1e-6);
        assert!(t.from_lonlat(0.0, 91.0).is_err());
        let m = Crs::parse("IAU_2015:49910").unwrap().lonlat().unwrap();
        // Equirectangular on a sphere: x = R lon, y = R lat.
        let (lon, lat) = m.to_lonlat(3_396_190.0 * 0.1, 3_396_190.0 * 0.05).unwrap();
        assert!(
            (lon - 0.1f64.to_degrees()).abs() < 1e-9 && (lat - 0.05f64.to_degrees()).abs() < 1e-9
        );
    }
}
