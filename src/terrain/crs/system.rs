//! The CRS record a terrain keeps and reports, and what can be known from its PROJ
//! string alone.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// A coordinate reference system as a terrain reports it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Crs {
    /// Human name, e.g. `NAD83 / UTM zone 15N`.
    pub name: String,
    /// Unit of the horizontal axes: `metre` or `degree` (a terrain's own CRS is
    /// always `metre`: degree grids are reprojected on import).
    pub units: String,
    /// EPSG code, when the system is one.
    pub epsg: Option<u32>,
    /// Authority code when one is known: `EPSG:26915`, `IAU_2015:49910`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub code: Option<String>,
    /// The body whose surface the coordinates are on: `Earth`, `Mars`, `Moon`, or
    /// `unknown` (an ellipsoid this service does not recognise).
    pub body: String,
    /// The PROJ string this service transforms with.
    pub proj: String,
    /// WKT, when the source gave one or the EPSG tables hold one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wkt: Option<String>,
}

/// Why a CRS could not be understood.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct CrsError(pub String);

impl Crs {
    /// Whether the axes are angles (longitude, latitude) rather than lengths.
    pub fn is_geographic(&self) -> bool {
        self.units == "degree"
    }

    /// Whether the coordinates are on the Earth.
    pub fn is_earth(&self) -> bool {
        self.body == "Earth"
    }

    /// The URN GeoJSON's legacy `crs` member and GDAL use to name the system.
    pub fn urn(&self) -> String {
        match (&self.epsg, &self.code) {
            (Some(e), _) => format!("urn:ogc:def:crs:EPSG::{e}"),
            (None, Some(c)) => match c.split_once(':') {
                Some((auth, n)) => format!("urn:ogc:def:crs:{auth}::{n}"),
                None => c.clone(),
            },
            (None, None) => self.wkt.clone().unwrap_or_else(|| self.proj.clone()),
        }
    }

    /// Builds a CRS from a PROJ string, checking `proj4rs` can use it.
    pub fn from_proj(
        proj: &str,
        name: Option<&str>,
        wkt: Option<String>,
        code: Option<String>,
    ) -> Result<Self, CrsError> {
        let p = proj4rs::Proj::from_proj_string(proj)
            .map_err(|e| CrsError(format!("PROJ string `{proj}` is not usable: {e}")))?;
        let units = if p.is_latlong() { "degree" } else { "metre" };
        if !p.is_latlong() && (p.to_meter() - 1.0).abs() > 1e-12 {
            return Err(CrsError(format!(
                "the CRS's axes are in units of {} m; only metre (or degree) axes are read",
                p.to_meter()
            )));
        }
        let (a, _) = p.ellipse_parameters();
        let epsg = code
            .as_deref()
            .and_then(|c| c.strip_prefix("EPSG:"))
            .and_then(|n| n.parse().ok());
        Ok(Self {
            name: name.map(str::to_string).unwrap_or_else(|| proj.to_string()),
            units: units.to_string(),
            epsg,
            code,
            body: body_of(a).to_string(),
            proj: proj.to_string(),
            wkt,
        })
    }
}

/// Which body an ellipsoid's semi-major axis (m) belongs to.
fn body_of(a: f64) -> &'static str {
    match a {
        a if (6_300_000.0..6_400_000.0).contains(&a) => "Earth",
        a if (3_370_000.0..3_400_000.0).contains(&a) => "Mars",
        a if (1_730_000.0..1_740_000.0).contains(&a) => "Moon",
        _ => "unknown",
    }
}
