//! A plan as a GeoJSON FeatureCollection for GIS and mission tools.
//!
//! RFC 7946 by default: WGS 84 longitude/latitude (z in metres) when the terrain
//! has an Earth CRS that can be transformed. `native` keeps the terrain's own x/y
//! and names the CRS in a top-level `crs` member (the GeoJSON 2008 convention GDAL
//! writes and reads); planetary terrains are always native, since RFC 7946 is
//! WGS 84 only. A terrain with no CRS keeps local x/y metres, and the `units`
//! member says so rather than letting a viewer assume WGS 84.

use super::geo::frame;
use crate::plan::PlanOutput;
use crate::terrain::crs::Crs;
use geojson::{Feature, FeatureCollection, Geometry, JsonObject, Value};
use serde_json::json;

fn object(v: serde_json::Value) -> JsonObject {
    match v {
        serde_json::Value::Object(m) => m,
        _ => JsonObject::new(),
    }
}

/// The path as a 3-D LineString (feature 0, with the path stats as properties),
/// then start and goal Points, then one Point per waypoint carrying its table row.
pub fn plan_feature_collection(
    plan: &PlanOutput,
    terrain_id: Option<&str>,
    crs: Option<&Crs>,
    native: bool,
) -> Result<FeatureCollection, String> {
    let f = frame(crs, native)?;
    let mut features = Vec::with_capacity(plan.waypoints.len() + 3);
    let line = plan
        .path
        .points
        .iter()
        .map(|p| f.point(*p))
        .collect::<Result<Vec<_>, _>>()?;
    let mut path_props = object(serde_json::to_value(&plan.path_stats).unwrap_or_default());
    path_props.insert("kind".into(), json!("path"));
    path_props.insert("cost".into(), json!(plan.path.cost));
    path_props.insert("optimal".into(), json!(plan.path.optimal));
    features.push(feature(Value::LineString(line), path_props));
    for (kind, e) in [("start", &plan.start), ("goal", &plan.goal)] {
        let props = object(json!({"kind": kind, "row": e.row, "col": e.col, "x": e.x, "y": e.y}));
        features.push(feature(Value::Point(f.point([e.x, e.y, e.z])?), props));
    }
    for (i, w) in plan.waypoints.iter().enumerate() {
        let mut props = object(serde_json::to_value(w).unwrap_or_default());
        props.insert("kind".into(), json!("waypoint"));
        props.insert("index".into(), json!(i));
        features.push(feature(Value::Point(f.point([w.x, w.y, w.z])?), props));
    }
    let mut members = f.members(crs);
    if let Some(id) = terrain_id {
        members.insert("terrain_id".into(), json!(id));
    }
    Ok(FeatureCollection {
        bbox: None,
        features,
        foreign_members: Some(members),
    })
}

fn feature(value: Value, properties: JsonObject) -> Feature {
    Feature {
        bbox: None,
        geometry: Some(Geometry::new(value)),
        id: None,
        properties: Some(properties),
        foreign_members: None,
    }
}
