//! The committed OpenAPI document is the one the code generates and serves.
//! Regenerate with `UPDATE_OPENAPI=1 cargo test --test openapi`.

mod common;

use serde_json::Value;
use std::process::Command;

const COMMITTED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/openapi/openapi.json");

#[test]
fn committed_document_matches_the_code() {
    let generated = rover_planner::api::openapi_json();
    if std::env::var_os("UPDATE_OPENAPI").is_some() {
        std::fs::write(COMMITTED, &generated).unwrap();
    }
    let committed = std::fs::read_to_string(COMMITTED).expect("openapi/openapi.json exists");
    assert!(
        committed == generated,
        "openapi/openapi.json is stale: run `UPDATE_OPENAPI=1 cargo test --test openapi`"
    );
    let doc: serde_json::Value = serde_json::from_str(&generated).unwrap();
    assert!(doc["openapi"].as_str().unwrap().starts_with("3.1"));
    for path in [
        "/v1/jobs",
        "/v1/jobs/{id}",
        "/v1/terrains",
        "/healthz",
        "/readyz",
    ] {
        assert!(doc["paths"].get(path).is_some(), "{path} missing");
    }
}

fn has_description(schema: &Value) -> bool {
    schema
        .get("description")
        .and_then(Value::as_str)
        .is_some_and(|d| !d.trim().is_empty())
}

/// A field's doc comment, wherever utoipa 5 puts it: on the property, or, for a
/// reference that is nullable or has a default, beside the `$ref` inside the `oneOf`
/// the property wraps it in (`{"oneOf": [{"type": "null"}, {"$ref": ..,
/// "description": ..}]}`).
fn property_described(prop: &Value) -> bool {
    has_description(prop)
        || ["oneOf", "allOf", "anyOf"].iter().any(|key| {
            prop.get(*key).and_then(Value::as_array).is_some_and(|xs| {
                xs.iter()
                    .any(|x| x.get("$ref").is_some() && has_description(x))
            })
        })
}

/// The tag of an internally tagged enum (`Shape.generator`): a one-value string
/// enum. utoipa 5 gives it no description of its own; the variant's doc comment,
/// on the `oneOf` branch that holds it, says what the value selects.
fn is_tag(prop: &Value) -> bool {
    prop.get("type").and_then(Value::as_str) == Some("string")
        && prop
            .get("enum")
            .and_then(Value::as_array)
            .is_some_and(|e| e.len() == 1)
}

/// Collects `Schema.property` (nested: `Schema.property.inner`, items: `[]`) for
/// every property without a description; `in_variant` is true inside a described
/// `oneOf`/`allOf` branch, where a tag is described by its branch.
fn undescribed(
    path: &str,
    schema: &Value,
    in_variant: bool,
    seen: &mut usize,
    out: &mut Vec<String>,
) {
    if let Some(props) = schema.get("properties").and_then(Value::as_object) {
        for (name, prop) in props {
            *seen += 1;
            let here = format!("{path}.{name}");
            if !(property_described(prop) || (in_variant && is_tag(prop))) {
                out.push(here.clone());
            }
            undescribed(&here, prop, false, seen, out);
        }
    }
    for key in ["allOf", "oneOf", "anyOf"] {
        for branch in schema
            .get(key)
            .and_then(Value::as_array)
            .into_iter()
            .flatten()
        {
            undescribed(
                path,
                branch,
                in_variant || has_description(branch),
                seen,
                out,
            );
        }
    }
    if let Some(items) = schema.get("items") {
        undescribed(&format!("{path}[]"), items, false, seen, out);
    }
}

