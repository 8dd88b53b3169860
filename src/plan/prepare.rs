//! From a request and a terrain to a setup ready to solve: the endpoints resolved
//! to cells and checked passable, the parameters checked, and the chosen family's
//! own setup built.

use super::cost::{CellVerdict, cell_verdict};
use super::error::PlanError;
use super::grid::setup::GridSetup;
use super::hybrid::setup::{self as hybrid, HybridSetup};
use super::objective::PathCosts;
use super::request::{Family, Location, PlanRequest};
use super::sampling::setup::SamplingSetup;
use super::validate::validate_params;
use super::zones;
use crate::field::FieldError;
use crate::terrain::Terrain;

/// A validated setup of one planner family, ready for [`super::solve`].
#[derive(Debug, Clone)]
pub enum Prepared {
    Grid(GridSetup),
    Sampling(SamplingSetup),
    Hybrid(Box<HybridSetup>),
}

impl Prepared {
    /// The start cell.
    pub fn start(&self) -> (usize, usize) {
        match self {
            Prepared::Grid(g) => g.start,
            Prepared::Sampling(s) => s.start,
            Prepared::Hybrid(h) => h.start_cell,
        }
    }

    /// The goal cell.
    pub fn goal(&self) -> (usize, usize) {
        match self {
            Prepared::Grid(g) => g.goal,
            Prepared::Sampling(s) => s.goal,
            Prepared::Hybrid(h) => h.goal_cell,
        }
    }

    /// What the result's energy and time are measured with.
    pub fn costs(&self) -> &PathCosts {
        match self {
            Prepared::Grid(g) => &g.costs,
            Prepared::Sampling(s) => &s.costs,
            Prepared::Hybrid(h) => &h.costs,
        }
    }

    /// The grid setup, for callers that run grid searches themselves.
    pub fn as_grid(&self) -> Option<&GridSetup> {
        match self {
            Prepared::Grid(g) => Some(g),
            _ => None,
        }
    }
}

/// Resolves a start or goal to a cell on the terrain and checks it is passable.
fn endpoint(
    terrain: &Terrain,
    loc: Option<&Location>,
    default: (usize, usize),
    name: &str,
    max_slope: f64,
) -> Result<(usize, usize), FieldError> {
    let grid = &terrain.grid;
    let (rows, cols) = (grid.rows(), grid.cols());
    let (r, c) = match loc {
        None => default,
        Some(Location {
            row: Some(r),
            col: Some(c),
            x: None,
            y: None,
            lon: None,
            lat: None,
        }) => {
            if *r < 0 || *c < 0 || *r as usize >= rows || *c as usize >= cols {
                return Err(FieldError::new(
                    name,
                    format!("{name} ({r},{c}) is outside the grid of {rows} x {cols} cells"),
                ));
            }
            (*r as usize, *c as usize)
        }
        Some(Location {
            row: None,
            col: None,
            x: Some(x),
            y: Some(y),
            lon: None,
            lat: None,
        }) => {
            if !(x.is_finite() && y.is_finite()) {
                return Err(FieldError::new(
                    name,
                    format!("{name} x and y must be finite"),
                ));
            }
            grid.nearest_cell(*x, *y).ok_or_else(|| {
                let (x0, y0) = (grid.origin()[0], grid.origin()[1]);
                let s = grid.cell_size();
                FieldError::new(
                    name,
                    format!(
                        "{name} ({x}, {y}) m is outside the grid, which spans x [{x0}, {}] and y [{y0}, {}] m",
                        x0 + s * (cols - 1) as f64,
                        y0 + s * (rows - 1) as f64
                    ),
                )
            })?
        }
        Some(_) => {
            return Err(FieldError::new(
                name,
                "give one of: `row` and `col`; `x` and `y` (metres, terrain CRS); `lon` and `lat` (degrees)",
            ));
        }
    };
    let verdict = cell_verdict(terrain, max_slope, grid.index(r, c));
    if verdict != CellVerdict::Ok {
        return Err(FieldError::new(
            name,
            format!("{name} ({r},{c}) {}", verdict.describe(max_slope)),
        ));
    }
    Ok((r, c))
}

/// `{lon, lat}` as the terrain's `{x, y}`; other locations as they are.
fn from_lonlat(terrain: &Terrain, loc: &Location, name: &str) -> Result<Location, FieldError> {
    let (lon, lat) = match (loc.lon, loc.lat) {
        (None, None) => return Ok(loc.clone()),
        (Some(lon), Some(lat))
            if loc.row.is_none() && loc.col.is_none() && loc.x.is_none() && loc.y.is_none() =>
        {
            (lon, lat)
        }
        _ => {
            return Err(FieldError::new(
                name,
                "give `lon` with `lat`, and neither with `row`/`col` or `x`/`y`",
            ));
        }
    };
    let [x, y] = lonlat_point(terrain, lon, lat, name)?;
    Ok(Location {
        x: Some(x),
        y: Some(y),
        ..Location::default()
    })
}

/// A longitude and latitude as the terrain's x/y, or why it has none.
fn lonlat_point(terrain: &Terrain, lon: f64, lat: f64, name: &str) -> Result<[f64; 2], FieldError> {
    let Some(crs) = terrain.grid.crs() else {
        return Err(FieldError::new(
            name,
            "the terrain has no CRS, so lon/lat cannot be placed on it: give row/col or x/y, or upload it with crs=...",
        ));
    };
    crs.lonlat()
        .and_then(|t| t.from_lonlat(lon, lat))
        .map(|(x, y)| [x, y])
        .map_err(|e| FieldError::new(name, format!("{name} ({lon}, {lat}): {}", e.0)))
}

