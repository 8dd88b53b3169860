//! Validation errors that name the offending field, shared by every layer.

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// One invalid field: a dotted path such as `planner.connectivity` and what is wrong.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct FieldError {
    /// Dotted path of the field in the request, e.g. `terrain.heights[17]`.
    pub field: String,
    /// What is wrong with it.
    pub message: String,
}

impl FieldError {
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            message: message.into(),
        }
    }

    /// The same error seen from an enclosing object: `rows` becomes `terrain.rows`.
    pub fn within(mut self, prefix: &str) -> Self {
        self.field = join(prefix, &self.field);
        self
    }
}

impl std::fmt::Display for FieldError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.field.is_empty() {
            f.write_str(&self.message)
        } else {
            write!(f, "{}: {}", self.field, self.message)
        }
    }
}

fn join(prefix: &str, field: &str) -> String {
    match (prefix.is_empty(), field.is_empty()) {
        (true, _) => field.to_string(),
        (_, true) => prefix.to_string(),
        _ if field.starts_with('[') => format!("{prefix}{field}"),
        _ => format!("{prefix}.{field}"),
    }
}

/// Strips serde_json's " at line L column C" suffix: the field path already says where.
fn clean(message: String) -> String {
    match message.rfind(" at line ") {
        Some(i) if message[i..].contains(" column ") => message[..i].to_string(),
        _ => message,
    }
}

fn path_of(path: &serde_path_to_error::Path) -> String {
    let p = path.to_string();
    if p == "." { String::new() } else { p }
}

/// Decodes JSON bytes, naming the field where decoding failed.
pub fn from_slice<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, FieldError> {
    let de = &mut serde_json::Deserializer::from_slice(bytes);
    let value = serde_path_to_error::deserialize(de).map_err(|e| {
        let field = path_of(e.path());
        let inner = e.into_inner();
        let message = if inner.is_eof() {
            format!("the JSON body ends early ({inner})")
        } else {
            inner.to_string()
        };
        FieldError::new(field, clean(message))
    })?;
    Ok(value)
}

/// Decodes an already-parsed JSON value, naming the field where decoding failed.
pub fn from_value<T: DeserializeOwned>(value: serde_json::Value) -> Result<T, FieldError> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let field = path_of(e.path());
        FieldError::new(field, clean(e.into_inner().to_string()))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, serde::Deserialize)]
    #[allow(dead_code)]
    struct Inner {
        n: u32,
    }
    #[derive(Debug, serde::Deserialize)]
    #[allow(dead_code)]
    struct Outer {
        inner: Inner,
    }

    #[test]
    fn names_nested_fields() {
        let e = from_slice::<Outer>(br#"{"inner":{"n":"x"}}"#).unwrap_err();
        assert_eq!(e.field, "inner.n");
        assert!(!e.message.contains("line"), "{}", e.message);
        assert_eq!(e.clone().within("req").field, "req.inner.n");
        let e = from_slice::<Outer>(br#"{"inner":{"n":1"#).unwrap_err();
        assert!(e.message.contains("ends early"), "{}", e.message);
    }
}
