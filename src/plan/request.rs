//! The planning part of a job request: what to plan with, under which limits.
//! Terrain is not here: a planner only ever sees a resolved [`crate::terrain::Terrain`].

use super::objective::{CostParameters, PathCosts};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// Planning algorithms this build provides.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "kebab-case")]
pub enum Algorithm {
    /// A* on the grid (`weight` > 1 makes it weighted A*).
    #[default]
    Astar,
    /// Dijkstra on the grid (A* with a zero heuristic).
    Dijkstra,
    /// The thesis's terrain-aware A*: eq. 3.9 heuristic
    /// `alpha*h_dist + beta*h_normal + gamma*|z - z_goal|` on the eq. 4.0 cost.
    ThesisAstar,
    // --- Sampling planners (`plan::sampling`); they share the RRT-family parameters.
    /// RRT as the thesis ran it (LaValle 1998): goal bias, fixed step, turn/height limits.
    Rrt,
    /// RRT* (Karaman & Frazzoli 2011): choose-parent and rewiring; anytime.
    RrtStar,
    /// Informed RRT* (Gammell et al. 2014): RRT* that samples the ellipse of states
    /// that can still improve the best path once one exists.
    InformedRrtStar,
    /// Theta*-RRT (Palmieri et al. 2016): an any-angle Theta* path biases the samples;
    /// SE(2) steering with a minimum turning radius.
    ThetaRrt,
    /// Hybrid-A* in SE(2) (`plan::hybrid`): curvature-bounded paths, optional reverse
    /// and turns in place, every pose checked for pitch and roll at the rover's heading.
    HybridAstar,
}

/// The three kinds of planner: each has its own setup and validation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Family {
    /// Best-first search over grid cells (`plan::grid`).
    Grid,
    /// The RRT family in continuous coordinates (`plan::sampling`).
    Sampling,
    /// Best-first search over SE(2) poses (`plan::hybrid`).
    Hybrid,
}

impl Algorithm {
    pub fn family(self) -> Family {
        match self {
            Algorithm::Astar | Algorithm::Dijkstra | Algorithm::ThesisAstar => Family::Grid,
            Algorithm::Rrt
            | Algorithm::RrtStar
            | Algorithm::InformedRrtStar
            | Algorithm::ThetaRrt => Family::Sampling,
            Algorithm::HybridAstar => Family::Hybrid,
        }
    }

    /// True for the RRT family, which `plan::solve` routes to `plan::sampling`.
    pub fn is_sampling(self) -> bool {
        self.family() == Family::Sampling
    }
}

/// Grid heuristics, in metres.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "kebab-case")]
pub enum HeuristicKind {
    /// `s * sqrt(dr^2 + dc^2)`: admissible and consistent on `reference-v1`.
    #[default]
    Euclidean,
    /// `s * (max + (sqrt 2 - 1) min)` of |dr|, |dc|: admissible.
    Octile,
    /// `s * (|dr| + |dc|)`: admissible only with 4-connectivity.
    Manhattan,
    /// `s * max(|dr|, |dc|)`: admissible.
    Chebyshev,
}

/// Post-processing of a planned path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "kebab-case")]
pub enum Smoothing {
    /// The path as found (the grid planners' default).
    #[default]
    None,
    /// Line-of-sight shortcuts, each re-validated against every constraint at
    /// sub-cell resolution; kept only where they do not raise the cost.
    AnyAngle,
}

/// Which tree nodes RRT* tries as parents of a new node and rewires through it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "kebab-case")]
pub enum Rewiring {
    /// The `ceil(e (1 + 1/d) 1.1 ln n)` nearest nodes (d = 2), as OMPL's RRT*.
    #[default]
    KNearest,
    /// The nodes within `min(step, gamma (ln n / n)^(1/2))` (Karaman & Frazzoli).
    Radius,
}

/// What a sampling planner does with an extension that breaks a limit part way.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "kebab-case")]
pub enum Extension {
    /// Keep it up to the last valid state (found to half a cell), if that part is
    /// at least a cell long.
    Partial,
    /// Refuse it whole (the thesis's RRT).
    Whole,
}

/// Which final headings are acceptable (`hybrid-astar`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "kebab-case")]
pub enum GoalHeading {
    /// Any heading (the default without `goal_heading_deg`).
    Any,
    /// `goal_heading_deg` within the tolerance (the default with it).
    Forward,
    /// `goal_heading_deg` or its opposite.
    Bidirectional,
}

