//! What every map figure has around its panel: the title, axes in map
//! coordinates, the colour bar with its numbers, a north arrow, a scale bar and
//! the legend.

use super::frame::{INK, Image, err, rgb, style, text};
use super::layout::{LEGEND_ITEM_W, LEGEND_ROW_H, Layout, PAD, X_AXIS_H};
use super::raster::Rgb;
use super::ticks;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

/// Where a raster lies in the world, for axes and the scale bar.
#[derive(Debug, Clone)]
pub struct Placement {
    pub rows: usize,
    pub cols: usize,
    /// Cell side, m.
    pub cell: f64,
    /// Centre of cell (0, 0), the south-west one.
    pub origin: [f64; 2],
    /// The CRS's name, when the raster has one (axes then read easting/northing).
    pub crs: Option<String>,
}

impl Placement {
    /// West, east, south and north edges of the raster.
    fn edges(&self) -> (f64, f64, f64, f64) {
        let h = 0.5 * self.cell;
        let (w, s) = (self.origin[0] - h, self.origin[1] - h);
        (
            w,
            w + self.cols as f64 * self.cell,
            s,
            s + self.rows as f64 * self.cell,
        )
    }
}

/// The title, left-aligned on its line.
pub fn title<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    l: &Layout,
    s: &str,
) -> Result<(), String> {
    let at = (l.title.x as i32, (l.title.y + l.title.h / 2) as i32);
    text(
        root,
        s,
        at,
        &style(18.0, true),
        (HPos::Left, VPos::Center),
        false,
    )
}

/// Tick labels and captions of the map's x and y axes (metres, easting and
/// northing under a CRS), and the panel's frame.
pub fn axes<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    l: &Layout,
    p: &Placement,
) -> Result<(), String> {
    let (w, e, s, n) = p.edges();
    let area = root.clone().shrink(
        (PAD as i32, l.map_y as i32),
        (
            (l.map_x + l.map_w - PAD) as u32,
            (l.map_h + X_AXIS_H) as u32,
        ),
    );
    let mut chart = ChartBuilder::on(&area)
        .set_label_area_size(LabelAreaPosition::Left, (l.map_x - PAD) as u32)
        .set_label_area_size(LabelAreaPosition::Bottom, X_AXIS_H as u32)
        .build_cartesian_2d(w..e, s..n)
        .map_err(err)?;
    let step_x = ticks::nice_step(e - w, (l.map_w / 110).max(2));
    let step_y = ticks::nice_step(n - s, (l.map_h / 70).max(2));
    let fx = |v: &f64| ticks::label(*v, step_x);
    let fy = |v: &f64| ticks::label(*v, step_y);
    let (xd, yd) = match &p.crs {
        Some(c) => (format!("Easting (m), {c}"), "Northing (m)".to_string()),
        None => ("x (m, local)".into(), "y (m, local)".into()),
    };
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels((l.map_w / 110).max(2))
        .y_labels((l.map_h / 70).max(2))
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .x_desc(xd)
        .y_desc(yd)
        .label_style(style(12.0, false))
        .axis_desc_style(style(13.0, false))
        .axis_style(INK)
        .draw()
        .map_err(err)?;
    let (x0, y0) = (l.map_x as i32 - 1, l.map_y as i32 - 1);
    let (x1, y1) = ((l.map_x + l.map_w) as i32, (l.map_y + l.map_h) as i32);
    root.draw(&Rectangle::new([(x0, y0), (x1, y1)], INK))
        .map_err(err)
}

/// The colour bar's pixels: `colour(v)` from the bottom value to the top.
pub fn bar_image(l: &Layout, span: (f64, f64), colour: &dyn Fn(f64) -> Rgb) -> Image {
    let (w, h) = (l.bar.w, l.bar.h);
    let mut rgb = Vec::with_capacity(w * h * 3);
    for py in 0..h {
        let t = (h - 1 - py) as f64 / (h.max(2) - 1) as f64;
        let c = colour(span.0 + t * (span.1 - span.0));
        for _ in 0..w {
            rgb.extend_from_slice(&c);
        }
    }
    Image {
        x: l.bar.x,
        y: l.bar.y,
        w,
        h,
        rgb,
    }
}

