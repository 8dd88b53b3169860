//! Rewrites of the OpenAPI document for client generators (openapi-python-client,
//! openapi-typescript): shapes utoipa writes that are valid OpenAPI 3.1 but that
//! generators cannot read, replaced by equivalent ones they can. Each rewrite keeps
//! what the document says about the wire format; none of them is by hand per type.

use serde_json::{Map, Value, json};

/// Applies every rewrite (see each function).
pub fn adapt(doc: &mut Value) {
    flatten_generators(doc).expect("utoipa writes Shape and GeneratorSpec as tagged unions");
    walk(doc, &mut drop_model_default);
    walk(doc, &mut fill_content_schema);
}

fn walk(v: &mut Value, f: &mut impl FnMut(&mut Map<String, Value>)) {
    match v {
        Value::Object(o) => {
            f(o);
            o.values_mut().for_each(|x| walk(x, f));
        }
        Value::Array(a) => a.iter_mut().for_each(|x| walk(x, f)),
        _ => {}
    }
}

/// A struct-valued field of a `#[serde(default)]` struct gets its default object
/// beside the `oneOf` that wraps its `$ref`; generators cannot give a model a
/// default value. The description already states the default. An optional field's
/// `default: null` says nothing its being optional does not, and makes
/// openapi-typescript type it as always present.
fn drop_model_default(o: &mut Map<String, Value>) {
    let wraps_ref = ["oneOf", "allOf", "$ref"]
        .iter()
        .any(|k| o.contains_key(*k));
    let object = matches!(o.get("default"), Some(Value::Object(_) | Value::Array(_)));
    if (wraps_ref && object) || o.get("default") == Some(&Value::Null) {
        o.remove("default");
    }
}

/// A body or response declared by media type alone gets the schema of its bytes:
/// a string for text, binary otherwise (JSON types carry their own schemas).
fn fill_content_schema(o: &mut Map<String, Value>) {
    let Some(Value::Object(content)) = o.get_mut("content") else {
        return;
    };
    for (media, entry) in content.iter_mut() {
        let Value::Object(entry) = entry else {
            continue;
        };
        if entry.contains_key("schema") || media.ends_with("json") {
            continue;
        }
        let text = media.starts_with("text/")
            || media.ends_with("+xml")
            || media == "application/x-esri-ascii-grid"
            || media == "application/openmetrics-text";
        let schema = if text {
            json!({"type": "string"})
        } else {
            json!({"type": "string", "format": "binary"})
        };
        entry.insert("schema".into(), schema);
    }
}

/// `GeneratorSpec` is a size, a `Shape` (tagged by `generator`) and its extras,
/// flattened by serde: utoipa writes `allOf` over the `oneOf`, each member an
/// `allOf` of the parameters and the tag, which generators cannot read. Written
/// instead as a `oneOf` of one flat object per generator (`FractalGenerator`: tag,
/// size, parameters, extras), with a discriminator, and `Shape` (the `add` layers,
/// no size) likewise (`FractalShape`). The parts inlined are dropped from the
/// components once nothing refers to them.
fn flatten_generators(doc: &mut Value) -> Option<()> {
    let schemas = doc.pointer_mut("/components/schemas")?.as_object_mut()?;
    let shape = schemas.get("Shape")?.clone();
    let spec = schemas.get("GeneratorSpec")?.clone();
    let parts = spec.get("allOf")?.as_array()?;
    let size_name = parts
        .iter()
        .find_map(|p| ref_name(p).filter(|n| *n != "Shape"))?;
    let size = schemas.get(size_name)?.clone();
    let extras = parts
        .iter()
        .find(|p| p.get("properties").is_some())?
        .clone();
    let (mut shapes, mut generators) = (Vec::new(), Vec::new());
    let mut inlined = vec![size_name.to_string()];
    for variant in shape.get("oneOf")?.as_array()? {
        let members = variant.get("allOf")?.as_array()?;
        let params_name = members.iter().find_map(ref_name)?;
        let tag_schema = members
            .iter()
            .find_map(|m| m.pointer("/properties/generator"))?
            .clone();
        let tag = tag_schema.pointer("/enum/0")?.as_str()?.to_string();
        let params = schemas.get(params_name)?.clone();
        let description = variant.get("description").cloned().unwrap_or(Value::Null);
        let base = params_name.trim_end_matches("Params");
        let layer = flat(&tag_schema, &[&params], &description);
        let generator = flat(&tag_schema, &[&size, &params, &extras], &description);
        shapes.push((tag.clone(), format!("{base}Shape"), layer));
        generators.push((tag, format!("{base}Generator"), generator));
        inlined.push(params_name.to_string());
    }
    let union = |members: &[(String, String, Value)], description: Option<&Value>| {
        let refs: Vec<Value> = members
            .iter()
            .map(|(_, n, _)| json!({"$ref": format!("#/components/schemas/{n}")}))
            .collect();
        let mapping: Map<String, Value> = members
            .iter()
            .map(|(t, n, _)| (t.clone(), json!(format!("#/components/schemas/{n}"))))
            .collect();
        let mut u = json!({
            "oneOf": refs,
            "discriminator": {"propertyName": "generator", "mapping": mapping},
        });
        if let Some(d) = description {
            u["description"] = d.clone();
        }
        u
    };
    let shape_union = union(&shapes, shape.get("description"));
    let spec_union = union(&generators, spec.get("description"));
    schemas.insert("Shape".into(), shape_union);
    schemas.insert("GeneratorSpec".into(), spec_union);
    for (_, name, schema) in shapes.into_iter().chain(generators) {
        schemas.insert(name, schema);
    }
    let text = serde_json::to_string(&*doc).ok()?;
    let schemas = doc.pointer_mut("/components/schemas")?.as_object_mut()?;
    for name in inlined {
        if !text.contains(&format!("\"#/components/schemas/{name}\"")) {
            schemas.remove(&name);
        }
    }
    Some(())
}

