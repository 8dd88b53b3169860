//! Where a job's terrain comes from: a stored id, an inline grid, or a generator.

use super::crs::Crs;
use super::generate::{GenerateError, GeneratorSpec, Obstacle, apply_obstacles};
use super::grid::{Grid, GridError, check_shape};
use super::io::{self, FileFormat, Format, ImportError, ImportErrorKind, ImportOptions};
use crate::field::{self, FieldError};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// An inline height grid as JSON (`api-contract.md`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct GridJson {
    /// Number of rows (y direction; row 0 is the south edge).
    pub rows: usize,
    /// Number of columns (x direction).
    pub cols: usize,
    /// Cell size in metres, the same in x and y.
    pub cell_size: f64,
    /// Row-major heights in metres, row 0 first; `null` (or the `nodata` value) marks
    /// a missing cell.
    #[schema(value_type = Vec<Option<f64>>)]
    pub heights: Vec<Option<f64>>,
    /// World coordinates `[x0, y0]` of the centre of cell (0, 0) (default `[0, 0]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub origin: Option<[f64; 2]>,
    /// A height value that means "missing".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nodata: Option<f64>,
    /// Areas that are not traversable (circles, polygons, a mask): their cells
    /// become missing.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub obstacles: Option<Vec<Obstacle>>,
    /// Coordinate system of `origin` and `cell_size`: `EPSG:n`, an IAU code, a PROJ
    /// string or WKT. A geographic one (degrees) is resampled onto metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub crs: Option<String>,
}

/// A stored terrain, referenced by the id `POST /v1/terrains` returned.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct TerrainRef {
    /// The id returned by `POST /v1/terrains`.
    pub id: String,
}

/// A terrain file carried inside a JSON request, base64-encoded, for clients that
/// plan in one call instead of uploading first. It goes through the same importer as
/// an upload, and the parameters are those of the upload's query string; one that
/// the format does not take is refused by name.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct EncodedTerrain {
    /// The file's format.
    pub format: FileFormat,
    /// The file's bytes, standard base64 (RFC 4648, with padding).
    pub data_base64: String,
    /// Metres per cell (PNG, raw f32; GeoTIFF without georeferencing, or the
    /// target cell with `resample`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cell_size: Option<f64>,
    /// Raw f32: number of rows.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rows: Option<usize>,
    /// Raw f32: number of columns.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cols: Option<usize>,
    /// x of the south-west cell centre in metres (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x0: Option<f64>,
    /// y of the south-west cell centre in metres (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y0: Option<f64>,
    /// PNG: metres per grey level (default 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z_scale: Option<f64>,
    /// PNG: height in metres of grey level 0 (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z_offset: Option<f64>,
    /// PNG: a grey level, raw f32: a height, that means missing.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nodata: Option<f64>,
    /// GeoTIFF: `bilinear` or `nearest` to resample non-square pixels to square cells.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resample: Option<String>,
    /// Areas that are not traversable: their cells become missing.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub obstacles: Option<Vec<Obstacle>>,
    /// Coordinate system of the file's x/y, overriding a GeoTIFF's own keys.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub crs: Option<String>,
}

impl EncodedTerrain {
    pub fn build(&self, max_cells: usize) -> Result<Grid, FieldError> {
        use base64::Engine;
        let format = self.format.format();
        // Every parameter the request set, as an upload's query string would carry it,
        // so that the same code accepts or refuses it.
        let mut pairs = Vec::new();
        let mut put = |k: &str, v: Option<String>| {
            if let Some(v) = v {
                pairs.push((k.to_string(), v));
            }
        };
        put("cell_size", self.cell_size.map(|v| v.to_string()));
        put("rows", self.rows.map(|v| v.to_string()));
        put("cols", self.cols.map(|v| v.to_string()));
        put("x0", self.x0.map(|v| v.to_string()));
        put("y0", self.y0.map(|v| v.to_string()));
        put("z_scale", self.z_scale.map(|v| v.to_string()));
        put("z_offset", self.z_offset.map(|v| v.to_string()));
        put("nodata", self.nodata.map(|v| v.to_string()));
        put("resample", self.resample.clone());
        put("crs", self.crs.clone());
        let options = ImportOptions::from_pairs(format, &pairs).map_err(|e| {
            FieldError::new(
                e.field.clone(),
                format!("{} (format `{}`)", e.message, format_name(self.format)),
            )
        })?;
        let bytes = base64::engine::general_purpose::STANDARD
            .decode(self.data_base64.trim())
            .map_err(|e| FieldError::new("data_base64", format!("not valid base64: {e}")))?;
        let mut grid = io::import(self.format, &bytes, &options, max_cells).map_err(|e| {
            let field = if e.error.field == "body" {
                "data_base64".to_string()
            } else {
                e.error.field
            };
            FieldError::new(field, e.error.message)
        })?;
        apply_obstacles(&mut grid, self.obstacles.as_deref().unwrap_or(&[]))?;
        Ok(grid)
    }
}