#[test]
fn every_schema_property_has_a_description() {
    let doc: Value = serde_json::from_str(&rover_planner::api::openapi_json()).unwrap();
    let schemas = doc["components"]["schemas"]
        .as_object()
        .expect("components.schemas");
    let (mut seen, mut missing) = (0, Vec::new());
    for (name, schema) in schemas {
        undescribed(name, schema, false, &mut seen, &mut missing);
    }
    assert!(
        seen > 300,
        "walked only {seen} properties: has the document's shape changed?"
    );
    assert!(
        missing.is_empty(),
        "{} of {seen} schema properties have no description (add a doc comment with the \
         unit, the default and the valid range):\n  {}",
        missing.len(),
        missing.join("\n  ")
    );
}

#[test]
fn the_openapi_command_prints_it() {
    let out = Command::new(env!("CARGO_BIN_EXE_rover-planner"))
        .arg("openapi")
        .output()
        .unwrap();
    assert!(out.status.success());
    assert_eq!(
        String::from_utf8(out.stdout).unwrap(),
        rover_planner::api::openapi_json()
    );
}

#[tokio::test]
async fn the_server_serves_it_byte_for_byte_and_the_docs_page() {
    let app = common::spawn_app().await;
    let res = app.get("/openapi.json").await;
    assert_eq!(res.status().as_u16(), 200);
    let served = res.text().await.unwrap();
    assert_eq!(served, std::fs::read_to_string(COMMITTED).unwrap());
    let docs = app.get("/docs/").await;
    assert_eq!(docs.status().as_u16(), 200);
    assert!(
        docs.text().await.unwrap().contains("swagger"),
        "Swagger UI page expected"
    );
}

/// Every `$ref` names a schema the document has: a client generator drops an
/// operation whose parameter or body refers to a missing one.
#[test]
fn every_reference_resolves() {
    let text = rover_planner::api::openapi_json();
    let doc: Value = serde_json::from_str(&text).unwrap();
    let schemas = doc["components"]["schemas"].as_object().unwrap();
    let prefix = "\"#/components/schemas/";
    let missing: Vec<&str> = text
        .match_indices(prefix)
        .map(|(at, _)| {
            let rest = &text[at + prefix.len()..];
            &rest[..rest.find('"').unwrap()]
        })
        .filter(|name| !schemas.contains_key(*name))
        .collect();
    assert!(
        missing.is_empty(),
        "references to missing schemas: {missing:?}"
    );
}

/// Every operation under `/v1` sits behind the key check (`api::router`), so each
/// declares the bearer scheme and a 401: Swagger UI and generated clients send the
/// key only where the document asks for it.
#[test]
fn every_v1_operation_declares_the_key_and_its_401() {
    let doc: Value = serde_json::from_str(&rover_planner::api::openapi_json()).unwrap();
    let mut missing = Vec::new();
    for (path, item) in doc["paths"].as_object().unwrap() {
        for (method, op) in item.as_object().unwrap() {
            if !path.starts_with("/v1/") || op.get("responses").is_none() {
                continue;
            }
            let keyed = op["security"]
                .as_array()
                .is_some_and(|s| s.iter().any(|r| r.get("bearer").is_some()));
            if !keyed || op["responses"].get("401").is_none() {
                missing.push(format!("{method} {path}"));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "without the bearer scheme or a 401: {missing:?}"
    );
}

/// Every body and response names a schema for each of its media types: a
/// generator skips (and warns on) content without one.
#[test]
fn every_body_has_a_schema_per_media_type() {
    let doc: Value = serde_json::from_str(&rover_planner::api::openapi_json()).unwrap();
    let mut missing = Vec::new();
    for (path, item) in doc["paths"].as_object().unwrap() {
        for (method, op) in item.as_object().unwrap() {
            let bodies = op.get("requestBody").into_iter().chain(
                op["responses"]
                    .as_object()
                    .into_iter()
                    .flat_map(|r| r.values()),
            );
            for body in bodies {
                for (media, entry) in body["content"].as_object().into_iter().flatten() {
                    if entry.get("schema").is_none() {
                        missing.push(format!("{method} {path} {media}"));
                    }
                }
            }
        }
    }
    assert!(
        missing.is_empty(),
        "media types without a schema: {missing:?}"
    );
}
