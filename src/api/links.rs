//! OpenAPI `links` from the responses that create a resource to the operations
//! that take its id, so generated clients and schemathesis' stateful phase can
//! follow a job or a terrain from the response that made it.

use utoipa::openapi::link::LinkBuilder;
use utoipa::openapi::{OpenApi, RefOr};

/// Operations that take a job's id, from `POST /v1/jobs` and `POST /v1/plan`.
const JOB_OPS: [(&str, &str); 13] = [
    ("get_job", "Read the job"),
    ("cancel_job", "Cancel the job"),
    ("job_events", "Follow the job's progress"),
    ("job_result", "The job's result in another form"),
    ("job_result_geojson", "The result as GeoJSON"),
    ("job_result_png", "The result as a PNG picture"),
    ("job_result_svg", "The result as an SVG picture"),
    ("job_result_csv", "A path job's waypoint table"),
    ("job_result_gpx", "A path job's GPX track"),
    ("job_result_kml", "A path job's KML track"),
    ("job_result_f32", "A reachability job's raw cost raster"),
    ("job_result_geotiff", "A reachability job's cost GeoTIFF"),
    (
        "job_path",
        "The path to a cell of a reachability job's raster",
    ),
];

/// Operations that take a terrain's id (and, for layers, a layer name).
const TERRAIN_OPS: [(&str, &str, Option<&str>); 8] = [
    ("get_terrain", "Read the terrain", None),
    ("delete_terrain", "Delete the terrain", None),
    ("render_terrain", "The terrain's map", None),
    ("render_terrain_svg", "The terrain's map as SVG", None),
    ("render_world_file", "The map's world file", None),
    ("get_layer", "A built-in layer", Some("slope")),
    ("put_layer", "Upload a hazard layer", Some("hazard")),
    ("delete_layer", "Delete that layer", Some("hazard")),
];

/// Adds the links to the creating responses (`POST /v1/jobs`, `POST /v1/plan`,
/// `POST /v1/terrains`), each passing the new resource's `id`.
pub fn add(doc: &mut OpenApi) {
    let link = |op: &str, what: &str, layer: Option<&str>| {
        let mut b = LinkBuilder::new()
            .operation_id(op)
            .parameter("id", "$response.body#/id")
            .description(what);
        if let Some(name) = layer {
            b = b.parameter("layer", name);
        }
        b.build()
    };
    for (path, statuses, terrain) in [
        ("/v1/jobs", &["202"][..], false),
        ("/v1/plan", &["200", "202"][..], false),
        ("/v1/terrains", &["200", "201"][..], true),
    ] {
        let Some(op) = doc.paths.paths.get_mut(path).and_then(|i| i.post.as_mut()) else {
            continue;
        };
        for status in statuses {
            let Some(RefOr::T(resp)) = op.responses.responses.get_mut(*status) else {
                continue;
            };
            if terrain {
                for &(op, what, layer) in &TERRAIN_OPS {
                    resp.links.insert(op.into(), link(op, what, layer).into());
                }
            } else {
                for &(op, what) in &JOB_OPS {
                    resp.links.insert(op.into(), link(op, what, None).into());
                }
            }
        }
    }
}
