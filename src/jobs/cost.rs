//! `cost.rover`, `cost.energy` and `cost.time` resolved into the planner's
//! parameters: the rover presets live in `rover`, which `plan` does not know.

use crate::field::FieldError;
use crate::plan::CostSpec;
use crate::plan::objective::{CostParameters, EnergyParams, TimeParams};
use crate::plan::request::Footprint;
use crate::rover::RoverPreset;
use crate::rover::model::G;

/// Gravity a preset states, m/s^2: Perseverance's is Mars's.
fn gravity(p: RoverPreset) -> f64 {
    match p {
        RoverPreset::Perseverance => 3.721,
        RoverPreset::ThesisSixWheel | RoverPreset::OpenSourceRover => G,
    }
}

/// The preset `cost.rover` names (default `thesis-six-wheel`).
fn preset(cost: &CostSpec) -> Result<RoverPreset, FieldError> {
    match &cost.rover {
        None => Ok(RoverPreset::default()),
        Some(name) => {
            serde_json::from_value(serde_json::Value::String(name.clone())).map_err(|_| {
                FieldError::new(
                    "cost.rover",
                    format!(
                        "unknown rover preset {name:?}; presets are {:?}",
                        RoverPreset::NAMES
                    ),
                )
            })
        }
    }
}

/// The body `hybrid-astar` checks unless `planner.footprint` says otherwise: the
/// preset's overall size where it states one (Perseverance, 3 m x 2.7 m), else the
/// wheels' envelope, axle to axle plus a wheel radius each way by the widest track
/// (thesis-six-wheel 2.43 m x 1.76 m; tyre width is not modelled). An unknown
/// preset, refused when the request is decoded, gives the default's.
pub fn footprint(cost: &CostSpec) -> Footprint {
    let p = preset(cost).unwrap_or_default();
    if p == RoverPreset::Perseverance {
        return Footprint {
            length_m: 3.0,
            width_m: 2.7,
        };
    }
    let r = p.params();
    Footprint {
        length_m: r.d2 + r.d3 + 2.0 * r.wheel_radius_m,
        width_m: 2.0 * r.d1.max(r.d4),
    }
}

/// The parameters of `energy-v1` and `time-v1`: the request's, else the preset's.
pub fn resolve(cost: &CostSpec) -> Result<CostParameters, FieldError> {
    let p = preset(cost)?;
    let r = p.params();
    let e = cost.energy.clone().unwrap_or_default();
    let t = cost.time.clone().unwrap_or_default();
    Ok(CostParameters {
        rover: serde_json::to_value(p)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default(),
        energy: EnergyParams {
            mass_kg: e.mass_kg.unwrap_or(r.mass_kg),
            gravity_m_s2: e.gravity_m_s2.unwrap_or(gravity(p)),
            rolling_resistance: e.rolling_resistance.unwrap_or(r.rolling_resistance),
            drive_efficiency: e.drive_efficiency.unwrap_or(r.drive_efficiency),
            regen_efficiency: e.regen_efficiency.unwrap_or(0.0),
        },
        time: TimeParams {
            max_speed_m_s: t.max_speed_m_s.unwrap_or(r.max_speed_m_s),
            min_speed_fraction: t.min_speed_fraction.unwrap_or(0.1),
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_planner_default_is_the_default_preset() {
        assert_eq!(
            resolve(&CostSpec::default()).unwrap(),
            CostParameters::default()
        );
    }

    #[test]
    fn footprints_follow_the_preset() {
        let f = footprint(&CostSpec::default());
        assert!((f.length_m - 2.43).abs() < 1e-12 && (f.width_m - 1.76).abs() < 1e-12);
        let cost = CostSpec {
            rover: Some("perseverance".into()),
            ..CostSpec::default()
        };
        assert_eq!(footprint(&cost).width_m, 2.7);
    }

    #[test]
    fn presets_and_overrides() {
        let cost = CostSpec {
            rover: Some("perseverance".into()),
            energy: Some(crate::plan::EnergySpec {
                regen_efficiency: Some(0.3),
                ..Default::default()
            }),
            ..CostSpec::default()
        };
        let c = resolve(&cost).unwrap();
        assert_eq!(c.rover, "perseverance");
        assert_eq!((c.energy.gravity_m_s2, c.energy.mass_kg), (3.721, 1025.0));
        assert_eq!(c.energy.regen_efficiency, 0.3);
        let bad = CostSpec {
            rover: Some("curiosity".into()),
            ..CostSpec::default()
        };
        assert_eq!(resolve(&bad).unwrap_err().field, "cost.rover");
    }
}