fn format_name(f: FileFormat) -> &'static str {
    match f {
        FileFormat::Asc => "asc",
        FileFormat::Geotiff => "geotiff",
        FileFormat::Png16 => "png16",
        FileFormat::F32 => "f32",
    }
}

/// A job's terrain: `{"id"}`, an inline grid, `{"generator": ...}`, or a terrain file
/// inline as `{"format", "data_base64", ...}`.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[serde(untagged)]
#[schema(example = json!({"generator": "fractal", "rows": 64, "cols": 64,
    "cell_size": 0.5, "seed": 7}))]
pub enum TerrainSpec {
    /// A stored terrain by id.
    Stored(TerrainRef),
    /// A synthetic terrain, generated deterministically.
    Generator(GeneratorSpec),
    /// An inline height grid.
    Grid(GridJson),
    /// A terrain file carried inline, base64-encoded.
    File(EncodedTerrain),
}

/// Why a terrain could not be had.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TerrainError {
    /// The description itself is wrong (field relative to the terrain object).
    #[error("{0}")]
    Invalid(FieldError),
    /// A stored id that this build path cannot resolve.
    #[error("terrain {0} must be resolved through a terrain registry")]
    Stored(String),
}

impl From<FieldError> for TerrainError {
    fn from(e: FieldError) -> Self {
        TerrainError::Invalid(e)
    }
}

impl TerrainSpec {
    /// Decodes a terrain description, dispatching on its keys so that errors name the
    /// field inside the variant the caller meant (an untagged enum would only say
    /// "did not match any variant").
    pub fn from_value(value: serde_json::Value) -> Result<Self, FieldError> {
        let Some(obj) = value.as_object() else {
            return Err(FieldError::new(
                "",
                "expected an object: {\"id\": ...}, a grid {\"rows\", \"cols\", \"cell_size\", \"heights\"} or {\"generator\": ...}",
            ));
        };
        if obj.contains_key("data_base64") || obj.contains_key("format") {
            field::from_value(value).map(TerrainSpec::File)
        } else if obj.contains_key("generator") {
            GeneratorSpec::from_value(value).map(TerrainSpec::Generator)
        } else if obj.contains_key("id") {
            field::from_value(value).map(TerrainSpec::Stored)
        } else if obj.contains_key("heights") || obj.contains_key("rows") {
            field::from_value(value).map(TerrainSpec::Grid)
        } else {
            Err(FieldError::new(
                "",
                "needs one of `id` (a stored terrain), `generator`, a grid with `heights`, or a file as `format` and `data_base64`",
            ))
        }
    }

    /// Builds the grid of an inline terrain, refusing anything over `max_cells`
    /// before allocating for it.
    pub fn build(&self, max_cells: usize) -> Result<Grid, TerrainError> {
        match self {
            TerrainSpec::Stored(r) => Err(TerrainError::Stored(r.id.clone())),
            TerrainSpec::Generator(g) => g.generate(max_cells).map_err(|e| match e {
                GenerateError::Param { field, message } => FieldError::new(field, message).into(),
                GenerateError::Grid(g) => grid_error(g).into(),
            }),
            TerrainSpec::Grid(g) => g.build(max_cells).map_err(Into::into),
            TerrainSpec::File(f) => f.build(max_cells).map_err(Into::into),
        }
    }
}

/// Reads an upload of `format`: a JSON body is a terrain description (a grid or a
/// generator, decoded as an inline job terrain is, so both accept the same bodies),
/// anything else a file for [`io::import`].
pub fn import(
    format: Format,
    bytes: &[u8],
    options: &ImportOptions,
    max_cells: usize,
) -> Result<Grid, ImportError> {
    match format.file() {
        None => read_json(bytes, max_cells),
        Some(file) => io::import(file, bytes, options, max_cells),
    }
}

