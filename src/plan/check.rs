//! Checking a path someone already has against a terrain, the job's limits and
//! today's zones and layers (`POST /v1/validate`): every stretch that breaks a rule,
//! with its arc length, position, worst value and the limit.
//!
//! The polyline is sampled every quarter cell. At each sample the cell whose centre
//! is nearest gives height, slope and the overlay's verdicts (clearance, layers); a
//! keep-out is tested on the sample point itself where its cells are near, so its
//! arc length is exact to the sampling step (a sliver thinner than a cell that
//! holds no cell centre is invisible here, as it is to the planner). Consecutive samples breaking the same rule are one violation,
//! reported where the stretch starts, with the worst value along it.

use super::cost::{CellVerdict, cell_verdict};
use super::request::PlanRequest;
use super::trajectory::tilt_at;
use super::zones::{self, CLEARANCE, LAYER, raster};
use crate::field::FieldError;
use crate::terrain::Terrain;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// One broken rule along the path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Violation {
    /// `slope`, `step`, `pitch`, `roll`, `keep-out`, `clearance`, `layer`,
    /// `off-terrain` or `no-data`.
    pub code: String,
    /// Arc length (horizontal) along the path where the stretch starts, m.
    pub s_m: f64,
    /// Where it starts: terrain x, m.
    pub x: f64,
    /// Where it starts: terrain y, m.
    pub y: f64,
    /// The worst value along the stretch: degrees for slope, pitch and roll,
    /// metres for step; for layer, the blocking layer's value (0 where it is NaN);
    /// 0 for keep-out, off-terrain and no-data; for clearance, the clearance the
    /// stretch lacks (`constraints.clearance_m`).
    pub value: f64,
    /// The limit it broke.
    pub limit: f64,
    /// Horizontal length of the stretch, m.
    pub length_m: f64,
}

/// What `POST /v1/validate` answers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct CheckReport {
    /// True when no rule is broken anywhere along the path.
    pub valid: bool,
    /// Every stretch that breaks a rule, in order along the path.
    pub violations: Vec<Violation>,
    /// Horizontal length of the path, m.
    pub length_m: f64,
    /// Points sampled along it.
    pub samples: usize,
}

/// Most samples a check takes (a path of a million quarter cells).
pub const MAX_SAMPLES: usize = 1 << 20;

/// The violations found so far, and the stretches still open at the last sample.
#[derive(Default)]
struct Stretches {
    out: Vec<Violation>,
    /// Codes broken at the previous sample, with their violation's index.
    open: Vec<(&'static str, usize)>,
    /// Codes broken at the current sample.
    now: Vec<&'static str>,
}

impl Stretches {
    /// The sample at arc length `s_m`, point `p`, breaks `code`: extends its open
    /// stretch (keeping the worst value) or starts one.
    fn hit(&mut self, code: &'static str, s_m: f64, p: [f64; 2], value: f64, limit: f64) {
        self.now.push(code);
        if let Some(&(_, k)) = self.open.iter().find(|o| o.0 == code) {
            let v = &mut self.out[k];
            v.value = v.value.max(value);
            v.length_m = s_m - v.s_m;
        } else {
            self.open.push((code, self.out.len()));
            self.out.push(Violation {
                code: code.to_string(),
                s_m,
                x: p[0],
                y: p[1],
                value,
                limit,
                length_m: 0.0,
            });
        }
    }

