//! Uploaded hazard and cost layers: decoding an upload in any terrain format,
//! laying it on the terrain's grid (resampled and reprojected when it is not
//! already on it), and handing a job the layers it names.

use super::state::Service;
use crate::field::FieldError;
use crate::jobs::layer_info::{LayerInfo, LayerSource, StoredLayer};
use crate::jobs::problem::Problem;
use crate::jobs::store::terrain_rows::TerrainStoreError;
use crate::plan::CostSpec;
use crate::plan::zones::{self, UserLayers};
use crate::terrain::Terrain;
use crate::terrain::io::raster::{self, Raster};
use crate::terrain::io::{self, Format, ImportError, ImportOptions, Resample};
use std::sync::Arc;

/// Names the layer routes already use, which an upload may not take.
pub const RESERVED_LAYER_NAMES: [&str; 5] = ["height", "slope", "step", "roughness", "normals"];

/// How an upload is laid on the terrain (query parameters beside the format's own).
#[derive(Debug, Clone)]
pub struct LayerOptions {
    pub import: ImportOptions,
    /// How values are taken at terrain cell centres when the upload is not on the
    /// terrain's grid (default bilinear).
    pub resample: Resample,
    /// The value of cells the upload does not cover (default NaN: blocked where
    /// the layer is weighted, since nothing is known there).
    pub outside: f64,
}

impl LayerOptions {
    /// Parses `key=value` pairs: `resample`, `outside`, and the format's own.
    pub fn from_pairs(format: Format, pairs: &[(String, String)]) -> Result<Self, FieldError> {
        let mut resample = Resample::Bilinear;
        let mut outside = f64::NAN;
        let mut rest = Vec::new();
        for (k, v) in pairs {
            match k.as_str() {
                "resample" => {
                    resample = match v.trim() {
                        "nearest" => Resample::Nearest,
                        "bilinear" => Resample::Bilinear,
                        _ => {
                            return Err(FieldError::new(
                                "resample",
                                format!("`{v}` is not a method: expected `nearest` or `bilinear`"),
                            ));
                        }
                    }
                }
                "outside" => {
                    outside = match v.trim() {
                        "nan" | "NaN" => f64::NAN,
                        t => match t.parse::<f64>() {
                            Ok(x) if x.is_finite() && x >= 0.0 => x,
                            _ => {
                                return Err(FieldError::new(
                                    "outside",
                                    format!("`{v}` is not `nan` or a finite number >= 0"),
                                ));
                            }
                        },
                    }
                }
                _ => rest.push((k.clone(), v.clone())),
            }
        }
        let import = ImportOptions::from_pairs(format, &rest).map_err(|mut e| {
            if !["resample", "outside"].contains(&e.field.as_str()) {
                e.message = format!("{} (layers also take resample and outside)", e.message);
            }
            e
        })?;
        Ok(Self {
            import,
            resample,
            outside,
        })
    }
}

/// A layer name: 1 to 64 of `a-z 0-9 _ -`, starting with a letter or digit, and
/// not one of the built-in layers'.
pub fn check_layer_name(name: &str) -> Result<(), FieldError> {
    let ok = (1..=64).contains(&name.len())
        && name
            .bytes()
            .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'_' || b == b'-')
        && name.as_bytes()[0].is_ascii_alphanumeric();
    if !ok {
        return Err(FieldError::new(
            "name",
            format!(
                "{name:?} is not a layer name: 1 to 64 of a-z, 0-9, _ and -, starting with a letter or digit"
            ),
        ));
    }
    if RESERVED_LAYER_NAMES.contains(&name) {
        return Err(FieldError::new(
            "name",
            format!("{name:?} is a built-in layer; uploaded layers need other names"),
        ));
    }
    Ok(())
}

/// A layer storage failure: logged in full (paths, database errors), answered
/// with what was being done; access revoked meanwhile is a 404.
fn layer_problem(what: String, e: TerrainStoreError) -> Problem {
    if let TerrainStoreError::NotOwner { .. } = e {
        return Problem::from(e);
    }
    tracing::error!(error = %e, "cannot {what}");
    Problem::internal(format!("cannot {what} (the server log has the details)"))
}

fn import_problem(e: ImportError) -> Problem {
    Problem::from(e)
}

