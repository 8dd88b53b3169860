//! The results of the cost-distance tasks: a `reachability` job's summary and the
//! raster kept beside it (costs and each cell's predecessor move, so the path to
//! any cell needs no new search), and a `matrix` job's tables.

use crate::plan::grid::matrix::Matrix;
use crate::plan::grid::reach::CostRaster;
use crate::plan::objective::CostParameters;
use crate::plan::output::{Endpoint, PlanStats};
use crate::plan::request::CostModel;
use crate::terrain::crs::Crs;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// A `reachability` job's result; the raster itself is `GET .../result?format=`
/// `f32`, `geotiff` or `png`, the isochrones `format=geojson`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ReachabilityResult {
    /// What the search reached.
    pub reachability: ReachabilityOut,
    /// Search statistics (`expanded`: cells settled).
    pub stats: PlanStats,
    /// The parameters an `energy-v1` or `time-v1` cost used.
    pub cost_parameters: CostParameters,
    /// The terrain's CRS (present when it has one), for the GeoTIFF and GeoJSON.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub crs: Option<Crs>,
}

/// What a cost-distance search reached.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ReachabilityOut {
    /// The cells the costs are from (each cell's cost is from the cheapest).
    pub sources: Vec<Endpoint>,
    /// The model the costs are in, and its unit.
    pub cost_model: CostModel,
    /// `m` (weighted metres), `Wh` or `s`.
    pub unit: String,
    /// The bound asked for, if any: cells costing more are unreached.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_cost: Option<f64>,
    /// Cells with a cost (sources included).
    pub reached_cells: u64,
    /// The largest cost of a reached cell.
    pub max_reached_cost: f64,
    /// Per threshold asked for, ascending: the cells within it.
    pub isochrones: Vec<IsochroneCount>,
    /// The raster's shape and placement (the terrain's): `rows` x `cols` cells of
    /// `cell_size_m`, cell (0, 0)'s centre at `origin`, row 0 south.
    pub rows: usize,
    /// Columns of the raster.
    pub cols: usize,
    /// Cell side, m.
    pub cell_size_m: f64,
    /// `[x, y]` of cell (0, 0)'s centre, m in the terrain's frame.
    pub origin: [f64; 2],
}

/// The cells within one isochrone's threshold.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct IsochroneCount {
    /// The threshold, in the cost model's unit.
    pub threshold: f64,
    /// Cells whose cost is at most `threshold`.
    pub cells: u64,
    /// Their area, m^2.
    pub area_m2: f64,
}

/// A `matrix` job's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct MatrixResult {
    /// The tables, sources by targets.
    pub matrix: MatrixOut,
    /// Statistics over all the searches (one per source).
    pub stats: PlanStats,
    /// The parameters `energy_wh` and `time_s` (and an energy or time cost) used.
    pub cost_parameters: CostParameters,
    /// The terrain's CRS (present when it has one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub crs: Option<Crs>,
}

/// Rows are sources, columns targets; `null` where the target is unreachable
/// from the source (`unreachable` says why).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct MatrixOut {
    /// The resolved sources, one per row.
    pub sources: Vec<Endpoint>,
    /// The resolved targets, one per column.
    pub targets: Vec<Endpoint>,
    /// Optimal cost under the job's model (exact).
    pub cost: Vec<Vec<Option<f64>>>,
    /// Horizontal length of each optimal path, m.
    pub length_m: Vec<Vec<Option<f64>>>,
    /// Its electrical energy under `energy-v1`, Wh.
    pub energy_wh: Vec<Vec<Option<f64>>>,
    /// Its driving time under `time-v1`, s.
    pub time_s: Vec<Vec<Option<f64>>>,
    /// Every pair with no path, and the reason.
    pub unreachable: Vec<Unreachable>,
    /// With `paths`: each optimal path's cell centres `[x, y, z]`, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<Vec<Vec<Option<Vec<Vec<f64>>>>>>)]
    pub paths: Option<Vec<Vec<Option<Polyline>>>>,
}