    /// The sample is done: a code it did not break ends its stretch.
    fn next_sample(&mut self) {
        let Self { open, now, .. } = self;
        open.retain(|o| now.contains(&o.0));
        now.clear();
    }
}

/// Checks `points` (terrain x/y) against the request's limits, zones and layers
/// (the built-in ones and `layers`, the terrain's uploaded ones).
pub fn check(
    terrain: &Terrain,
    req: &PlanRequest,
    layers: &zones::UserLayers,
    points: &[[f64; 2]],
) -> Result<CheckReport, Vec<FieldError>> {
    let grid = &terrain.grid;
    let s = grid.cell_size();
    let c = &req.constraints;
    let (overlay, keep_out) = zones::build_with_keep_out(terrain, req, layers)?;
    let step = s / 4.0;
    let total: f64 = points
        .windows(2)
        .map(|w| ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt())
        .sum();
    if total / step > MAX_SAMPLES as f64 {
        return Err(vec![FieldError::new(
            "path",
            format!("the path is {total:.0} m long: more than {MAX_SAMPLES} quarter-cell samples"),
        )]);
    }
    let tilt_limited = c.max_pitch_deg.is_some() || c.max_roll_deg.is_some();
    let mut st = Stretches::default();
    let mut prev_cell: Option<usize> = None;
    let mut s_m = 0.0;
    let mut samples = 0usize;
    for (k, w) in points.windows(2).enumerate() {
        let (a, b) = (w[0], w[1]);
        let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        let heading = (b[1] - a[1]).atan2(b[0] - a[0]);
        let n = ((len / step).ceil() as usize).max(1);
        // The first segment includes its start; the others start after it.
        let first = usize::from(k > 0);
        for i in first..=n {
            let t = i as f64 / n as f64;
            let p = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
            let here = s_m + t * len;
            samples += 1;
            let Some((r, col)) = grid.nearest_cell(p[0], p[1]) else {
                st.hit("off-terrain", here, p, 0.0, 0.0);
                st.next_sample();
                continue;
            };
            let j = grid.index(r, col);
            match cell_verdict(terrain, c.max_slope_deg, j) {
                CellVerdict::Missing | CellVerdict::NoNormal => {
                    st.hit("no-data", here, p, 0.0, 0.0)
                }
                CellVerdict::TooSteep { slope_deg } => {
                    st.hit("slope", here, p, slope_deg, c.max_slope_deg)
                }
                CellVerdict::Ok => {}
            }
            if let (Some(max), Some(pj)) = (c.max_step_m, prev_cell)
                && pj != j
            {
                let dz = (grid.heights()[j] - grid.heights()[pj]).abs();
                if dz > max {
                    st.hit("step", here, p, dz, max);
                }
            }
            prev_cell = Some(j);
            if tilt_limited {
                let (pitch, roll) = tilt_at(terrain, p[0], p[1], heading);
                if let Some(m) = c.max_pitch_deg
                    && pitch.abs() > m
                {
                    st.hit("pitch", here, p, pitch.abs(), m);
                }
                if let Some(m) = c.max_roll_deg
                    && roll.abs() > m
                {
                    st.hit("roll", here, p, roll.abs(), m);
                }
            }
            if let Some(ov) = &overlay {
                // The exact polygon test only where the cells say a keep-out is
                // near (the sample's cell or a neighbour is in one), so a long
                // path over a large zone costs O(samples), not O(samples x vertices).
                let near_keep_out =
                    (r.saturating_sub(1)..=(r + 1).min(grid.rows() - 1)).any(|rr| {
                        (col.saturating_sub(1)..=(col + 1).min(grid.cols() - 1))
                            .any(|cc| ov.closed[grid.index(rr, cc)] == zones::KEEP_OUT)
                    });
                if near_keep_out && keep_out.iter().any(|poly| raster::contains(poly, p)) {
                    st.hit("keep-out", here, p, 0.0, 0.0);
                }
                match ov.closed[j] {
                    CLEARANCE => {
                        let limit = c.clearance_m.unwrap_or(0.0);
                        st.hit("clearance", here, p, limit, limit)
                    }
                    LAYER => {
                        // The first weighted layer that blocks the cell: its value
                        // and limit, or 0 and 0 where it is NaN.
                        let (value, limit) = req
                            .cost
                            .layers
                            .iter()
                            .find_map(|l| {
                                let v = zones::layer_value(terrain, layers, &l.name, j);
                                match l.impassable_above {
                                    _ if v.is_nan() => Some((0.0, 0.0)),
                                    Some(a) if v > a => Some((v, a)),
                                    _ => None,
                                }
                            })
                            .unwrap_or((0.0, 0.0));
                        st.hit("layer", here, p, value, limit)
                    }
                    _ => {}
                }
            }
            st.next_sample();
        }
        s_m += len;
    }
    Ok(CheckReport {
        valid: st.out.is_empty(),
        violations: st.out,
        length_m: total,
        samples,
    })
}
