//! A plan as a GeoJSON FeatureCollection for GIS and mission tools.
//!
//! Coordinates are the terrain's own x/y metres (east, north) with z the height:
//! uploads carry no georeference yet, so no CRS is claimed; the collection's
//! `units` foreign member says so rather than letting a viewer assume WGS 84.

use crate::plan::PlanOutput;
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
pub fn plan_feature_collection(plan: &PlanOutput, terrain_id: Option<&str>) -> FeatureCollection {
    let mut features = Vec::with_capacity(plan.waypoints.len() + 3);
    let line: Vec<Vec<f64>> = plan.path.points.iter().map(|p| p.to_vec()).collect();
    let mut path_props = object(serde_json::to_value(&plan.path_stats).unwrap_or_default());
    path_props.insert("kind".into(), json!("path"));
    path_props.insert("cost".into(), json!(plan.path.cost));
    path_props.insert("optimal".into(), json!(plan.path.optimal));
    features.push(feature(Value::LineString(line), path_props));
    for (kind, e) in [("start", &plan.start), ("goal", &plan.goal)] {
        let props = object(json!({"kind": kind, "row": e.row, "col": e.col}));
        features.push(feature(Value::Point(vec![e.x, e.y, e.z]), props));
    }
    for (i, w) in plan.waypoints.iter().enumerate() {
        let mut props = object(serde_json::to_value(w).unwrap_or_default());
        props.insert("kind".into(), json!("waypoint"));
        props.insert("index".into(), json!(i));
        features.push(feature(Value::Point(vec![w.x, w.y, w.z]), props));
    }
    let mut members = object(json!({"units": "terrain x/y metres (east, north), z metres"}));
    if let Some(id) = terrain_id {
        members.insert("terrain_id".into(), json!(id));
    }
    FeatureCollection {
        bbox: None,
        features,
        foreign_members: Some(members),
    }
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