/// A path's cell centres `[x, y, z]`, m.
pub type Polyline = Vec<[f64; 3]>;

/// A pair a matrix has no path for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Unreachable {
    /// Index into `sources`.
    pub source: usize,
    /// Index into `targets`.
    pub target: usize,
    /// Why there is no path.
    pub reason: String,
}

/// The unit a model's costs are in.
pub fn unit(model: CostModel) -> &'static str {
    match model {
        CostModel::ReferenceV1 => "m",
        CostModel::EnergyV1 => "Wh",
        CostModel::TimeV1 => "s",
    }
}

/// Reached cells, the largest cost and the cells within each threshold.
pub fn summary(
    raster: &CostRaster,
    thresholds: &[f64],
    cell_size: f64,
) -> (u64, f64, Vec<IsochroneCount>) {
    let mut t: Vec<f64> = thresholds.to_vec();
    t.sort_by(f64::total_cmp);
    t.dedup();
    let mut within = vec![0u64; t.len()];
    let (mut reached, mut max) = (0u64, 0.0f64);
    for &c in raster.cost.iter().filter(|c| c.is_finite()) {
        reached += 1;
        max = max.max(c);
        for (w, &th) in within.iter_mut().zip(&t) {
            *w += u64::from(c <= th);
        }
    }
    let counts = t
        .iter()
        .zip(within)
        .map(|(&threshold, cells)| IsochroneCount {
            threshold,
            cells,
            area_m2: cells as f64 * cell_size * cell_size,
        })
        .collect();
    (reached, max, counts)
}

/// The matrix's tables, from the searches' entries.
pub fn matrix_out(
    m: &Matrix,
    sources: Vec<Endpoint>,
    targets: Vec<Endpoint>,
    paths: bool,
) -> MatrixOut {
    let table = |f: &dyn Fn(&crate::plan::grid::matrix::MatrixEntry) -> f64| {
        m.entries
            .iter()
            .map(|row| row.iter().map(|e| e.as_ref().map(f)).collect())
            .collect()
    };
    let mut unreachable = Vec::new();
    for (i, row) in m.entries.iter().enumerate() {
        for (j, e) in row.iter().enumerate() {
            if e.is_none() {
                unreachable.push(Unreachable {
                    source: i,
                    target: j,
                    reason: format!(
                        "no drivable path from sources[{i}] to targets[{j}] under the constraints, zones and layers"
                    ),
                });
            }
        }
    }
    MatrixOut {
        cost: table(&|e| e.cost),
        length_m: table(&|e| e.length_m),
        energy_wh: table(&|e| e.energy_wh),
        time_s: table(&|e| e.time_s),
        unreachable,
        paths: paths.then(|| {
            m.entries
                .iter()
                .map(|row| {
                    row.iter()
                        .map(|e| e.as_ref().map(|e| e.points.clone()))
                        .collect()
                })
                .collect()
        }),
        sources,
        targets,
    }
}

/// The raster kept with a reachability result: per cell its cost (`INFINITY`
/// where unreached) and predecessor code.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredRaster {
    pub rows: usize,
    pub cols: usize,
    pub cost: Vec<f64>,
    pub from: Vec<u8>,
}

impl StoredRaster {
    pub fn of(r: CostRaster) -> Self {
        Self {
            rows: r.rows,
            cols: r.cols,
            cost: r.cost,
            from: r.from,
        }
    }

    /// The costs as little-endian f64 bytes, as stored.
    pub fn cost_bytes(&self) -> Vec<u8> {
        self.cost.iter().flat_map(|c| c.to_le_bytes()).collect()
    }

    /// Back from the stored columns; `None` if they do not fit the shape.
    pub fn from_parts(rows: usize, cols: usize, cost: &[u8], from: Vec<u8>) -> Option<Self> {
        let n = rows.checked_mul(cols)?;
        if cost.len() != n * 8 || from.len() != n {
            return None;
        }
        let cost = cost
            .chunks_exact(8)
            .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")))
            .collect();
        Some(Self {
            rows,
            cols,
            cost,
            from,
        })
    }
}