/// Planner selection and parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerSpec {
    /// Algorithm (default `astar`).
    pub algorithm: Algorithm,
    /// Heuristic for `astar` (default `euclidean`); `dijkstra` ignores it.
    pub heuristic: HeuristicKind,
    /// 8 (default) or 4.
    pub connectivity: u8,
    /// Heuristic weight w >= 1 (default 1); the result's cost is within w x optimal.
    pub weight: f64,
    /// Seed for randomised planners (default 42); grid planners are deterministic and
    /// ignore it.
    pub seed: Option<u64>,
    /// Largest number of node expansions (default: the server's cap). RRT family:
    /// iterations (samples drawn), default 10,000 (the thesis's `max_iter`).
    pub max_iterations: Option<u64>,
    /// Planning time limit in milliseconds (default: the server's cap).
    pub time_limit_ms: Option<u64>,
    /// `thesis-astar`: weight of the Euclidean distance term (default 1).
    pub alpha: f64,
    /// `thesis-astar`: weight of the normal-angle term, radians (default 1).
    pub beta: f64,
    /// `thesis-astar`: weight of the height-difference term, metres (default 1).
    pub gamma: f64,
    /// `none` or `any-angle`: line-of-sight shortcuts after planning, each
    /// re-validated against every constraint. Default: `none` for grid planners,
    /// `any-angle` for the RRT family (which also rounds corners to
    /// `min_turning_radius_m`); `hybrid-astar` takes only `none`.
    pub smoothing: Option<Smoothing>,
    /// Grid planners: search from both ends at once, on two threads. Absent (the
    /// default): on terrains of at least 262,144 cells (512 x 512); `true`: on any;
    /// `false`: never. The cost is the same optimum, and the path is the same on
    /// every run, whichever side runs faster (the sides meet in lockstep rounds).
    /// It runs where the one-sided search would be exact with a consistent
    /// heuristic (`dijkstra`, `astar` other than `manhattan` on 8 neighbours,
    /// `thesis-astar` with alpha <= 1 and beta = gamma = 0), weight 1 and no goal
    /// tolerance; `stats.bidirectional` says whether it did. About 2x faster on
    /// large grids where both cores are free.
    pub bidirectional: Option<bool>,
    // --- RRT family (`rrt`, `rrt-star`, `informed-rrt-star`, `theta-rrt`); grid
    // planners ignore these. Defaults are the thesis's RRT inputs.
    /// Length of one extension, metres. Default: 1 (the thesis's `step_size`) for
    /// `rrt`; for `rrt-star`, `informed-rrt-star` and `theta-rrt` derived from the
    /// terrain: the diagonal of its extent / 72, within [max(1 m, 2 cells), 64 cells]
    /// (about 10 m on 1024 x 1024 cells of 0.5 m, 1 m on the thesis's 50 m terrain);
    /// `result.sampling.step_size_m` says which was used. A step given here is also
    /// the window of `max_height_step_m`; a derived one is not (the window stays 1 m).
    pub step_size_m: Option<f64>,
    /// `rrt-star`, `informed-rrt-star`: `k-nearest` (default, as OMPL's RRT*) or
    /// `radius`.
    pub rewiring: Option<Rewiring>,
    /// `partial` (the default of `rrt-star` and `informed-rrt-star`): an extension
    /// that breaks a limit part way keeps its valid part; `whole` (the default of
    /// `rrt`, as the thesis's, and of `theta-rrt`): it is refused.
    pub extension: Option<Extension>,
    /// Probability of sampling the goal, in [0, 1] (default 0.3 as in the thesis;
    /// 0.05 for `rrt-star` and `informed-rrt-star`, which use it only until a first path).
    pub goal_bias: Option<f64>,
    /// Largest angle between a new edge and its parent's edge, degrees, in [0, 180]
    /// (default 40 as in the thesis; 180, i.e. none, for `rrt-star` and
    /// `informed-rrt-star`). `theta-rrt` bounds curvature instead.
    pub max_turn_deg: Option<f64>,
    /// Largest height change between points one window apart along an edge, metres
    /// (default 1.5, the thesis's `max_height`); the window is `step_size_m` when
    /// given, else 1 m (`result.sampling.height_step_window_m`).
    pub max_height_step_m: Option<f64>,
    /// Smallest turning radius, metres, >= 0: `theta-rrt` steers with it (default 1) and
    /// smoothing rounds corners with it (default: none for the other RRT planners).
    /// `hybrid-astar`: curvature <= 1 / this, in [0.01, 1000] (default 0.4, Nav2's).
    pub min_turning_radius_m: Option<f64>,
    /// Grid planners: stop at any cell whose centre lies within this many metres of
    /// the goal (default 0). RRT family: a node this close to the goal tries to
    /// connect to it (default: the step). `hybrid-astar`: how far from the goal the
    /// path may end (default half a cell).
    pub goal_tolerance_m: Option<f64>,
    /// Deprecated spelling of `smoothing`: `true` is `any-angle`, `false` is `none`.
    #[schema(deprecated)]
    pub smooth: Option<bool>,
    /// Return the search tree in `result.sampling.tree`, for plotting (default false).
    pub return_tree: Option<bool>,
    // --- `hybrid-astar` only (others reject them); defaults from Nav2 Smac Hybrid-A*
    // where it has the parameter (`plan::hybrid::DEFAULT_*`).
    /// Allow driving in reverse: Reeds-Shepp curves (default false: Dubins).
    pub allow_reverse: Option<bool>,
    /// Allow turning in place (default false).
    pub allow_point_turn: Option<bool>,
    /// Heading bins per full turn, 4-360 (default 72).
    pub heading_bins: Option<u32>,
    /// Start heading, degrees counter-clockwise from +x (default: towards the goal).
    pub start_heading_deg: Option<f64>,
    /// Goal heading, degrees counter-clockwise from +x (default: none, any heading).
    pub goal_heading_deg: Option<f64>,
    /// `any`, `forward` or `bidirectional` (default `forward` with
    /// `goal_heading_deg`, `any` without).
    pub goal_heading: Option<GoalHeading>,
    /// How far from the goal heading the path may end, degrees (default half a bin).
    pub goal_heading_tolerance_deg: Option<f64>,
    /// Cost multiplier of turning motions, >= 1 (default 1.2).
    pub non_straight_penalty: Option<f64>,
    /// Added to the multiplier when the steering changes into a turn, >= 0 (default 0).
    pub change_penalty: Option<f64>,
    /// Cost multiplier of reverse motions, >= 1 (default 2).
    pub reverse_penalty: Option<f64>,
    /// Cost per radian turned in place, >= 0 (default 1).
    pub point_turn_penalty: Option<f64>,
    /// Analytic expansion every max(h / ratio, ratio) expansions, h in cells (default 3.5).
    pub analytic_expansion_ratio: Option<f64>,
    /// Longest analytic curve accepted, metres; 0 turns it off (default 3).
    pub analytic_expansion_max_length_m: Option<f64>,
    /// `hybrid-astar`: the rover's body, a rectangle centred on the pose and turned
    /// to its heading; a pose is valid only where every cell whose centre lies
    /// inside or on it may be entered (cells off the grid block nothing). Default:
    /// the `cost.rover` preset's size (thesis-six-wheel 2.43 m x 1.76 m);
    /// `{"length_m": 0, "width_m": 0}` checks the pose's point alone.
    pub footprint: Option<Footprint>,
}

