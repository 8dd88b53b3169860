//! What a run returns: the result with its metrics, verdict and time series, as
//! they are serialized (a job result's `simulation`).

use crate::rover::model::RoverParams;
use crate::rover::settings::ControllerSettings;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// Why a run is not feasible.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "kebab-case")]
pub enum ReasonCode {
    /// The body tilt exceeded the rover's `max_tilt_deg`.
    TiltLimit,
    /// The static tip-over margin became negative.
    TipOver,
    /// The rover strayed farther from the path than `max_cross_track_m`.
    CrossTrack,
    /// A wheel stood over a missing (no-data or obstacle) cell.
    NoGround,
    /// The body centre left the terrain.
    OffTerrain,
    /// The run ended (time limit) before the goal was reached.
    GoalNotReached,
}

/// One reason, at the first point of an episode (consecutive steps with the
/// same problem are one reason).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct VerdictReason {
    /// What went wrong.
    pub code: ReasonCode,
    /// Human-readable account of the episode, with the values involved.
    pub message: String,
    /// Arc length along the path where the episode began, m.
    pub s_m: f64,
    /// Rover position x there, m (terrain frame).
    pub x: f64,
    /// Rover position y there, m (terrain frame).
    pub y: f64,
    /// Simulated time there, s.
    pub t: f64,
}

/// Whether a real vehicle could follow the path, and why not.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SimulationVerdict {
    /// True when the run reached the goal and broke no limit (`reasons` is empty).
    pub feasible: bool,
    /// Every problem found, in order of occurrence; empty when feasible.
    pub reasons: Vec<VerdictReason>,
}

/// Summary figures over every integration step (not only the returned samples).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SimulationMetrics {
    /// Whether the rover came within the controller's `goal_tolerance_m` of the goal
    /// at the end of the path.
    pub reached_goal: bool,
    /// Simulated time of the run, s (the time the goal was reached, if it was).
    pub duration_s: f64,
    /// When the goal was reached, s; null if it was not.
    pub time_to_goal_s: Option<f64>,
    /// Distance left to the goal at the end, m.
    pub final_distance_to_goal_m: f64,
    /// Horizontal length of the path, m.
    pub path_length_m: f64,
    /// Distance driven along the ground, m.
    pub distance_m: f64,
    /// Root mean square of the body centre's distance to the path, m.
    pub cross_track_rms_m: f64,
    /// Largest distance of the body centre to the path, m.
    pub cross_track_max_m: f64,
    /// Arc length where the largest cross-track error occurred, m.
    pub cross_track_max_s_m: f64,
    /// Root mean square of the heading relative to the path direction at the
    /// projection, every step (point turns included), deg.
    pub heading_error_rms_deg: f64,
    /// Largest |heading error| relative to the path direction at the projection,
    /// every step (point turns included), deg.
    pub heading_error_max_deg: f64,
    /// Electrical energy drawn, Wh.
    pub energy_wh: f64,
    /// Largest electrical power, W.
    pub peak_power_w: f64,
    /// Largest |pitch| of the body, deg.
    pub max_pitch_deg: f64,
    /// Largest |roll| of the body, deg.
    pub max_roll_deg: f64,
    /// Largest tilt of the ground plane under the rover, degrees.
    pub max_tilt_deg: f64,
    /// Smallest static tip-over margin (tip-over angle minus |roll| laterally,
    /// minus |pitch| longitudinally, whichever is less), degrees.
    pub min_tip_over_margin_deg: f64,
    /// Arc length where that margin occurred, m.
    pub min_tip_over_margin_s_m: f64,
    /// Time during which some wheel ran at its speed limit, s.
    pub wheel_speed_saturation_s: f64,
    /// Number of turns in place.
    pub point_turns: u32,
}

/// One point of the time series. Angles in degrees; wheels in the order
/// front-left, front-right, middle-left, middle-right, rear-left, rear-right.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SimulationSample {
    /// Simulated time since the start, s.
    pub t: f64,
    /// Body centre x, m (terrain frame).
    pub x: f64,
    /// Body centre y, m (terrain frame).
    pub y: f64,
    /// Ground height under the body centre, m.
    pub z: f64,
    /// Degrees counter-clockwise from +x.
    pub heading_deg: f64,
    /// Speed along the ground, m/s.
    pub speed_m_s: f64,
    /// Curvature of the drive steering, 1/m (0 while turning in place).
    pub curvature: f64,
    /// Yaw rate, rad/s.
    pub yaw_rate_rad_s: f64,
    /// Body pitch, deg, nose up positive.
    pub pitch_deg: f64,
    /// Body roll, deg, left side up positive.
    pub roll_deg: f64,
    /// Signed distance to the path, positive when left of it, m.
    pub cross_track_m: f64,
    /// Arc length of the projection on the path, m.
    pub s_m: f64,
    /// Electrical power, W.
    pub power_w: f64,
    /// `drive`, `steer` (corners swinging, rover stopped) or `point-turn`.
    pub mode: SampleMode,
    /// Steering angle of each wheel, deg, positive towards the left, in (-90, 90]
    /// (the middle wheels are not steered: always 0).
    pub steer_deg: [f64; 6],
    /// Angular speed of each wheel, rad/s, positive rolling forward.
    pub wheel_speed_rad_s: [f64; 6],
}

/// What the rover was doing at a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "kebab-case")]
pub enum SampleMode {
    /// Driving along the path.
    Drive,
    /// Stopped while the corners swing to or from the point-turn angles.
    Steer,
    /// Turning on the spot.
    PointTurn,
}

/// The result of a simulation (a job result's `simulation`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SimulationResult {
    /// Summary figures over every integration step.
    pub metrics: SimulationMetrics,
    /// Whether a real vehicle could follow the path, and why not.
    pub verdict: SimulationVerdict,
    /// The rover parameters used.
    pub rover: RoverParams,
    /// The controller settings used, defaults filled in.
    pub controller: ControllerSettings,
    /// Target speed used, m/s.
    pub speed_m_s: f64,
    /// Integration step, s.
    pub dt_s: f64,
    /// Integration steps taken.
    pub steps: u64,
    /// Time series, evenly spaced in time, at most `max_samples` points (default
    /// 500), first and last step included.
    pub samples: Vec<SimulationSample>,
}