impl TerrainSpec {
    /// Decodes a JSON terrain upload into its spec: syntax errors are malformed,
    /// wrong shapes or values invalid, each naming its field.
    pub fn from_upload(bytes: &[u8]) -> Result<Self, ImportError> {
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
}

/// Decodes and builds a JSON terrain upload.
pub fn read_json(bytes: &[u8], max_cells: usize) -> Result<Grid, ImportError> {
    TerrainSpec::from_upload(bytes)?
        .build(max_cells)
        .map_err(|e| match e {
            TerrainError::Invalid(error) => ImportError {
                kind: ImportErrorKind::Invalid,
                error,
            },
            TerrainError::Stored(id) => ImportError::invalid("id", format!("{id} is a reference")),
        })
}

impl GridJson {
    pub fn build(&self, max_cells: usize) -> Result<Grid, FieldError> {
        check_shape(self.rows, self.cols, max_cells).map_err(grid_error)?;
        if self.heights.len() != self.rows * self.cols {
            return Err(grid_error(GridError::Length {
                got: self.heights.len(),
                expected: self.rows * self.cols,
            }));
        }
        if let Some(nd) = self.nodata
            && !nd.is_finite()
        {
            return Err(FieldError::new("nodata", "must be a finite number"));
        }
        let heights = self
            .heights
            .iter()
            .map(|h| match h {
                Some(v) if Some(*v) == self.nodata => f64::NAN,
                Some(v) => *v,
                None => f64::NAN,
            })
            .collect();
        let mut grid = Grid::new(
            self.rows,
            self.cols,
            self.cell_size,
            self.origin.unwrap_or([0.0, 0.0]),
            heights,
        )
        .map_err(grid_error)?;
        if let Some(text) = &self.crs {
            let crs = Crs::parse(text).map_err(|e| FieldError::new("crs", e.0))?;
            grid = io::georeference(grid, Some(&crs), io::Resample::Bilinear, max_cells)
                .map_err(|e| e.error)?;
        }
        apply_obstacles(&mut grid, self.obstacles.as_deref().unwrap_or(&[]))?;
        io::has_heights(grid).map_err(|e| FieldError::new("heights", e.error.message))
    }
}

/// Names the JSON field behind each grid error.
pub fn grid_error(e: GridError) -> FieldError {
    let field = match &e {
        GridError::Empty { .. } | GridError::TooLarge { .. } => "rows".to_string(),
        GridError::CellSize(_) => "cell_size".to_string(),
        GridError::Origin(..) => "origin".to_string(),
        GridError::Length { .. } => "heights".to_string(),
        GridError::NonFinite { index, .. } => format!("heights[{index}]"),
    };
    FieldError::new(field, e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn dispatches_by_key_and_names_inner_fields() {
        let e = TerrainSpec::from_value(json!({"generator": "thesis", "rows": "x"})).unwrap_err();
        assert_eq!(e.field, "rows");
        let e = TerrainSpec::from_value(json!({"generator": "nope"})).unwrap_err();
        assert!(e.message.contains("unknown generator"), "{e}");
        let e = TerrainSpec::from_value(json!({"generator": "plane", "tilt": 3})).unwrap_err();
        assert!(e.message.contains("unknown field"), "{e}");
        assert!(matches!(
            TerrainSpec::from_value(json!({"id": "t-1"})),
            Ok(TerrainSpec::Stored(_))
        ));
        assert!(TerrainSpec::from_value(json!([1, 2])).is_err());
    }

    #[test]
    fn grid_json_maps_nodata_and_null_to_missing() {
        let g = GridJson {
            rows: 1,
            cols: 3,
            cell_size: 1.0,
            heights: vec![Some(1.0), None, Some(-9999.0)],
            origin: None,
            nodata: Some(-9999.0),
            obstacles: None,
            crs: None,
        };
        let grid = g.build(100).unwrap();
        assert_eq!(grid.missing_count(), 2);
        let bad = GridJson {
            heights: vec![Some(1.0)],
            ..g
        };
        assert_eq!(bad.build(100).unwrap_err().field, "heights");
    }

    #[test]
    fn obstacles_apply_to_grids_too() {
        let spec = TerrainSpec::from_value(json!({
            "rows": 2, "cols": 2, "cell_size": 1.0, "heights": [0, 0, 0, 0],
            "obstacles": [{"circle": {"x": 1.0, "y": 1.0, "r": 0.5}}]
        }))
        .unwrap();
        let g = spec.build(100).unwrap();
        assert_eq!(g.height(1, 1), None);
        assert_eq!(g.missing_count(), 1);
        let spec = TerrainSpec::from_value(json!({
            "rows": 2, "cols": 2, "cell_size": 1.0, "heights": [0, 0, 0, 0],
            "obstacles": [{"mask": {"cells": [[2, 0]]}}]
        }))
        .unwrap();
        let TerrainError::Invalid(e) = spec.build(100).unwrap_err() else {
            panic!()
        };
        assert_eq!(e.field, "obstacles[0].mask.cells[0]");
    }

    #[test]
    fn grids_and_generators_with_named_errors() {
        let g = read_json(
            br#"{"rows":1,"cols":2,"cell_size":1,"heights":[1,null]}"#,
            10,
        )
        .unwrap();
        assert_eq!(g.missing_count(), 1);
        let g = read_json(br#"{"generator":"plane","rows":3,"cols":4}"#, 100).unwrap();
        assert_eq!((g.rows(), g.cols()), (3, 4));
        let e = read_json(br#"{"rows":1,"cols":2"#, 10).unwrap_err();
        assert_eq!(e.kind, ImportErrorKind::Malformed);
        let e = read_json(br#"{"rows":1,"cols":2,"cell_size":1,"heights":[1]}"#, 10).unwrap_err();
        assert_eq!(
            (e.kind, e.error.field.as_str()),
            (ImportErrorKind::Invalid, "heights")
        );
        let e = read_json(br#"{"id":"t-1"}"#, 10).unwrap_err();
        assert_eq!(e.error.field, "id");
    }
}