/// The component a `{"$ref": ...}` names.
fn ref_name(v: &Value) -> Option<&str> {
    v.get("$ref")?
        .as_str()?
        .strip_prefix("#/components/schemas/")
}

/// One object with the `generator` tag and the properties (and required names) of
/// each of `parts`, closed to others as the parts are.
fn flat(tag: &Value, parts: &[&Value], description: &Value) -> Value {
    let mut properties = Map::new();
    let mut tag = tag.clone();
    if let Some(name) = tag.pointer("/enum/0").and_then(Value::as_str) {
        tag["description"] = json!(format!("`{name}`: selects this generator."));
    }
    properties.insert("generator".into(), tag);
    let mut required = vec![json!("generator")];
    for part in parts {
        if let Some(Value::Object(p)) = part.get("properties") {
            properties.extend(p.iter().map(|(k, v)| (k.clone(), v.clone())));
        }
        if let Some(Value::Array(r)) = part.get("required") {
            required.extend(r.iter().cloned());
        }
    }
    let mut o = json!({
        "type": "object",
        "required": required,
        "properties": properties,
        "additionalProperties": false,
    });
    if !description.is_null() {
        o["description"] = description.clone();
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binary_and_text_bodies_get_schemas_and_json_keeps_its_own() {
        let mut v = json!({"content": {
            "image/png": {}, "text/csv": {}, "application/geo+json": {},
            "application/json": {"schema": {"$ref": "#/components/schemas/X"}}
        }});
        walk(&mut v, &mut fill_content_schema);
        assert_eq!(v["content"]["image/png"]["schema"]["format"], "binary");
        assert_eq!(
            v["content"]["text/csv"]["schema"],
            json!({"type": "string"})
        );
        assert!(v["content"]["application/geo+json"].get("schema").is_none());
        assert_eq!(
            v["content"]["application/json"]["schema"]["$ref"],
            "#/components/schemas/X"
        );
    }

    #[test]
    fn object_defaults_leave_model_references_but_scalar_ones_stay() {
        let mut v = json!({
            "a": {"oneOf": [{"$ref": "#/components/schemas/P"}], "default": {"kp": 2}},
            "b": {"oneOf": [{"$ref": "#/components/schemas/E"}], "default": "pure-pursuit"},
            "c": {"type": ["number", "null"], "default": null},
            "d": {"type": "number", "default": 1.5}
        });
        walk(&mut v, &mut drop_model_default);
        assert!(v["a"].get("default").is_none());
        assert_eq!(v["b"]["default"], "pure-pursuit");
        assert!(v["c"].get("default").is_none());
        assert_eq!(v["d"]["default"], 1.5);
    }
}
