//! The charts under a result map: elevation and slope against arc length (with
//! the slope limit), and the rover simulation's traces against time.

use super::frame::{INK, err, rgb, style, text};
use super::layout::Rect;
use super::raster::Rgb;
use super::ticks;
use crate::rover::SimulationSample;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

/// Elevation line.
pub const ELEVATION: Rgb = [20, 20, 20];
/// Slope line.
pub const SLOPE: Rgb = [230, 120, 0];
/// The slope limit's dashed line; drawn nowhere else, so tests can find it.
pub const LIMIT: Rgb = [150, 0, 200];

/// `[lo, hi]` of the finite values, padded by 5 % (a unit span when flat or empty).
fn padded(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-6);
    if hi - lo < 1e-9 {
        (lo - 0.5, hi + 0.5)
    } else {
        (lo - pad, hi + pad)
    }
}

fn sub<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, r: Rect) -> DrawingArea<DB, Shift> {
    root.clone()
        .shrink((r.x as i32, r.y as i32), (r.w as u32, r.h as u32))
}

/// Says in the middle of `area` why a chart is empty.
fn empty<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, why: &str) -> Result<(), String> {
    let (w, h) = area.dim_in_pixel();
    let at = (w as i32 / 2, h as i32 / 2);
    text(
        area,
        why,
        at,
        &style(13.0, false),
        (HPos::Center, VPos::Center),
        false,
    )
}

/// Elevation (left axis, m) and slope (right axis, degrees) against arc length
/// along the path; `limit` as a dashed line when given. `samples` are (s, z,
/// slope) with NaN where a value is unknown.
pub fn profile<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    r: Rect,
    samples: &[(f64, f64, f64)],
    limit: Option<f64>,
) -> Result<(), String> {
    let area = sub(root, r);
    let s_max = samples
        .iter()
        .map(|s| s.0)
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    let caption = "Elevation and slope along the path";
    if samples.len() < 2 || s_max <= 0.0 {
        text(
            &area,
            caption,
            (r.w as i32 / 2, 2),
            &style(14.0, true),
            (HPos::Center, VPos::Top),
            false,
        )?;
        return empty(&area, "no profile: the path has no length");
    }
    let (z_lo, z_hi) = padded(samples.iter().map(|s| s.1));
    let slope_top = samples
        .iter()
        .map(|s| s.2)
        .filter(|v| v.is_finite())
        .fold(limit.unwrap_or(0.0), f64::max)
        .max(1.0)
        * 1.15;
    let mut chart = ChartBuilder::on(&area)
        .caption(caption, style(14.0, true))
        .margin(6)
        .x_label_area_size(40)
        .y_label_area_size(66)
        .right_y_label_area_size(56)
        .build_cartesian_2d(0.0..s_max, z_lo..z_hi)
        .map_err(err)?
        .set_secondary_coord(0.0..s_max, 0.0..slope_top);
    chart
        .configure_mesh()
        .light_line_style(RGBColor(236, 236, 236))
        .bold_line_style(RGBColor(220, 220, 220))
        .x_labels(10)
        .y_labels(6)
        .x_label_formatter(&|v| ticks::short(*v))
        .y_label_formatter(&|v| ticks::short(*v))
        .x_desc("Arc length along the path (m)")
        .y_desc("Elevation (m)")
        .label_style(style(12.0, false))
        .axis_desc_style(style(13.0, false))
        .axis_style(INK)
        .draw()
        .map_err(err)?;
    chart
        .configure_secondary_axes()
        .y_labels(6)
        .y_label_formatter(&|v| ticks::short(*v))
        .y_desc("Slope (°)")
        .label_style(style(12.0, false))
        .axis_desc_style(style(13.0, false))
        .axis_style(INK)
        .draw()
        .map_err(err)?;
    let elev = rgb(ELEVATION).stroke_width(2);
    chart
        .draw_series(LineSeries::new(
            samples
                .iter()
                .filter(|s| s.0.is_finite() && s.1.is_finite())
                .map(|s| (s.0, s.1)),
            elev,
        ))
        .map_err(err)?
        .label("elevation (m)")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], elev));
    let slope = rgb(SLOPE).stroke_width(2);
    chart
        .draw_secondary_series(LineSeries::new(
            samples
                .iter()
                .filter(|s| s.0.is_finite() && s.2.is_finite())
                .map(|s| (s.0, s.2)),
            slope,
        ))
        .map_err(err)?
        .label("slope (°)")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], slope));
    if let Some(l) = limit {
        let dash = rgb(LIMIT).stroke_width(2);
        chart
            .draw_secondary_series(DashedLineSeries::new(
                vec![(0.0, l), (s_max, l)],
                8,
                5,
                dash,
            ))
            .map_err(err)?
            .label(format!("slope limit {}°", ticks::short(l)))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], dash));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(160, 160, 160))
        .label_font(style(12.0, false))
        .draw()
        .map_err(err)
}

