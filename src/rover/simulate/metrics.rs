//! Metrics bookkeeping: the running figures over every step, and the thinning of
//! the time series to a bounded number of evenly spaced samples.

use super::result::{SimulationMetrics, SimulationSample};

/// Downsampling without knowing the run's length: keep every `stride`-th step and
/// double the stride (dropping every other kept sample) whenever more than
/// `2 cap` are held, so memory stays bounded and spacing stays even.
pub(super) struct Thinner {
    cap: usize,
    stride: u64,
    kept: Vec<SimulationSample>,
}

impl Thinner {
    pub(super) fn new(cap: usize) -> Self {
        Thinner {
            cap,
            stride: 1,
            kept: Vec::new(),
        }
    }

    pub(super) fn push(&mut self, step: u64, s: SimulationSample) {
        if self.cap == 0 || !step.is_multiple_of(self.stride) {
            return;
        }
        self.kept.push(s);
        if self.kept.len() > 2 * self.cap {
            let mut i = 0;
            self.kept.retain(|_| {
                i += 1;
                i % 2 == 1
            });
            self.stride *= 2;
        }
    }

    /// At most `cap` samples evenly spread over the kept ones, the last step included.
    pub(super) fn finish(mut self, last: SimulationSample) -> Vec<SimulationSample> {
        if self.cap == 0 {
            return Vec::new();
        }
        if self.kept.last().is_none_or(|k| k.t != last.t) {
            self.kept.push(last);
        }
        let m = self.kept.len();
        if m <= self.cap {
            return self.kept;
        }
        if self.cap == 1 {
            return vec![self.kept.swap_remove(0)];
        }
        (0..self.cap)
            .map(|i| {
                let j = (i as f64 * (m - 1) as f64 / (self.cap - 1) as f64).round() as usize;
                self.kept[j].clone()
            })
            .collect()
    }
}

/// Running figures over every integration step, turned into
/// [`SimulationMetrics`] at the end.
pub(super) struct Tally {
    sum_ct2: f64,
    sum_he2: f64,
    n: u64,
    ct_max: f64,
    ct_max_s: f64,
    he_max: f64,
    pub(super) energy_j: f64,
    peak_power: f64,
    pub(super) distance: f64,
    max_pitch: f64,
    max_roll: f64,
    max_tilt: f64,
    min_margin: f64,
    min_margin_s: f64,
    pub(super) saturated_s: f64,
    pub(super) point_turns: u32,
}

impl Tally {
    pub(super) fn new() -> Self {
        Tally {
            sum_ct2: 0.0,
            sum_he2: 0.0,
            n: 0,
            ct_max: 0.0,
            ct_max_s: 0.0,
            he_max: 0.0,
            energy_j: 0.0,
            peak_power: 0.0,
            distance: 0.0,
            max_pitch: 0.0,
            max_roll: 0.0,
            max_tilt: 0.0,
            min_margin: f64::INFINITY,
            min_margin_s: 0.0,
            saturated_s: 0.0,
            point_turns: 0,
        }
    }

    /// Books one step: the cross-track error at arc length `s`, the heading error,
    /// pitch, roll and tilt in degrees, the tip-over margin and the power.
    pub(super) fn observe(
        &mut self,
        cross_track: f64,
        s: f64,
        heading_err: f64,
        [pitch_d, roll_d, tilt_d]: [f64; 3],
        margin: f64,
        power: f64,
    ) {
        let ct = cross_track.abs();
        self.sum_ct2 += ct * ct;
        self.sum_he2 += heading_err * heading_err;
        self.n += 1;
        if ct > self.ct_max {
            self.ct_max = ct;
            self.ct_max_s = s;
        }
        self.he_max = self.he_max.max(heading_err.abs());
        self.max_pitch = self.max_pitch.max(pitch_d.abs());
        self.max_roll = self.max_roll.max(roll_d.abs());
        self.max_tilt = self.max_tilt.max(tilt_d);
        if margin < self.min_margin {
            self.min_margin = margin;
            self.min_margin_s = s;
        }
        self.peak_power = self.peak_power.max(power);
    }

    /// The summary of a run that ended at `last`, `final_to_goal` short of the goal.
    pub(super) fn metrics(
        &self,
        reached: bool,
        last: &SimulationSample,
        final_to_goal: f64,
        path_length_m: f64,
    ) -> SimulationMetrics {
        let nf = self.n.max(1) as f64;
        SimulationMetrics {
            reached_goal: reached,
            duration_s: last.t,
            time_to_goal_s: reached.then_some(last.t),
            final_distance_to_goal_m: final_to_goal,
            path_length_m,
            distance_m: self.distance,
            cross_track_rms_m: (self.sum_ct2 / nf).sqrt(),
            cross_track_max_m: self.ct_max,
            cross_track_max_s_m: self.ct_max_s,
            heading_error_rms_deg: (self.sum_he2 / nf).sqrt().to_degrees(),
            heading_error_max_deg: self.he_max.to_degrees(),
            energy_wh: self.energy_j / 3600.0,
            peak_power_w: self.peak_power,
            max_pitch_deg: self.max_pitch,
            max_roll_deg: self.max_roll,
            max_tilt_deg: self.max_tilt,
            min_tip_over_margin_deg: self.min_margin,
            min_tip_over_margin_s_m: self.min_margin_s,
            wheel_speed_saturation_s: self.saturated_s,
            point_turns: self.point_turns,
        }
    }
}