/// The pixel row of value `v` on the bar.
fn bar_row(l: &Layout, span: (f64, f64), v: f64) -> i32 {
    let t = (v - span.0) / (span.1 - span.0);
    (l.bar.y as f64 + (l.bar.h - 1) as f64 * (1.0 - t)).round() as i32
}

/// The bar's frame, a numbered tick at each of `ticks` (within `span`), lines
/// across it at `marks`, and its caption (with the unit) reading upwards.
pub fn bar<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    l: &Layout,
    span: (f64, f64),
    ticks_at: &[f64],
    marks: &[f64],
    caption: &str,
) -> Result<(), String> {
    let b = l.bar;
    let (x0, x1) = (b.x as i32, b.right() as i32);
    root.draw(&Rectangle::new(
        [(x0 - 1, b.y as i32 - 1), (x1, b.bottom() as i32)],
        INK,
    ))
    .map_err(err)?;
    let step = if ticks_at.len() >= 2 {
        ticks_at[1] - ticks_at[0]
    } else {
        1.0
    };
    let st = style(12.0, false);
    let inside = |v: &&f64| v.is_finite() && **v >= span.0 - 1e-9 && **v <= span.1 + 1e-9;
    for &v in ticks_at.iter().filter(inside) {
        let y = bar_row(l, span, v);
        root.draw(&PathElement::new(vec![(x1, y), (x1 + 5, y)], INK))
            .map_err(err)?;
        let at = (x1 + 8, y);
        text(
            root,
            &ticks::label(v, step),
            at,
            &st,
            (HPos::Left, VPos::Center),
            false,
        )?;
    }
    for &v in marks.iter().filter(inside) {
        let y = bar_row(l, span, v);
        root.draw(&PathElement::new(
            vec![(x0, y), (x1, y)],
            INK.stroke_width(2),
        ))
        .map_err(err)?;
    }
    let c = l.captions()[2];
    let at = ((c.x + c.w / 2) as i32, (c.y + c.h / 2) as i32);
    text(
        root,
        caption,
        at,
        &style(13.0, false),
        (HPos::Center, VPos::Center),
        true,
    )
}

/// A north arrow (grid north: up the map) with its `N`.
pub fn north_arrow<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    l: &Layout,
) -> Result<(), String> {
    let a = l.arrow;
    let cx = (a.x + 14) as i32;
    let top = a.y as i32;
    text(
        root,
        "N",
        (cx, top),
        &style(14.0, true),
        (HPos::Center, VPos::Top),
        false,
    )?;
    let tip = (cx, top + 18);
    let (left, right, notch) = ((cx - 9, top + 48), (cx + 9, top + 48), (cx, top + 40));
    root.draw(&Polygon::new(vec![tip, left, notch], INK.filled()))
        .map_err(err)?;
    root.draw(&PathElement::new(vec![tip, right, notch, tip], INK))
        .map_err(err)
}

/// The longest round length (1, 2 or 5 times a power of ten metres) that fits
/// in `max_px` pixels at `m_per_px`.
pub fn scale_length(m_per_px: f64, max_px: f64) -> f64 {
    let target = m_per_px * max_px;
    if !(target.is_finite() && target > 0.0) {
        return 1.0;
    }
    let mag = 10f64.powf(target.log10().floor());
    [5.0, 2.0, 1.0]
        .into_iter()
        .map(|m| m * mag)
        .find(|&v| v <= target)
        .unwrap_or(mag)
}

