//! `energy-v1` and `time-v1` of `cost-model.md`: their parameters, their move costs
//! and a path's totals under each. Every result reports both totals, whatever its
//! objective, so any two paths compare on the same terms.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// `energy-v1`'s parameters, resolved (the job layer fills them from the rover
/// preset `cost.rover` and the request's `cost.energy`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct EnergyParams {
    /// Rover mass, kg.
    pub mass_kg: f64,
    /// Gravity, m/s^2 (Earth 9.80665, Mars 3.721, Moon 1.62).
    pub gravity_m_s2: f64,
    /// Rolling-resistance coefficient Crr.
    pub rolling_resistance: f64,
    /// Battery-to-wheel efficiency eta, in (0, 1].
    pub drive_efficiency: f64,
    /// Share of the energy of a downhill move recovered, rho in [0, 1] (0: none).
    pub regen_efficiency: f64,
}

/// `time-v1`'s parameters, resolved.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct TimeParams {
    /// Top speed on level ground, m/s.
    pub max_speed_m_s: f64,
    /// Speed floor as a share of the top speed, in (0, 1].
    pub min_speed_fraction: f64,
}

/// The parameters both models used, echoed in every result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct CostParameters {
    /// The rover preset the parameters started from.
    pub rover: String,
    /// `energy-v1`'s parameters, as used.
    pub energy: EnergyParams,
    /// `time-v1`'s parameters, as used.
    pub time: TimeParams,
}

/// The `thesis-six-wheel` preset's figures (`rover::RoverPreset`; a job-layer test
/// holds the two equal), for plans made without the job layer.
impl Default for CostParameters {
    fn default() -> Self {
        Self {
            rover: "thesis-six-wheel".into(),
            energy: EnergyParams {
                mass_kg: 600.0,
                gravity_m_s2: 9.80665,
                rolling_resistance: 0.15,
                drive_efficiency: 0.7,
                regen_efficiency: 0.0,
            },
            time: TimeParams {
                max_speed_m_s: 0.2,
                min_speed_fraction: 0.1,
            },
        }
    }
}

/// What a result's `energy_wh` and `time_s` are measured with: the parameters and
/// the job's slope limit (`time-v1`'s `theta_lim`).
#[derive(Debug, Clone, PartialEq)]
pub struct PathCosts {
    pub params: CostParameters,
    pub max_slope_deg: f64,
}

impl PathCosts {
    /// `(energy_wh, time_s)` of a path through `points`.
    pub fn of_path(&self, points: &[[f64; 3]]) -> (f64, f64) {
        (
            path_energy_wh(points, &self.params.energy),
            path_time_s(points, &self.params.time, self.max_slope_deg),
        )
    }
}

impl EnergyParams {
    /// `m g / 3600`: joules per metre of lift, in Wh.
    fn scale(&self) -> f64 {
        self.mass_kg * self.gravity_m_s2 / 3600.0
    }

    /// Energy of a move of horizontal length `d` climbing `dz`, Wh (negative when
    /// regeneration recovers some).
    #[inline(always)]
    pub fn move_wh(&self, d: f64, dz: f64) -> f64 {
        let w = self.rolling_resistance * d + dz;
        let e = if w >= 0.0 {
            w / self.drive_efficiency
        } else {
            self.regen_efficiency * w
        };
        self.scale() * e
    }

    /// `phi(z) = rho m g z / 3600`: `move_wh - (phi(b) - phi(a)) >= 0` on every move.
    #[inline(always)]
    pub fn potential(&self, z: f64) -> f64 {
        self.regen_efficiency * self.scale() * z
    }
}

impl TimeParams {
    /// Time of a move of horizontal length `d` climbing `dz` under the slope limit
    /// `theta_lim` (degrees), s.
    #[inline(always)]
    pub fn move_s(&self, d: f64, dz: f64, theta_lim_deg: f64) -> f64 {
        let l = (d * d + dz * dz).sqrt();
        if l == 0.0 {
            return 0.0;
        }
        let theta = dz.abs().atan2(d).to_degrees();
        let share = if theta_lim_deg > 0.0 {
            1.0 - theta / theta_lim_deg
        } else {
            0.0
        };
        l / (self.max_speed_m_s * share.max(self.min_speed_fraction))
    }
}

/// A polyline's horizontal length and climb per segment.
fn segments(points: &[[f64; 3]]) -> impl Iterator<Item = (f64, f64)> + '_ {
    points.windows(2).map(|w| {
        let (dx, dy) = (w[1][0] - w[0][0], w[1][1] - w[0][1]);
        ((dx * dx + dy * dy).sqrt(), w[1][2] - w[0][2])
    })
}

/// `energy-v1` of a path through `points` (each segment one move), Wh.
pub fn path_energy_wh(points: &[[f64; 3]], p: &EnergyParams) -> f64 {
    segments(points).map(|(d, dz)| p.move_wh(d, dz)).sum()
}

/// `time-v1` of a path through `points`, s.
pub fn path_time_s(points: &[[f64; 3]], p: &TimeParams, theta_lim_deg: f64) -> f64 {
    segments(points)
        .map(|(d, dz)| p.move_s(d, dz, theta_lim_deg))
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moves_follow_the_spec_and_reduced_costs_are_never_negative() {
        let mut e = CostParameters::default().energy;
        // Level: m g Crr d / (eta 3600).
        let level = e.move_wh(2.0, 0.0);
        assert!((level - 600.0 * 9.80665 * 0.15 * 2.0 / 0.7 / 3600.0).abs() < 1e-12);
        // Steep descent without regeneration costs nothing; with it, it returns energy.
        assert_eq!(e.move_wh(1.0, -1.0), 0.0);
        e.regen_efficiency = 0.5;
        assert!(e.move_wh(1.0, -1.0) < 0.0);
        for (d, dz) in [
            (1.0, -3.0),
            (1.0, -0.1),
            (1.4, 0.0),
            (1.0, 2.0),
            (0.5, -0.075),
        ] {
            let reduced = e.move_wh(d, dz) - (e.potential(dz) - e.potential(0.0));
            assert!(reduced >= -1e-15, "({d}, {dz}): {reduced}");
        }
        let t = CostParameters::default().time;
        assert!((t.move_s(1.0, 0.0, 30.0) - 5.0).abs() < 1e-12);
        // At the slope limit the floor applies: v = 0.1 v_max.
        let dz = 30f64.to_radians().tan();
        assert!((t.move_s(1.0, dz, 30.0) - (1.0 + dz * dz).sqrt() / 0.02).abs() < 1e-9);
    }
}