/// The upload as a raster: GeoTIFFs as they are; the other formats on the
/// terrain's grid unless they say otherwise (raw f32 and PNG default to its
/// shape, cell size and origin).
fn decode(
    terrain: &Terrain,
    format: Format,
    bytes: &[u8],
    o: &LayerOptions,
    max_cells: usize,
) -> Result<Raster, Problem> {
    let g = &terrain.grid;
    let mut import = o.import.clone();
    import.cell_size = import.cell_size.or(Some(g.cell_size()));
    let placed = import.x0.is_some() || import.y0.is_some();
    import.x0 = import.x0.or(Some(g.origin()[0]));
    import.y0 = import.y0.or(Some(g.origin()[1]));
    let with_crs = |grid: crate::terrain::Grid| match &o.import.crs {
        Some(c) => grid.with_crs(Some(c.clone())),
        None => grid,
    };
    Ok(match format {
        // Its own tags place it; cell_size, x0 and y0 serve only a file without them.
        Format::GeoTiff => {
            io::geotiff::read_raster(bytes, &import, max_cells).map_err(import_problem)?
        }
        Format::Asc => {
            let grid = io::asc::read(bytes, max_cells).map_err(import_problem)?;
            Raster::from_grid(&with_crs(grid), true)
        }
        Format::Png16 => {
            let grid = io::png16::read(bytes, &import, max_cells).map_err(import_problem)?;
            Raster::from_grid(&with_crs(grid), placed)
        }
        Format::F32 => {
            import.rows = import.rows.or(Some(g.rows()));
            import.cols = import.cols.or(Some(g.cols()));
            let grid = io::f32::read(bytes, &import, max_cells).map_err(import_problem)?;
            Raster::from_grid(&with_crs(grid), placed)
        }
        Format::Json => {
            return Err(Problem::new(
                "unsupported-media-type",
                "Unsupported media type",
                415,
                "a layer is a raster: send a GeoTIFF, an ESRI ASCII grid, a 16-bit PNG or raw f32",
            ));
        }
    })
}

/// Refuses negative or infinite values: a layer adds `w * L * l` to a move, and a
/// negative L would make costs negative.
fn check_values(r: &Raster) -> Result<(), Problem> {
    if let Some(i) = r
        .values
        .iter()
        .position(|v| !(v.is_nan() || (v.is_finite() && *v >= 0.0)))
    {
        return Err(Problem::invalid(vec![FieldError::new(
            "body",
            format!(
                "row {} (row 0 = south), column {} is {}: layer values must be finite and >= 0, or NaN to block a cell",
                i / r.cols,
                i % r.cols,
                r.values[i]
            ),
        )]));
    }
    Ok(())
}

fn format_name(f: Format) -> &'static str {
    match f {
        Format::GeoTiff => "geotiff",
        Format::Asc => "asc",
        Format::Png16 => "png",
        Format::F32 => "f32",
        Format::Json => "json",
    }
}

impl Service {
    /// Lays an upload on a stored terrain as `owner`'s layer `name` (blocking);
    /// `true` when it is new. 404 unless `owner` holds the terrain.
    pub fn put_layer(
        &self,
        owner: &str,
        terrain_id: &str,
        name: &str,
        format: Format,
        bytes: &[u8],
        options: &LayerOptions,
    ) -> Result<(LayerInfo, bool), Problem> {
        check_layer_name(name).map_err(|e| Problem::invalid(vec![e]))?;
        let terrain = self.stored_terrain(owner, terrain_id)?;
        let store = self.inner.terrains.store();
        let max = self.inner.config.max_layers_per_terrain;
        let failed = |e| layer_problem(format!("store layer {name}"), e);
        if !store
            .layer_exists(terrain_id, owner, name)
            .map_err(failed)?
            && store.layer_count(terrain_id, owner).map_err(failed)? >= max
        {
            return Err(Problem::invalid(vec![FieldError::new(
                "name",
                format!(
                    "the terrain already has max_layers_per_terrain = {max} layers of yours; delete one first"
                ),
            )]));
        }
        let max_cells = self.inner.config.max_cells;
        let src = decode(&terrain, format, bytes, options, max_cells)?;
        check_values(&src)?;
        let g = &terrain.grid;
        let (values, covered, resampling) = if src.matches(g) {
            (src.values.clone(), g.len(), "none")
        } else {
            let (v, report) =
                raster::warp(&src, g, options.resample, options.outside).map_err(import_problem)?;
            let how = match options.resample {
                Resample::Nearest => "nearest",
                Resample::Bilinear => "bilinear",
            };
            (v, report.covered, how)
        };
        if covered == 0 {
            return Err(Problem::invalid(vec![FieldError::new(
                "body",
                format!(
                    "the layer ({} x {} pixels from ({}, {}), {}) does not overlap the terrain ({} x {} cells from ({}, {}), {}): check its georeferencing or pass x0/y0/crs",
                    src.rows,
                    src.cols,
                    src.origin[0],
                    src.origin[1],
                    src.crs.as_ref().map_or("no CRS", |c| c.name.as_str()),
                    g.rows(),
                    g.cols(),
                    g.origin()[0],
                    g.origin()[1],
                    g.crs().map_or("no CRS", |c| c.name.as_str()),
                ),
            )]));
        }
        let values: Arc<[f32]> = values.iter().map(|&v| v as f32).collect();
        let present = values.iter().filter(|v| !v.is_nan());
        let (min, max) = present.fold((None, None), |(lo, hi): (Option<f64>, Option<f64>), &v| {
            let v = f64::from(v);
            (
                Some(lo.map_or(v, |l| l.min(v))),
                Some(hi.map_or(v, |h| h.max(v))),
            )
        });
        let info = LayerInfo {
            name: name.to_string(),
            kind: "uploaded".into(),
            min,
            max,
            nan_count: Some(values.iter().filter(|v| v.is_nan()).count()),
            coverage: Some(covered as f64 / g.len() as f64),
            source: Some(LayerSource {
                format: format_name(format).into(),
                rows: src.rows,
                cols: src.cols,
                pixel_size: [src.dx, src.dy],
                crs: src.crs.as_ref().map(|c| c.name.clone()),
                resampling: resampling.into(),
            }),
            uploaded_at: Some(
                humantime::format_rfc3339_millis(std::time::SystemTime::now()).to_string(),
            ),
        };
        let layer = StoredLayer {
            info: info.clone(),
            values,
        };
        let created = store.put_layer(terrain_id, owner, &layer).map_err(failed)?;
        Ok((info, created))
    }