/// The cell a location names (a point's nearest centre), passable or not: where a
/// raster computed on the terrain is read.
pub fn location_cell(
    terrain: &Terrain,
    l: &Location,
    name: &str,
) -> Result<(usize, usize), FieldError> {
    let [x, y] = location_point(terrain, l, name)?;
    terrain
        .grid
        .nearest_cell(x, y)
        .ok_or_else(|| FieldError::new(name, format!("{name} ({x}, {y}) m is outside the grid")))
}

/// Any form of location as the terrain's x/y, unsnapped: a cell's centre, the
/// point itself, or lon/lat through the CRS (for checking paths a client has).
pub fn location_point(terrain: &Terrain, l: &Location, name: &str) -> Result<[f64; 2], FieldError> {
    let g = &terrain.grid;
    match (l.row, l.col, l.x, l.y, l.lon, l.lat) {
        (Some(r), Some(c), None, None, None, None) => {
            if r < 0 || c < 0 || r as usize >= g.rows() || c as usize >= g.cols() {
                return Err(FieldError::new(
                    name,
                    format!("cell ({r},{c}) is outside the grid"),
                ));
            }
            let (x, y) = g.xy(r as usize, c as usize);
            Ok([x, y])
        }
        (None, None, Some(x), Some(y), None, None) if x.is_finite() && y.is_finite() => Ok([x, y]),
        (None, None, None, None, Some(lon), Some(lat)) => lonlat_point(terrain, lon, lat, name),
        _ => Err(FieldError::new(
            name,
            "give one of: [x, y]; {\"x\", \"y\"}; {\"lon\", \"lat\"}; {\"row\", \"col\"}",
        )),
    }
}

/// The request with every lon/lat location turned into terrain x/y, or the
/// request itself when it has none.
fn resolve_lonlat<'a>(
    terrain: &Terrain,
    req: &'a PlanRequest,
) -> Result<std::borrow::Cow<'a, PlanRequest>, Vec<FieldError>> {
    let has = |l: &Location| l.lon.is_some() || l.lat.is_some();
    if !(req
        .start
        .iter()
        .chain(req.goal.iter())
        .chain(req.via.iter())
        .any(has))
    {
        return Ok(std::borrow::Cow::Borrowed(req));
    }
    let mut out = req.clone();
    let mut errs = Vec::new();
    let mut fix = |l: &mut Location, name: &str| match from_lonlat(terrain, l, name) {
        Ok(v) => *l = v,
        Err(e) => errs.push(e),
    };
    if let Some(s) = out.start.as_mut() {
        fix(s, "start");
    }
    if let Some(g) = out.goal.as_mut() {
        fix(g, "goal");
    }
    for (i, v) in out.via.iter_mut().enumerate() {
        fix(v, &format!("via[{i}]"));
    }
    if errs.is_empty() {
        Ok(std::borrow::Cow::Owned(out))
    } else {
        Err(errs)
    }
}

/// Validates a request against a terrain, producing the setup to solve.
pub fn prepare(terrain: &Terrain, req: &PlanRequest) -> Result<Prepared, PlanError> {
    prepare_with(terrain, req, zones::UserLayers::none())
}

/// [`prepare`] with the terrain's uploaded layers, which `cost.layers` may name.
pub fn prepare_with(
    terrain: &Terrain,
    req: &PlanRequest,
    layers: &zones::UserLayers,
) -> Result<Prepared, PlanError> {
    let mut errs = validate_params(req);
    if !errs.is_empty() {
        return Err(PlanError::Invalid(errs));
    }
    let req = &*resolve_lonlat(terrain, req).map_err(PlanError::Invalid)?;
    let grid = &terrain.grid;
    let max_slope = req.constraints.max_slope_deg;
    let corner = (grid.rows() - 1, grid.cols() - 1);
    let start = endpoint(terrain, req.start.as_ref(), (0, 0), "start", max_slope);
    let goal = endpoint(terrain, req.goal.as_ref(), corner, "goal", max_slope);
    let mut via = Vec::with_capacity(req.via.len());
    for (i, v) in req.via.iter().enumerate() {
        match endpoint(terrain, Some(v), (0, 0), &format!("via[{i}]"), max_slope) {
            Ok(c) => via.push(c),
            Err(e) => errs.push(e),
        }
    }
    let (start, goal) = match (start, goal) {
        (Ok(s), Ok(g)) if errs.is_empty() => (s, g),
        (s, g) => {
            errs.extend(s.err());
            errs.extend(g.err());
            return Err(PlanError::Invalid(errs));
        }
    };
    // Zones apply to every family: the endpoints must be open under them too.
    let overlay = zones::build(terrain, req, layers).map_err(PlanError::Invalid)?;
    if let Some(ov) = &overlay {
        let names = ["start".to_string(), "goal".to_string()]
            .into_iter()
            .chain((0..via.len()).map(|i| format!("via[{i}]")));
        let cells = [start, goal].into_iter().chain(via.iter().copied());
        for (name, (r, c)) in names.zip(cells) {
            if let Some(why) = ov.describe(grid.index(r, c)) {
                errs.push(FieldError::new(
                    name.clone(),
                    format!("{name} ({r},{c}) {why}"),
                ));
            }
        }
        if !errs.is_empty() {
            return Err(PlanError::Invalid(errs));
        }
    }
    Ok(match req.planner.algorithm.family() {
        Family::Grid => Prepared::Grid(GridSetup::new(req, start, goal, via, overlay)),
        Family::Sampling => Prepared::Sampling(SamplingSetup::new(req, grid, start, goal, overlay)),
        Family::Hybrid => Prepared::Hybrid(Box::new(
            hybrid::prepare(terrain, req, start, goal, overlay).map_err(PlanError::Invalid)?,
        )),
    })
}
