//! The common Mars and Moon systems of the IAU 2015 planetary CRS registry (the
//! codes PROJ, GDAL and the USGS use: body number x 100 + projection; checked against
//! pyproj 3.7.2 / PROJ 9.5.1), as PROJ
//! strings on each body's reference sphere. Only the sphere-based (planetocentric)
//! entries are listed: they are what HiRISE, CTX, HRSC and LOLA products use.

use super::system::{Crs, CrsError};

/// A body of the table: NAIF number, name, reference sphere radius (m).
const BODIES: [(u32, &str, f64); 2] = [(499, "Mars", 3_396_190.0), (301, "Moon", 1_737_400.0)];

/// Projection suffixes: (last two digits, name, PROJ projection part).
const PROJECTIONS: [(u32, &str, &str); 7] = [
    (0, "Ocentric", "+proj=longlat"),
    (
        10,
        "Ocentric / Equirectangular, clon = 0",
        "+proj=eqc +lat_ts=0 +lat_0=0 +lon_0=0 +x_0=0 +y_0=0",
    ),
    (
        15,
        "Ocentric / Equirectangular, clon = 180",
        "+proj=eqc +lat_ts=0 +lat_0=0 +lon_0=180 +x_0=0 +y_0=0",
    ),
    (
        20,
        "Ocentric / Sinusoidal, clon = 0",
        "+proj=sinu +lon_0=0 +x_0=0 +y_0=0",
    ),
    (
        25,
        "Ocentric / Sinusoidal, clon = 180",
        "+proj=sinu +lon_0=180 +x_0=0 +y_0=0",
    ),
    (
        30,
        "Ocentric / North Polar",
        "+proj=stere +lat_0=90 +lon_0=0 +k=1 +x_0=0 +y_0=0",
    ),
    (
        35,
        "Ocentric / South Polar",
        "+proj=stere +lat_0=-90 +lon_0=0 +k=1 +x_0=0 +y_0=0",
    ),
];

/// The number of an IAU code (`IAU_2015:49910`, `IAU:49910`, `IAU2015:49910`),
/// already upper-cased.
pub fn code_number(code: &str) -> Option<u32> {
    let (auth, n) = code.split_once(':')?;
    if !matches!(auth, "IAU_2015" | "IAU" | "IAU2015") {
        return None;
    }
    n.trim_start_matches(':').trim().parse().ok()
}

/// The system with IAU 2015 code `n`.
pub fn crs(n: u32) -> Result<Crs, CrsError> {
    let (body, suffix) = (n / 100, n % 100);
    let b = BODIES.iter().find(|b| b.0 == body);
    let p = PROJECTIONS.iter().find(|p| p.0 == suffix);
    let (Some(&(_, body_name, r)), Some(&(_, proj_name, proj))) = (b, p) else {
        let known: Vec<String> = BODIES
            .iter()
            .flat_map(|b| {
                PROJECTIONS
                    .iter()
                    .map(move |p| (b.0 * 100 + p.0).to_string())
            })
            .collect();
        return Err(CrsError(format!(
            "IAU_2015:{n} is not one of the planetary systems this service knows ({}); give its PROJ string or WKT instead",
            known.join(", ")
        )));
    };
    let units = if suffix == 0 { "" } else { " +units=m" };
    let proj = format!("{proj} +R={r}{units} +no_defs");
    let name = format!("{body_name} (2015) - Sphere / {proj_name}");
    let mut c = Crs::from_proj(&proj, Some(&name), None, Some(format!("IAU_2015:{n}")))?;
    c.body = body_name.to_string();
    Ok(c)
}

/// The names of an IAU system's geographic CRS and datum (as the registry spells
/// them), for writers that carry names.
pub fn geographic_names(crs: &Crs) -> Option<(String, String)> {
    let n = crs
        .code
        .as_deref()?
        .strip_prefix("IAU_2015:")?
        .parse::<u32>()
        .ok()?;
    let (_, body, _) = BODIES.iter().find(|b| b.0 == n / 100)?;
    Some((
        format!("{body} (2015) - Sphere / Ocentric"),
        format!("{body} (2015) - Sphere"),
    ))
}

/// The IAU 2015 code of a system on a known body's sphere with this PROJ string,
/// if it is one of the table's (so a GeoTIFF's parameters find their code again).
pub fn find(proj: &str) -> Option<Crs> {
    let words = |s: &str| {
        let mut w: Vec<String> = s.split_whitespace().map(str::to_string).collect();
        w.sort();
        w
    };
    let want = words(proj);
    BODIES
        .iter()
        .flat_map(|b| PROJECTIONS.iter().map(move |p| b.0 * 100 + p.0))
        .filter_map(|n| crs(n).ok())
        .find(|c| words(&c.proj) == want)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_resolve_and_unknown_ones_list_the_known() {
        let c = Crs::parse("IAU_2015:49910").unwrap();
        assert_eq!(c.body, "Mars");
        assert_eq!(c.code.as_deref(), Some("IAU_2015:49910"));
        assert_eq!(c.urn(), "urn:ogc:def:crs:IAU_2015::49910");
        assert!(c.proj.contains("+proj=eqc") && c.proj.contains("+R=3396190"));
        assert!(Crs::parse("IAU:30100").unwrap().is_geographic());
        assert_eq!(Crs::parse("iau_2015:30130").unwrap().body, "Moon");
        let e = Crs::parse("IAU_2015:49999").unwrap_err();
        assert!(e.0.contains("49910"), "{e}");
        assert_eq!(find(&c.proj).unwrap().code, c.code);
    }
}