/// A rover footprint (`planner.footprint`): both sides zero (a point) or both > 0.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Footprint {
    /// Along the heading, metres, in [0, 100].
    pub length_m: f64,
    /// Across the heading, metres, in [0, 100].
    pub width_m: f64,
}

impl Footprint {
    /// Whether this is the point (no body to check).
    pub fn is_point(&self) -> bool {
        self.length_m == 0.0 && self.width_m == 0.0
    }
}

impl PlannerSpec {
    /// The smoothing asked for, under either name, or the family's default.
    /// Validation refuses the two names disagreeing.
    pub fn smoothing_or(&self, default: Smoothing) -> Smoothing {
        self.smoothing
            .or(self.smooth.map(|on| {
                if on {
                    Smoothing::AnyAngle
                } else {
                    Smoothing::None
                }
            }))
            .unwrap_or(default)
    }
}

impl Default for PlannerSpec {
    fn default() -> Self {
        Self {
            algorithm: Algorithm::Astar,
            heuristic: HeuristicKind::Euclidean,
            connectivity: 8,
            weight: 1.0,
            seed: None,
            max_iterations: None,
            time_limit_ms: None,
            alpha: 1.0,
            beta: 1.0,
            gamma: 1.0,
            smoothing: None,
            bidirectional: None,
            step_size_m: None,
            rewiring: None,
            extension: None,
            goal_bias: None,
            max_turn_deg: None,
            max_height_step_m: None,
            min_turning_radius_m: None,
            goal_tolerance_m: None,
            smooth: None,
            return_tree: None,
            allow_reverse: None,
            allow_point_turn: None,
            heading_bins: None,
            start_heading_deg: None,
            goal_heading_deg: None,
            goal_heading: None,
            goal_heading_tolerance_deg: None,
            non_straight_penalty: None,
            change_penalty: None,
            reverse_penalty: None,
            point_turn_penalty: None,
            analytic_expansion_ratio: None,
            analytic_expansion_max_length_m: None,
            footprint: None,
        }
    }
}

