//! JSON terrains: a grid (`GridJson`) or a generator description, the same decoder
//! that inline job terrains use, so an upload and a job accept the same bodies.

use super::{ImportError, ImportErrorKind};
use crate::field;
use crate::terrain::Grid;
use crate::terrain::source::{TerrainError, TerrainSpec};

/// Decodes a JSON terrain body into its spec: syntax errors are malformed, wrong
/// shapes or values invalid, each naming its field.
pub fn spec(bytes: &[u8]) -> Result<TerrainSpec, ImportError> {
    let value: serde_json::Value = field::from_slice(bytes).map_err(|error| ImportError {
        kind: ImportErrorKind::Malformed,
        error,
    })?;
    let spec = TerrainSpec::from_value(value).map_err(|error| ImportError {
        kind: ImportErrorKind::Invalid,
        error,
    })?;
    if let TerrainSpec::Stored(_) = spec {
        return Err(ImportError::invalid(
            "id",
            "a terrain upload is a grid or a generator, not a reference to a stored terrain",
        ));
    }
    Ok(spec)
}

/// Decodes and builds a JSON terrain body.
pub fn read(bytes: &[u8], max_cells: usize) -> Result<Grid, ImportError> {
    spec(bytes)?.build(max_cells).map_err(|e| match e {
        TerrainError::Invalid(error) => ImportError {
            kind: ImportErrorKind::Invalid,
            error,
        },
        TerrainError::Stored(id) => ImportError::invalid("id", format!("{id} is a reference")),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grids_and_generators_with_named_errors() {
        let g = read(
            br#"{"rows":1,"cols":2,"cell_size":1,"heights":[1,null]}"#,
            10,
        )
        .unwrap();
        assert_eq!(g.missing_count(), 1);
        let g = read(br#"{"generator":"plane","rows":3,"cols":4}"#, 100).unwrap();
        assert_eq!((g.rows(), g.cols()), (3, 4));
        let e = read(br#"{"rows":1,"cols":2"#, 10).unwrap_err();
        assert_eq!(e.kind, ImportErrorKind::Malformed);
        let e = read(br#"{"rows":1,"cols":2,"cell_size":1,"heights":[1]}"#, 10).unwrap_err();
        assert_eq!(
            (e.kind, e.error.field.as_str()),
            (ImportErrorKind::Invalid, "heights")
        );
        let e = read(br#"{"id":"t-1"}"#, 10).unwrap_err();
        assert_eq!(e.error.field, "id");
    }
}