/// One trace: its title, unit caption and series (name, colour, value of a sample).
type Series = (&'static str, Rgb, fn(&SimulationSample) -> f64);

/// The simulation's speed, cross-track error, pitch and roll, and power against
/// time, two charts a row.
pub fn traces<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    r: Rect,
    samples: &[SimulationSample],
) -> Result<(), String> {
    let charts: [(&str, &str, Vec<Series>); 4] = [
        (
            "Speed",
            "Speed (m/s)",
            vec![("speed", [0, 90, 170], |s| s.speed_m_s)],
        ),
        (
            "Cross-track error",
            "Cross-track (m)",
            vec![("cross-track", [200, 60, 0], |s| s.cross_track_m)],
        ),
        (
            "Pitch and roll",
            "Angle (°)",
            vec![
                ("pitch", [0, 130, 90], |s| s.pitch_deg),
                ("roll", [150, 60, 160], |s| s.roll_deg),
            ],
        ),
        (
            "Power",
            "Power (W)",
            vec![("power", [180, 30, 30], |s| s.power_w)],
        ),
    ];
    let area = sub(root, r);
    let t_max = samples
        .iter()
        .map(|s| s.t)
        .filter(|t| t.is_finite())
        .fold(0.0, f64::max);
    for (cell, (title, unit, series)) in area.split_evenly((2, 2)).iter().zip(charts) {
        let caption = format!("Simulation: {}", title.to_lowercase());
        if samples.len() < 2 || t_max <= 0.0 {
            empty(cell, "the simulation kept no samples")?;
            continue;
        }
        let (lo, hi) = padded(
            series
                .iter()
                .flat_map(|(_, _, f)| samples.iter().map(f))
                .chain([0.0]),
        );
        let mut chart = ChartBuilder::on(cell)
            .caption(caption, style(14.0, true))
            .margin(6)
            .x_label_area_size(38)
            .y_label_area_size(62)
            .build_cartesian_2d(0.0..t_max, lo..hi)
            .map_err(err)?;
        chart
            .configure_mesh()
            .light_line_style(RGBColor(236, 236, 236))
            .bold_line_style(RGBColor(220, 220, 220))
            .x_labels(6)
            .y_labels(6)
            .x_label_formatter(&|v| ticks::short(*v))
            .y_label_formatter(&|v| ticks::short(*v))
            .x_desc("Time (s)")
            .y_desc(unit)
            .label_style(style(12.0, false))
            .axis_desc_style(style(13.0, false))
            .axis_style(INK)
            .draw()
            .map_err(err)?;
        for (name, colour, f) in &series {
            // One pixel wide: the traces are dense, and plotters' wide lines spike
            // on steep short segments.
            let st = rgb(*colour).stroke_width(1);
            chart
                .draw_series(LineSeries::new(
                    samples
                        .iter()
                        .map(|s| (s.t, f(s)))
                        .filter(|p| p.0.is_finite() && p.1.is_finite()),
                    st,
                ))
                .map_err(err)?
                .label(*name)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], st));
        }
        if series.len() > 1 {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(160, 160, 160))
                .label_font(style(12.0, false))
                .draw()
                .map_err(err)?;
        }
    }
    Ok(())
}
