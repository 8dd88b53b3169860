//! A benchmark's figure: box plots of path cost and of planning time, one box per
//! planner over its successful runs, side by side (as OMPL's Planner Arena and
//! MATLAB's `plannerBenchmark` show them). Boxes span the quartiles of
//! [`crate::stats::Spread`] (the numbers of the JSON summary), the line is the
//! median, whiskers reach the smallest and largest run, and each run is a dot.

use super::frame::{self, INK, Image, Scene, err, rgb, style, text};
use super::raster::Rgb;
use super::ticks;
use crate::stats::Spread;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

/// Fill of the cost boxes.
pub const COST_FILL: Rgb = [158, 202, 225];
/// Fill of the planning-time boxes.
pub const TIME_FILL: Rgb = [253, 174, 107];
/// Figure height, pixels.
pub const HEIGHT: usize = 560;
/// Narrowest and widest figure, pixels.
pub const MIN_WIDTH: usize = 720;
pub const MAX_WIDTH: usize = 2048;

/// One planner's runs.
#[derive(Debug, Clone)]
pub struct BoxGroup {
    pub label: String,
    /// Runs, successful or not.
    pub runs: usize,
    /// The successful runs' costs and planning times, and their spreads.
    pub cost: Vec<f64>,
    pub plan_ms: Vec<f64>,
    pub cost_spread: Option<Spread>,
    pub plan_spread: Option<Spread>,
}

/// The figure's content.
#[derive(Debug, Clone)]
pub struct BoxPlot {
    pub title: String,
    /// The cost axis's caption, with its unit (`Path cost (m)`).
    pub cost_axis: String,
    pub groups: Vec<BoxGroup>,
}

/// The figure's width for `n` planners: room for about 90 px a box per panel.
pub fn width(n: usize) -> usize {
    (2 * (150 + 90 * n)).clamp(MIN_WIDTH, MAX_WIDTH)
}

impl Scene for BoxPlot {
    fn size(&self) -> (usize, usize) {
        (width(self.groups.len()), HEIGHT)
    }

    fn images(&self) -> &[Image] {
        &[]
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let (w, h) = self.size();
        text(
            root,
            &self.title,
            (12, 20),
            &style(18.0, true),
            (HPos::Left, VPos::Center),
            false,
        )?;
        text(
            root,
            "Boxes: first to third quartile (linear interpolation); line: median; whiskers: smallest to largest; dots: successful runs",
            (12, h as i32 - 14),
            &style(12.0, false),
            (HPos::Left, VPos::Center),
            false,
        )?;
        let half = w / 2;
        let top = 40;
        let panel_h = h - top - 30;
        let left = root
            .clone()
            .shrink((0, top as i32), (half as u32, panel_h as u32));
        let right = root
            .clone()
            .shrink((half as i32, top as i32), (half as u32, panel_h as u32));
        let cost: Vec<Series> = self
            .groups
            .iter()
            .map(|g| (g.cost.as_slice(), g.cost_spread))
            .collect();
        let time: Vec<Series> = self
            .groups
            .iter()
            .map(|g| (g.plan_ms.as_slice(), g.plan_spread))
            .collect();
        self.panel(root, &left, "Path cost", &self.cost_axis, &cost, COST_FILL)?;
        self.panel(
            root,
            &right,
            "Planning time",
            "Planning time (ms)",
            &time,
            TIME_FILL,
        )
    }
}

/// One box's values and spread.
type Series<'a> = (&'a [f64], Option<Spread>);

