//! No settings make the simulation panic or emit non-finite numbers: random values,
//! valid and invalid, for every numeric rover and controller field.

use proptest::prelude::*;
use rover_planner::rover::{SimulationSettings, simulate};
use rover_planner::terrain::{Grid, Terrain};
use serde_json::{Value, json};

const ROVER_FIELDS: [&str; 20] = [
    "d1",
    "d2",
    "d3",
    "d4",
    "wheel_radius_m",
    "mass_kg",
    "cg_height_m",
    "max_speed_m_s",
    "max_wheel_speed_rad_s",
    "max_accel_m_s2",
    "max_steer_deg",
    "max_steer_rate_deg_s",
    "min_turning_radius_m",
    "max_tilt_deg",
    "slowdown_start_deg",
    "min_slope_speed_factor",
    "rolling_resistance",
    "drive_efficiency",
    "steering_power_w",
    "idle_power_w",
];

const CONTROLLER_FIELDS: [&str; 14] = [
    "speed_m_s",
    "lookahead_time_s",
    "min_lookahead_m",
    "max_lookahead_m",
    "regulated_min_radius_m",
    "approach_distance_m",
    "min_approach_speed_ratio",
    "goal_tolerance_m",
    "rotate_in_place_deg",
    "rotate_exit_deg",
    "rotate_gain",
    "stanley_gain",
    "stanley_softening_m_s",
    "steer_time_constant_s",
];

/// Values that probe the ranges: zero, negatives, tiny, huge and ordinary ones.
fn value() -> impl Strategy<Value = f64> {
    prop_oneof![
        1 => Just(0.0),
        1 => Just(-1.0),
        1 => Just(1e-9),
        1 => Just(1e9),
        1 => Just(f64::MAX),
        1 => Just(90.0),
        12 => 0.01f64..2.0,
        6 => 1.0f64..100.0,
    ]
}

fn terrain() -> Terrain {
    // Bumpy ground with a hole, so contact, tilt and no-ground paths all run.
    let mut g = Grid::from_fn(40, 40, 0.5, [0.0, 0.0], |x, y| {
        0.4 * (x * 0.7).sin() + 0.3 * (y * 0.5).cos()
    })
    .unwrap();
    g.set_missing(g.index(20, 25));
    Terrain::new(g)
}

fn all_finite(v: &Value) -> bool {
    match v {
        Value::Number(n) => n.as_f64().is_some_and(f64::is_finite),
        Value::Array(a) => a.iter().all(all_finite),
        Value::Object(o) => o.values().all(all_finite),
        // serde_json writes a NaN or infinity as null; only optional fields may be.
        Value::Null => false,
        _ => true,
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn random_settings_never_panic(
        rover in proptest::collection::vec((0..ROVER_FIELDS.len(), value()), 0..4),
        controller in proptest::collection::vec((0..CONTROLLER_FIELDS.len(), value()), 0..4),
        stanley in any::<bool>(),
        heading in -360.0f64..360.0,
        preset in 0usize..3,
        dt in prop_oneof![4 => Just(0.05), 2 => Just(0.2), 1 => Just(1.0), 1 => Just(0.0)],
    ) {
        let name = ["thesis-six-wheel", "perseverance", "open-source-rover"][preset];
        let mut r = json!({ "preset": name });
        for (i, v) in rover {
            r[ROVER_FIELDS[i]] = json!(v);
        }
        let mut c = json!({"algorithm": if stanley { "stanley" } else { "pure-pursuit" }});
        for (i, v) in controller {
            c[CONTROLLER_FIELDS[i]] = json!(v);
        }
        let body = json!({
            "rover": r,
            "controller": c,
            "dt_s": dt,
            "initial_heading_deg": heading,
            "max_duration_s": 200,
            "max_samples": 20
        });
        let path = [[3.0, 3.0, 0.0], [10.0, 8.0, 0.0], [12.0, 15.0, 0.0], [4.0, 16.0, 0.0]];
        match SimulationSettings::from_value(body) {
            Err(e) => prop_assert!(!e.field.is_empty() && !e.message.is_empty()),
            Ok(s) => {
                let out = simulate(&terrain(), &path, &s).unwrap();
                let mut v = serde_json::to_value(&out).unwrap();
                // The one optional number.
                v["metrics"]["time_to_goal_s"] = json!(0);
                v["controller"]["speed_m_s"] = json!(0);
                prop_assert!(all_finite(&v), "non-finite output: {}", v["metrics"]);
                prop_assert!(out.samples.len() <= 20);
                prop_assert!(out.metrics.duration_s <= 200.0 + 1e-9);
            }
        }
    }
}

/// A rover that can barely steer (`max_steer_deg` 1e-9) once sent pure pursuit
/// looking for a reachable carrot along turning circles of ~1e11 m, a step at a
/// time: the run never ended. It must end, and within a generous watchdog.
#[test]
fn a_rover_that_can_barely_steer_still_finishes() {
    let body = json!({
        "controller": {"algorithm": "pure-pursuit"},
        "dt_s": 0.05,
        "initial_heading_deg": -303.26899135275926,
        "max_duration_s": 200,
        "max_samples": 20,
        "rover": {"max_steer_deg": 1e-9, "preset": "thesis-six-wheel", "wheel_radius_m": 1.647408748490238}
    });
    let s = SimulationSettings::from_value(body).unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let path = [
            [3.0, 3.0, 0.0],
            [10.0, 8.0, 0.0],
            [12.0, 15.0, 0.0],
            [4.0, 16.0, 0.0],
        ];
        let _ = tx.send(simulate(&terrain(), &path, &s).map(|o| o.metrics.duration_s));
    });
    let duration = rx
        .recv_timeout(std::time::Duration::from_secs(60))
        .expect("the simulation ended")
        .unwrap();
    assert!(duration <= 200.0 + 1e-9, "{duration}");
}