/// Vehicle limits the path must respect.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields, default)]
pub struct Constraints {
    /// Largest slope angle of a cell the rover may enter, degrees (default 30).
    pub max_slope_deg: f64,
    /// Largest height difference of one move in metres (default: no limit).
    pub max_step_m: Option<f64>,
    /// `hybrid-astar`: largest pitch at the rover's heading, degrees (default 30).
    pub max_pitch_deg: Option<f64>,
    /// `hybrid-astar`: largest roll at the rover's heading, degrees (default 25).
    pub max_roll_deg: Option<f64>,
    /// Areas the path must not enter: GeoJSON Polygon or MultiPolygon geometries in
    /// the terrain's frame (or lon/lat with `frame: lonlat`). A cell whose centre is
    /// inside or on the boundary is impassable (every planner).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    #[schema(value_type = Vec<Object>)]
    pub keep_out: Vec<serde_json::Value>,
    /// Metres a cell centre must keep from the centre of every impassable cell
    /// (missing, too steep, keep-out), in (0, 1e6] (every planner).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clearance_m: Option<f64>,
    /// Frame of `keep_out`: the terrain's x/y (default) or `lonlat`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frame: Option<Frame>,
}

impl Default for Constraints {
    fn default() -> Self {
        Self {
            max_slope_deg: 30.0,
            max_step_m: None,
            max_pitch_deg: None,
            max_roll_deg: None,
            keep_out: Vec::new(),
            clearance_m: None,
            frame: None,
        }
    }
}

/// Which coordinates a request's geometry is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum Frame {
    /// The terrain's own x/y (its CRS, or local metres).
    Terrain,
    /// Longitude/latitude degrees (WGS 84 on the Earth), for a terrain with a CRS.
    Lonlat,
}

/// A penalty zone: moves into it cost `factor` times more.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Zone {
    /// GeoJSON Polygon or MultiPolygon (frame: `cost.frame`).
    #[schema(value_type = Object)]
    pub geometry: serde_json::Value,
    /// Multiplier of a move's base cost when its destination centre is inside, in
    /// [1, 1e6]; the largest applies where zones overlap.
    pub factor: f64,
}

/// A weighted layer: each move adds `weight * L(b) * l`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct LayerWeight {
    /// A built-in layer: `slope` (degrees), `step` (m) or `roughness` (m).
    pub name: String,
    /// Weight per unit of the layer per metre travelled, in [0, 1e6].
    pub weight: f64,
    /// Cells whose value is above this are impassable (default: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub impassable_above: Option<f64>,
}

/// Cost models of `cost-model.md`: what a search minimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
pub enum CostModel {
    /// `sqrt(d^2 + dz^2) * (1 + k (1 - n_a . n_b))`, metres-like (the default).
    #[default]
    #[serde(rename = "reference-v1")]
    ReferenceV1,
    /// Electrical energy drawn, Wh: rolling resistance and lift over the drive
    /// efficiency, regeneration downhill (grid planners `astar`, `dijkstra`).
    #[serde(rename = "energy-v1")]
    EnergyV1,
    /// Driving time, s: slower on slopes (grid planners `astar`, `dijkstra`).
    #[serde(rename = "time-v1")]
    TimeV1,
}