impl BoxPlot {
    /// One chart: a box per planner, the planners' labels and success counts
    /// under the x axis.
    fn panel<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        area: &DrawingArea<DB, Shift>,
        caption: &str,
        y_desc: &str,
        series: &[Series],
        fill: Rgb,
    ) -> Result<(), String> {
        let n = self.groups.len().max(1);
        let (lo, hi) = span(series);
        let mut chart = ChartBuilder::on(area)
            .caption(caption, style(14.0, true))
            .margin(8)
            .x_label_area_size(58)
            .y_label_area_size(70)
            .build_cartesian_2d(-0.5..(n as f64 - 0.5), lo..hi)
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .light_line_style(RGBColor(236, 236, 236))
            .bold_line_style(RGBColor(220, 220, 220))
            .x_labels(0)
            .y_labels(8)
            .y_label_formatter(&|v| ticks::short(*v))
            .x_desc("Planner")
            .y_desc(y_desc)
            .label_style(style(12.0, false))
            .axis_desc_style(style(13.0, false))
            .axis_style(INK)
            .draw()
            .map_err(err)?;
        let ink = INK.stroke_width(1);
        let fill = rgb(fill);
        for (i, ((values, spread), g)) in series.iter().zip(&self.groups).enumerate() {
            let x = i as f64;
            let (px, py) = chart.backend_coord(&(x, lo));
            let slot = area.dim_in_pixel().0 as f64 / n as f64;
            let chars = ((slot / 7.5) as usize).max(4);
            let label: String = if g.label.chars().count() > chars {
                let mut s: String = g.label.chars().take(chars - 1).collect();
                s.push('…');
                s
            } else {
                g.label.clone()
            };
            text(
                root,
                &label,
                (px, py + 6),
                &style(12.0, false),
                (HPos::Center, VPos::Top),
                false,
            )?;
            text(
                root,
                &format!("{}/{} ok", values.len(), g.runs),
                (px, py + 21),
                &style(11.0, false),
                (HPos::Center, VPos::Top),
                false,
            )?;
            let Some(s) = spread else {
                let (_, mid) = chart.backend_coord(&(x, (lo + hi) / 2.0));
                text(
                    root,
                    "no successful run",
                    (px, mid),
                    &style(12.0, false),
                    (HPos::Center, VPos::Center),
                    false,
                )?;
                continue;
            };
            let (b, c) = (0.3, 0.15);
            let line = |pts: Vec<(f64, f64)>, st: ShapeStyle| PathElement::new(pts, st);
            chart
                .draw_series([
                    line(vec![(x, s.min), (x, s.q1)], ink),
                    line(vec![(x, s.q3), (x, s.max)], ink),
                    line(vec![(x - c, s.min), (x + c, s.min)], ink),
                    line(vec![(x - c, s.max), (x + c, s.max)], ink),
                ])
                .map_err(err)?;
            chart
                .draw_series([
                    Rectangle::new([(x - b, s.q1), (x + b, s.q3)], fill.filled()),
                    Rectangle::new([(x - b, s.q1), (x + b, s.q3)], ink),
                ])
                .map_err(err)?;
            chart
                .draw_series([line(
                    vec![(x - b, s.median), (x + b, s.median)],
                    INK.stroke_width(3),
                )])
                .map_err(err)?;
            chart
                .draw_series(
                    values
                        .iter()
                        .map(|&v| Circle::new((x + 0.18, v), 2, INK.stroke_width(1))),
                )
                .map_err(err)?;
        }
        Ok(())
    }
}

/// The y range over every value and spread, padded by 5 % (a unit span when flat
/// or empty).
fn span(series: &[Series]) -> (f64, f64) {
    let (lo, hi) = series
        .iter()
        .flat_map(|(v, s)| {
            v.iter()
                .copied()
                .chain(s.iter().flat_map(|s| [s.min, s.max]))
        })
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-9 {
        return (lo - 0.5, hi + 0.5);
    }
    let pad = (hi - lo) * 0.05;
    (lo - pad, hi + pad)
}

/// The figure as PNG bytes.
pub fn boxplot_png(p: &BoxPlot) -> Vec<u8> {
    frame::png(p)
}

/// The figure as an SVG document.
pub fn boxplot_svg(p: &BoxPlot) -> String {
    frame::svg(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_figure_has_its_size_and_draws_each_box_fill() {
        let g = |label: &str, v: Vec<f64>| BoxGroup {
            label: label.into(),
            runs: 4,
            cost_spread: Spread::of(v.iter().copied()),
            plan_spread: Spread::of(v.iter().map(|x| x / 10.0)),
            plan_ms: v.iter().map(|x| x / 10.0).collect(),
            cost: v,
        };
        let p = BoxPlot {
            title: "t".into(),
            cost_axis: "Path cost (m)".into(),
            groups: vec![g("a", vec![1.0, 2.0, 3.0]), g("b", vec![])],
        };
        let bytes = boxplot_png(&p);
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!(
            (info.width as usize, info.height as usize),
            (width(2), HEIGHT)
        );
        let px: Vec<&[u8]> = buf[..info.buffer_size()].chunks(3).collect();
        assert!(px.contains(&&COST_FILL[..]), "no cost box drawn");
        assert!(px.contains(&&TIME_FILL[..]), "no time box drawn");
        assert!(boxplot_svg(&p).contains("no successful run"));
    }
}