/// A scale bar (two halves, black and white) with `0` and its length.
pub fn scale_bar<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    l: &Layout,
    p: &Placement,
) -> Result<(), String> {
    let r = l.scale;
    let m_per_px = p.cell * p.cols.max(1) as f64 / l.map_w.max(1) as f64;
    let len = scale_length(m_per_px, (r.w.saturating_sub(24)).min(110) as f64);
    let px = (len / m_per_px).round().max(2.0) as i32;
    let (x0, y0) = (r.x as i32 + 4, r.y as i32 + 20);
    let half = px / 2;
    root.draw(&Rectangle::new(
        [(x0, y0), (x0 + half, y0 + 6)],
        INK.filled(),
    ))
    .map_err(err)?;
    root.draw(&Rectangle::new(
        [(x0 + half, y0), (x0 + px, y0 + 6)],
        WHITE.filled(),
    ))
    .map_err(err)?;
    root.draw(&Rectangle::new([(x0, y0), (x0 + px, y0 + 6)], INK))
        .map_err(err)?;
    let st = style(11.0, false);
    text(
        root,
        "0",
        (x0, y0 - 3),
        &st,
        (HPos::Center, VPos::Bottom),
        false,
    )?;
    let label = if len >= 1000.0 {
        format!("{} km", ticks::label(len / 1000.0, len / 1000.0))
    } else {
        format!("{} m", ticks::label(len, len))
    };
    text(
        root,
        &label,
        (x0 + px, y0 - 3),
        &st,
        (HPos::Center, VPos::Bottom),
        false,
    )
}

/// One legend entry's symbol.
#[derive(Debug, Clone, Copy)]
pub enum Symbol {
    Disc(Rgb),
    Line(Rgb),
    Ring,
    Area(Rgb, f64),
}

/// Draws a symbol centred at `c` (legend entries and the overlay share these).
fn symbol<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    s: Symbol,
    (x, y): (i32, i32),
) -> Result<(), String> {
    let r = match s {
        Symbol::Disc(c) => {
            root.draw(&Circle::new((x, y), 7, WHITE.filled()))
                .map_err(err)?;
            root.draw(&Circle::new((x, y), 5, rgb(c).filled()))
        }
        Symbol::Line(c) => root.draw(&PathElement::new(
            vec![(x - 11, y), (x + 11, y)],
            rgb(c).stroke_width(3),
        )),
        Symbol::Ring => {
            root.draw(&Rectangle::new(
                [(x - 11, y - 8), (x + 11, y + 8)],
                RGBColor(120, 120, 120).filled(),
            ))
            .map_err(err)?;
            root.draw(&Circle::new((x, y), 4, WHITE.stroke_width(2)))
        }
        Symbol::Area(c, alpha) => {
            let pts = [(x - 11, y - 7), (x + 11, y + 7)];
            root.draw(&Rectangle::new(pts, rgb(c).mix(alpha).filled()))
                .map_err(err)?;
            root.draw(&Rectangle::new(pts, rgb(c).stroke_width(2)))
        }
    };
    r.map_err(err)
}

/// The legend: entries left to right, wrapping onto the next row.
pub fn legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    l: &Layout,
    entries: &[(Symbol, String)],
) -> Result<(), String> {
    let Some(r) = l.legend else { return Ok(()) };
    let per_row = (r.w / LEGEND_ITEM_W).max(1);
    let st = style(13.0, false);
    for (k, (sym, label)) in entries.iter().enumerate() {
        let x = (r.x + (k % per_row) * LEGEND_ITEM_W) as i32 + 12;
        let y = (r.y + 3 + (k / per_row) * LEGEND_ROW_H + LEGEND_ROW_H / 2) as i32;
        symbol(root, *sym, (x, y))?;
        text(
            root,
            label,
            (x + 18, y),
            &st,
            (HPos::Left, VPos::Center),
            false,
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scale_bar_is_round_and_fits() {
        assert_eq!(scale_length(1.0, 110.0), 100.0);
        assert_eq!(scale_length(0.39, 110.0), 20.0);
        assert_eq!(scale_length(75.0, 110.0), 5000.0);
        assert_eq!(scale_length(f64::NAN, 110.0), 1.0);
    }
}