/// The objective and its parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields, default)]
pub struct CostSpec {
    /// Cost model (default `reference-v1`). Whatever it is, every result reports its
    /// path's `energy_wh` and `time_s`.
    pub model: CostModel,
    /// `k` of eq. 4.0, >= 0 (default 1); `reference-v1` only.
    pub normal_weight: f64,
    /// Rover preset the `energy` and `time` parameters default to:
    /// `thesis-six-wheel` (default), `perseverance` or `open-source-rover`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rover: Option<String>,
    /// `energy-v1` parameters; each absent one is the preset's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub energy: Option<EnergySpec>,
    /// `time-v1` parameters; each absent one is the preset's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<TimeSpec>,
    /// Penalty zones (every planner; `cost-model.md` and docs/zones.md say how
    /// continuous paths are charged).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub zones: Vec<Zone>,
    /// Weighted layers added to every move (every planner).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub layers: Vec<LayerWeight>,
    /// Frame of `zones`: the terrain's x/y (default) or `lonlat`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frame: Option<Frame>,
}

impl Default for CostSpec {
    fn default() -> Self {
        Self {
            model: CostModel::ReferenceV1,
            normal_weight: 1.0,
            rover: None,
            energy: None,
            time: None,
            zones: Vec::new(),
            layers: Vec::new(),
            frame: None,
        }
    }
}

/// `energy-v1` parameters as a request gives them.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct EnergySpec {
    /// Rover mass, kg, in (0, 1e6].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_kg: Option<f64>,
    /// Gravity, m/s^2, in (0, 100] (Earth 9.80665, Mars 3.721, Moon 1.62).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity_m_s2: Option<f64>,
    /// Rolling-resistance coefficient, in [0, 2].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rolling_resistance: Option<f64>,
    /// Drive efficiency, in (0, 1].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drive_efficiency: Option<f64>,
    /// Regeneration efficiency, in [0, 1] (default 0: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub regen_efficiency: Option<f64>,
}

/// `time-v1` parameters as a request gives them.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct TimeSpec {
    /// Top speed, m/s, in (0, 100].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_speed_m_s: Option<f64>,
    /// Speed floor as a share of the top speed, in (0, 1] (default 0.1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_speed_fraction: Option<f64>,
}

/// A start, goal or via point: a cell `{row, col}`, a point `{x, y}` in the
/// terrain's CRS (metres), or `{lon, lat}` in degrees (WGS 84 on the Earth,
/// planetocentric on other bodies) for a terrain with a CRS. Points are snapped to
/// the nearest cell centre; row 0 is the southern row (a GDAL pixel line counts
/// from the north).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Location {
    /// Cell row, in [0, rows) (row 0 = south, rows grow with y); give with `col`,
    /// not with `x`/`y`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub row: Option<i64>,
    /// Cell column, in [0, cols) (columns grow with x); give with `row`, not with
    /// `x`/`y`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub col: Option<i64>,
    /// Point x, m (terrain frame), on the grid; give with `y`, not with `row`/`col`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x: Option<f64>,
    /// Point y, m (terrain frame), on the grid; give with `x`, not with `row`/`col`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y: Option<f64>,
    /// Longitude, degrees east (WGS 84 on the Earth, planetocentric elsewhere);
    /// give with `lat`, for a terrain with a CRS.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lon: Option<f64>,
    /// Latitude, degrees north; give with `lon`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lat: Option<f64>,
}

impl PlanRequest {
    /// What the result's energy and time are measured with.
    pub fn path_costs(&self) -> PathCosts {
        PathCosts {
            params: self.cost_parameters.clone(),
            max_slope_deg: self.constraints.max_slope_deg,
        }
    }
}

impl Location {
    pub fn cell(row: i64, col: i64) -> Self {
        Self {
            row: Some(row),
            col: Some(col),
            ..Self::default()
        }
    }
}

/// Everything a planner needs besides the terrain.
#[derive(Debug, Clone, Default)]
pub struct PlanRequest {
    pub start: Option<Location>,
    pub goal: Option<Location>,
    /// Points to pass through, in order.
    pub via: Vec<Location>,
    pub planner: PlannerSpec,
    pub constraints: Constraints,
    pub cost: CostSpec,
    pub waypoints: usize,
    /// `cost.energy` and `cost.time` resolved against the rover preset (by the job
    /// layer, which knows the presets).
    pub cost_parameters: CostParameters,
}