    /// One of `owner`'s uploaded layers on a terrain (404 if there is none).
    pub fn uploaded_layer(
        &self,
        owner: &str,
        terrain_id: &str,
        name: &str,
    ) -> Result<StoredLayer, Problem> {
        // A name that could not have been stored is simply not there (and never
        // reaches the file system).
        if check_layer_name(name).is_err() {
            return Err(Problem::not_found("layer", name));
        }
        self.terrain_info(owner, terrain_id)?;
        self.inner
            .terrains
            .store()
            .get_layer(terrain_id, owner, name)
            .map_err(|e| layer_problem(format!("read layer {name}"), e))?
            .ok_or_else(|| Problem::not_found("layer", name))
    }

    /// Deletes one of `owner`'s layers (404 if there was none).
    pub fn delete_layer(&self, owner: &str, terrain_id: &str, name: &str) -> Result<(), Problem> {
        check_layer_name(name).map_err(|e| Problem::invalid(vec![e]))?;
        self.terrain_info(owner, terrain_id)?;
        let store = self.inner.terrains.store();
        match store.delete_layer(terrain_id, owner, name) {
            Ok(true) => Ok(()),
            Ok(false) => Err(Problem::not_found("layer", name)),
            Err(e) => Err(layer_problem(format!("delete layer {name}"), e)),
        }
    }

    /// The layers `owner` may weight on a terrain: the built-in ones, then theirs.
    pub(super) fn layer_list(
        &self,
        owner: &str,
        terrain_id: &str,
    ) -> Result<Vec<LayerInfo>, Problem> {
        let built_in = zones::BUILT_IN_LAYERS.iter().map(|n| LayerInfo {
            name: n.to_string(),
            kind: "built-in".into(),
            min: None,
            max: None,
            nan_count: None,
            coverage: None,
            source: None,
            uploaded_at: None,
        });
        let uploaded = self
            .inner
            .terrains
            .store()
            .list_layers(terrain_id, owner)
            .map_err(|e| layer_problem("list the terrain's layers".into(), e))?;
        Ok(built_in.chain(uploaded).collect())
    }

    /// The uploaded layers a request names, for `owner` on `terrain`; names not
    /// found are left for the overlay to report with their field.
    pub(crate) fn user_layers(
        &self,
        owner: &str,
        terrain: &Terrain,
        cost: &CostSpec,
    ) -> Result<UserLayers, Problem> {
        let mut out = UserLayers::default();
        for name in zones::user_layer_names(cost) {
            if out.0.contains_key(name) {
                continue;
            }
            if check_layer_name(name).is_err() {
                continue; // the overlay names the field
            }
            let found = self
                .inner
                .terrains
                .store()
                .get_layer(&terrain.id, owner, name)
                .map_err(|e| layer_problem(format!("read layer {name}"), e))?;
            if let Some(l) = found {
                out.0.insert(name.to_string(), l.values);
            }
        }
        Ok(out)
    }
}
