//! Which coordinates a result file is written in, and the GPS formats (GPX, KML),
//! which exist only in WGS 84 longitude/latitude.

use crate::plan::PlanOutput;
use crate::terrain::crs::{Crs, LonLat};

/// The coordinates of a written file.
pub enum Frame {
    /// No CRS: the terrain's local x/y metres.
    Local,
    /// The terrain's own CRS.
    Native,
    /// WGS 84 longitude/latitude degrees.
    Wgs84(Box<LonLat>),
}

/// Longitude/latitude where the CRS is an Earth one and `native` was not asked
/// for; the terrain's own coordinates otherwise.
pub fn frame(crs: Option<&Crs>, native: bool) -> Result<Frame, String> {
    Ok(match crs {
        None => Frame::Local,
        Some(c) if native || !c.is_earth() => Frame::Native,
        Some(c) => Frame::Wgs84(Box::new(c.lonlat().map_err(|e| e.0)?)),
    })
}

impl Frame {
    /// `[x, y, z]` of the terrain as this frame's `[x, y, z]` (z stays metres).
    pub fn point(&self, [x, y, z]: [f64; 3]) -> Result<Vec<f64>, String> {
        match self {
            Frame::Wgs84(t) => {
                let (lon, lat) = t.to_lonlat(x, y).map_err(|e| e.0)?;
                Ok(vec![lon, lat, z])
            }
            _ => Ok(vec![x, y, z]),
        }
    }

    /// A FeatureCollection's top-level members for this frame: `units`, and the
    /// CRS by name when native (the GeoJSON 2008 convention GDAL reads).
    pub fn members(&self, crs: Option<&Crs>) -> geojson::JsonObject {
        let mut m = geojson::JsonObject::new();
        m.insert("units".into(), serde_json::json!(self.describe()));
        if let (Frame::Native, Some(c)) = (self, crs) {
            m.insert(
                "crs".into(),
                serde_json::json!({"type": "name", "properties": {"name": c.urn()}}),
            );
        }
        m
    }

    pub fn describe(&self) -> &'static str {
        match self {
            Frame::Local => "local x/y metres (east, north): the terrain has no CRS; z metres",
            Frame::Native => "the terrain's CRS (see `crs`), z metres",
            Frame::Wgs84(_) => "WGS 84 longitude/latitude degrees (RFC 7946), z metres",
        }
    }
}

/// A path in WGS 84 `[lon, lat, z]`, and its start and goal.
type Wgs84Path = (Vec<[f64; 3]>, [[f64; 3]; 2]);

/// The path and endpoints in WGS 84, or why a GPS format cannot hold them.
fn wgs84(plan: &PlanOutput, crs: Option<&Crs>) -> Result<Wgs84Path, String> {
    let t = match (frame(crs, false)?, crs) {
        (Frame::Wgs84(t), _) => t,
        (_, Some(c)) => {
            return Err(format!(
                "GPX and KML are WGS 84 formats; this terrain is on {} ({}): use format=geojson",
                c.body, c.name
            ));
        }
        (_, None) => {
            return Err(
                "the terrain has no CRS, so the path has no longitude/latitude: upload it with crs=..., or use format=geojson"
                    .into(),
            );
        }
    };
    let ll = |[x, y, z]: [f64; 3]| -> Result<[f64; 3], String> {
        let (lon, lat) = t.to_lonlat(x, y).map_err(|e| e.0)?;
        Ok([lon, lat, z])
    };
    let path = plan
        .path
        .points
        .iter()
        .map(|p| ll(*p))
        .collect::<Result<Vec<_>, _>>()?;
    let ends = [
        ll([plan.start.x, plan.start.y, plan.start.z])?,
        ll([plan.goal.x, plan.goal.y, plan.goal.z])?,
    ];
    Ok((path, ends))
}

/// The path as a GPX 1.1 track, with start and goal as waypoints.
pub fn gpx(plan: &PlanOutput, crs: Option<&Crs>) -> Result<Vec<u8>, String> {
    let (path, ends) = wgs84(plan, crs)?;
    let wpt = |[lon, lat, z]: [f64; 3], name: Option<&str>| {
        let mut w = gpx::Waypoint::new(geo_types::Point::new(lon, lat));
        w.elevation = Some(z);
        w.name = name.map(str::to_string);
        w
    };
    let track = gpx::Track {
        name: Some("rover-planner path".into()),
        segments: vec![gpx::TrackSegment {
            points: path.iter().map(|p| wpt(*p, None)).collect(),
        }],
        ..gpx::Track::default()
    };
    let doc = gpx::Gpx {
        version: gpx::GpxVersion::Gpx11,
        creator: Some("rover-planner".into()),
        waypoints: vec![wpt(ends[0], Some("start")), wpt(ends[1], Some("goal"))],
        tracks: vec![track],
        ..gpx::Gpx::default()
    };
    let mut out = Vec::new();
    gpx::write(&doc, &mut out).map_err(|e| format!("cannot write GPX: {e}"))?;
    Ok(out)
}

/// The path as a KML 2.2 document: a LineString placemark and start and goal points.
pub fn kml(plan: &PlanOutput, crs: Option<&Crs>) -> Result<Vec<u8>, String> {
    use kml::types::{AltitudeMode, Coord, Geometry, LineString, Placemark, Point};
    let (path, ends) = wgs84(plan, crs)?;
    let coord = |[x, y, z]: [f64; 3]| Coord { x, y, z: Some(z) };
    let placemark = |name: &str, geometry: Geometry| {
        kml::Kml::Placemark(Placemark {
            name: Some(name.to_string()),
            geometry: Some(geometry),
            ..Placemark::default()
        })
    };
    let line = LineString {
        coords: path.iter().map(|p| coord(*p)).collect(),
        tessellate: true,
        altitude_mode: AltitudeMode::ClampToGround,
        ..LineString::default()
    };
    let point = |p: [f64; 3]| Geometry::Point(Point::from(coord(p)));
    let doc = kml::Kml::KmlDocument(kml::KmlDocument {
        version: kml::KmlVersion::V22,
        // The writer takes the namespace from the attributes, not the version.
        attrs: [(
            "xmlns".to_string(),
            "http://www.opengis.net/kml/2.2".to_string(),
        )]
        .into(),
        elements: vec![kml::Kml::Document {
            attrs: Default::default(),
            elements: vec![
                placemark("path", Geometry::LineString(line)),
                placemark("start", point(ends[0])),
                placemark("goal", point(ends[1])),
            ],
        }],
    });
    let mut out = b"<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n".to_vec();
    kml::KmlWriter::from_writer(&mut out)
        .write(&doc)
        .map_err(|e| format!("cannot write KML: {e}"))?;
    Ok(out)
}
