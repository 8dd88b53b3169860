//! Pictures and files for people and ground stations: PNG maps (hillshade, slope
//! colouring, colour bar, path overlay, elevation/slope profile) and GeoJSON.
//! Pure: knows terrain and plan products, nothing of jobs or HTTP.

pub mod cost_map;
pub mod geo;
pub mod geojson;
pub mod isochrone;
mod raster;

use crate::plan::PlanOutput;
use crate::plan::trajectory::Waypoint;
use crate::terrain::Terrain;
use raster::{Canvas, Rgb};

/// Path colour (the thesis's red); tests look for exactly this value.
pub const PATH: Rgb = [255, 0, 0];
/// Start marker colour.
pub const START: Rgb = [0, 200, 0];
/// Goal marker colour.
pub const GOAL: Rgb = [0, 0, 255];
/// Cells with no height (or no normal).
pub const MISSING: Rgb = [40, 40, 40];
/// Longest side of the map panel, pixels: big grids are sampled, small ones enlarged.
pub const MAX_SIDE: usize = 1024;
/// Shortest the long side of the map panel may be, pixels.
pub const MIN_SIDE: usize = 256;

const MARGIN: usize = 8;
const BAR_W: usize = 20;
const PROFILE_H: usize = 160;
/// Slope the colour bar spans when no limit is given, degrees.
const DEFAULT_BAR_DEG: f64 = 45.0;

/// How to draw a map.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MapOptions {
    /// When set, cells are drawn in two classes (traversable or not at this limit)
    /// instead of a continuous slope ramp, and the profile shows the limit.
    pub max_slope_deg: Option<f64>,
}

/// What to draw over the terrain: a plan's path, waypoints and endpoints.
#[derive(Debug, Clone, Copy)]
pub struct Overlay<'a> {
    /// Path vertices `[x, y, z]`, metres.
    pub points: &'a [[f64; 3]],
    pub waypoints: &'a [Waypoint],
    pub start: [f64; 2],
    pub goal: [f64; 2],
}

impl<'a> Overlay<'a> {
    pub fn of(plan: &'a PlanOutput) -> Self {
        Self {
            points: &plan.path.points,
            waypoints: &plan.waypoints,
            start: [plan.start.x, plan.start.y],
            goal: [plan.goal.x, plan.goal.y],
        }
    }
}

/// Where things land in the picture.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    /// Whole image, pixels.
    pub width: usize,
    pub height: usize,
    /// Map panel: top-left corner and size.
    pub map_x: usize,
    pub map_y: usize,
    pub map_w: usize,
    pub map_h: usize,
}

impl Layout {
    /// The layout for a `rows x cols` grid, with or without the profile panel.
    pub fn new(rows: usize, cols: usize, profile: bool) -> Self {
        let (rows, cols) = (rows.max(1), cols.max(1));
        let long = rows.max(cols);
        let side = long.clamp(MIN_SIDE, MAX_SIDE) as f64;
        let scale = side / long as f64;
        let map_w = ((cols as f64 * scale).round() as usize).max(1);
        let map_h = ((rows as f64 * scale).round() as usize).max(1);
        let width = MARGIN + map_w + MARGIN + BAR_W + MARGIN;
        let mut height = MARGIN + map_h + MARGIN;
        if profile {
            height += PROFILE_H + MARGIN;
        }
        Self {
            width,
            height,
            map_x: MARGIN,
            map_y: MARGIN,
            map_w,
            map_h,
        }
    }

    /// The image pixel (column, row from the top) of a world point; row 0 of the
    /// grid (south) is at the bottom. May lie outside the map for off-grid points.
    pub fn pixel_of(&self, terrain: &Terrain, x: f64, y: f64) -> (f64, f64) {
        let g = &terrain.grid;
        let (fr, fc) = g.fractional_cell(x, y);
        let px = self.map_x as f64 + (fc + 0.5) * self.map_w as f64 / g.cols().max(1) as f64;
        let py = self.map_y as f64 + self.map_h as f64
            - (fr + 0.5) * self.map_h as f64 / g.rows().max(1) as f64;
        (px, py)
    }
}

/// An ESRI world file (`.pgw`) for the map PNG: pixel size in x, two rotation terms
/// (0), minus the pixel size in y, then the centre of the image's top-left pixel, in
/// the terrain's coordinates. The map panel sits at the same place with or without
/// the profile, so one world file serves the terrain render and a job's PNG.
pub fn world_file(terrain: &Terrain) -> String {
    let g = &terrain.grid;
    let layout = Layout::new(g.rows(), g.cols(), false);
    let s = g.cell_size();
    let a = s * g.cols() as f64 / layout.map_w as f64;
    let e = s * g.rows() as f64 / layout.map_h as f64;
    let left = g.origin()[0] - 0.5 * s;
    let top = g.origin()[1] + (g.rows() as f64 - 0.5) * s;
    let c = left + (0.5 - layout.map_x as f64) * a;
    let f = top + (layout.map_y as f64 - 0.5) * e;
    format!("{a:?}\n0.0\n0.0\n{:?}\n{c:?}\n{f:?}\n", -e)
}

/// Renders a terrain map, with the path and its profile when `overlay` is given,
/// as PNG bytes. Deterministic: the same inputs give the same bytes.
pub fn map_png(terrain: &Terrain, overlay: Option<&Overlay>, opts: &MapOptions) -> Vec<u8> {
    let layout = Layout::new(terrain.grid.rows(), terrain.grid.cols(), overlay.is_some());
    let mut canvas = Canvas::new(layout.width, layout.height, [255, 255, 255]);
    let limit = opts
        .max_slope_deg
        .filter(|d| d.is_finite())
        .map(|d| d.clamp(0.0, 90.0));
    draw_terrain(&mut canvas, terrain, &layout, limit);
    draw_colour_bar(&mut canvas, &layout, limit);
    if let Some(o) = overlay {
        draw_overlay(&mut canvas, terrain, &layout, o);
        let top = layout.map_y + layout.map_h + MARGIN;
        draw_profile(
            &mut canvas,
            o,
            limit,
            MARGIN,
            top,
            layout.width - 2 * MARGIN,
        );
    }
    canvas.to_png()
}

/// Slope ramp for the continuous map: pale sand (flat) through ochre to dark
/// plum (steep). Chosen to avoid the path/start/goal colours.
fn ramp(t: f64) -> Rgb {
    const STOPS: [Rgb; 4] = [[245, 238, 210], [222, 180, 90], [170, 90, 40], [90, 30, 80]];
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) } * (STOPS.len() - 1) as f64;
    let i = (t.floor() as usize).min(STOPS.len() - 2);
    let f = t - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    std::array::from_fn(|k| (a[k] as f64 + (b[k] as f64 - a[k] as f64) * f).round() as u8)
}

/// Two classes at a slope limit: traversable (pale) or not (grey-violet).
fn class_colour(slope: f64, limit: f64) -> Rgb {
    if slope <= limit {
        [235, 232, 215]
    } else {
        [130, 100, 150]
    }
}

/// The colour a slope gets, as the map and colour bar share it.
fn slope_colour(slope: f64, limit: Option<f64>) -> Rgb {
    match limit {
        Some(l) => class_colour(slope, l),
        None => ramp(slope / DEFAULT_BAR_DEG),
    }
}

/// How squarely a surface normal faces the sun: from the north-west, 45 degrees
/// up (the cartographic convention), as every map here lights the terrain.
fn sun(n: [f64; 3]) -> f64 {
    let light = [-0.5, 0.5, std::f64::consts::FRAC_1_SQRT_2];
    n[0] * light[0] + n[1] * light[1] + n[2] * light[2]
}

fn draw_terrain(canvas: &mut Canvas, terrain: &Terrain, layout: &Layout, limit: Option<f64>) {
    let g = &terrain.grid;
    let (rows, cols) = (g.rows(), g.cols());
    if rows == 0 || cols == 0 {
        return;
    }
    let col_of: Vec<usize> = (0..layout.map_w)
        .map(|px| (((px as f64 + 0.5) * cols as f64 / layout.map_w as f64) as usize).min(cols - 1))
        .collect();
    for py in 0..layout.map_h {
        let from_bottom =
            ((layout.map_h - 1 - py) as f64 + 0.5) * rows as f64 / layout.map_h as f64;
        let r = (from_bottom as usize).min(rows - 1);
        for (px, &c) in col_of.iter().enumerate() {
            let i = g.index(r, c);
            let n = terrain.layers.normal(i);
            let slope = crate::terrain::layers::slope_deg_of(n[2]);
            let colour = if slope.is_nan() || n[2].is_nan() {
                MISSING
            } else {
                let k = 0.45 + 0.55 * sun(n).max(0.0);
                slope_colour(slope, limit).map(|v| (v as f64 * k).round().min(255.0) as u8)
            };
            canvas.set(layout.map_x + px, layout.map_y + py, colour);
        }
    }
}

fn draw_colour_bar(canvas: &mut Canvas, layout: &Layout, limit: Option<f64>) {
    let x0 = layout.map_x + layout.map_w + MARGIN;
    let (y0, h) = (layout.map_y, layout.map_h);
    // Bottom = 0 degrees; top = the bar's span (90 degrees in class mode, so the
    // class boundary sits at the limit).
    let span = if limit.is_some() {
        90.0
    } else {
        DEFAULT_BAR_DEG
    };
    for py in 0..h {
        let deg = (h - 1 - py) as f64 / (h.max(2) - 1) as f64 * span;
        let c = slope_colour(deg, limit);
        for px in 0..BAR_W {
            canvas.set(x0 + px, y0 + py, c);
        }
    }
    // A tick every 10 degrees on the left edge.
    let mut deg = 0.0;
    while deg <= span {
        let py = y0 + h - 1 - ((deg / span) * (h - 1) as f64).round() as usize;
        for px in 0..BAR_W / 3 {
            canvas.set(x0 + px, py, [0, 0, 0]);
        }
        deg += 10.0;
    }
    canvas.rect_outline(x0, y0, BAR_W, h, [0, 0, 0]);
}

fn draw_overlay(canvas: &mut Canvas, terrain: &Terrain, layout: &Layout, o: &Overlay) {
    let px = |x: f64, y: f64| layout.pixel_of(terrain, x, y);
    // Waypoints first, as rings, so the path drawn after them stays red everywhere.
    for w in o.waypoints {
        let (cx, cy) = px(w.x, w.y);
        canvas.ring(cx, cy, 3.0, 4.5, [255, 255, 255]);
    }
    let pts: Vec<(f64, f64)> = o.points.iter().map(|p| px(p[0], p[1])).collect();
    if pts.len() == 1 {
        canvas.disc(pts[0].0, pts[0].1, 1.5, PATH);
    }
    for w in pts.windows(2) {
        canvas.line(w[0], w[1], 1.5, PATH);
    }
    let (sx, sy) = px(o.start[0], o.start[1]);
    canvas.disc(sx, sy, 5.0, START);
    let (gx, gy) = px(o.goal[0], o.goal[1]);
    canvas.disc(gx, gy, 5.0, GOAL);
}

/// Elevation (dark line) and slope (orange line, 0 to max at the panel's top)
/// against distance along the path; the limit as a dashed line when given.
fn draw_profile(
    canvas: &mut Canvas,
    o: &Overlay,
    limit: Option<f64>,
    x0: usize,
    y0: usize,
    w: usize,
) {
    let h = PROFILE_H;
    canvas.fill_rect(x0, y0, w, h, [250, 250, 250]);
    canvas.rect_outline(x0, y0, w, h, [0, 0, 0]);
    // (s, z, slope) samples: the waypoint table when present, else the vertices.
    let samples: Vec<(f64, f64, f64)> = if o.waypoints.len() >= 2 {
        o.waypoints
            .iter()
            .map(|w| (w.s_m, w.z, w.slope_deg))
            .collect()
    } else {
        let mut s = 0.0;
        let mut out = Vec::with_capacity(o.points.len());
        for (i, p) in o.points.iter().enumerate() {
            if i > 0 {
                let q = o.points[i - 1];
                s += ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt();
            }
            out.push((s, p[2], f64::NAN));
        }
        out
    };
    let finite = |v: f64| v.is_finite();
    let s_max = samples
        .iter()
        .map(|s| s.0)
        .filter(|v| finite(*v))
        .fold(0.0, f64::max);
    let (z_lo, z_hi) = samples
        .iter()
        .map(|s| s.1)
        .filter(|v| finite(*v))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    let slope_top = samples
        .iter()
        .map(|s| s.2)
        .filter(|v| finite(*v))
        .fold(limit.unwrap_or(0.0), f64::max)
        .max(1.0)
        * 1.1;
    if samples.len() < 2 || s_max <= 0.0 || !z_lo.is_finite() {
        return;
    }
    let z_span = (z_hi - z_lo).max(1e-9);
    let pad = 6.0;
    let (left, top) = (x0 as f64 + pad, y0 as f64 + pad);
    let (pw, ph) = (w as f64 - 2.0 * pad, h as f64 - 2.0 * pad);
    let sx = |s: f64| left + s / s_max * pw;
    let zy = |z: f64| top + ph - (z - z_lo) / z_span * ph;
    let ay = |a: f64| top + ph - a / slope_top * ph;
    if let Some(l) = limit {
        let y = ay(l);
        let mut x = left;
        while x < left + pw {
            canvas.line((x, y), ((x + 6.0).min(left + pw), y), 0.5, [130, 100, 150]);
            x += 12.0;
        }
    }
    for win in samples.windows(2) {
        let (a, b) = (win[0], win[1]);
        if [a.0, a.2, b.0, b.2].iter().all(|v| v.is_finite()) {
            canvas.line((sx(a.0), ay(a.2)), (sx(b.0), ay(b.2)), 0.8, [230, 120, 0]);
        }
        if [a.0, a.1, b.0, b.1].iter().all(|v| v.is_finite()) {
            canvas.line((sx(a.0), zy(a.1)), (sx(b.0), zy(b.1)), 1.0, [30, 30, 30]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::Grid;

    fn decode(bytes: &[u8]) -> (usize, usize, Vec<u8>) {
        let dec = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = dec.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!(info.color_type, png::ColorType::Rgb);
        (info.width as usize, info.height as usize, buf)
    }

    #[test]
    fn layout_enlarges_small_grids_and_caps_big_ones() {
        let small = Layout::new(10, 20, false);
        assert_eq!((small.map_w, small.map_h), (256, 128));
        let big = Layout::new(4000, 2000, true);
        assert_eq!((big.map_w, big.map_h), (512, 1024));
        assert_eq!(big.height, MARGIN + 1024 + MARGIN + PROFILE_H + MARGIN);
    }

    #[test]
    fn ramp_is_monotone_in_darkness_and_handles_nan() {
        let lum = |c: Rgb| c.iter().map(|&v| v as u32).sum::<u32>();
        assert!(lum(ramp(0.0)) > lum(ramp(0.5)) && lum(ramp(0.5)) > lum(ramp(1.0)));
        assert_eq!(ramp(f64::NAN), ramp(0.0));
        assert_eq!(ramp(7.0), ramp(1.0));
    }

    #[test]
    fn missing_cells_are_dark_and_the_map_has_its_size() {
        let mut g = Grid::from_fn(16, 16, 1.0, [0.0, 0.0], |x, y| 0.1 * x + 0.05 * y).unwrap();
        g.set_missing(0);
        let t = Terrain::new(g);
        let png = map_png(&t, None, &MapOptions::default());
        let (w, h, buf) = decode(&png);
        let l = Layout::new(16, 16, false);
        assert_eq!((w, h), (l.width, l.height));
        // Cell (0,0) is the bottom-left of the map panel.
        let (x, y) = (l.map_x + 2, l.map_y + l.map_h - 3);
        let i = (y * w + x) * 3;
        assert_eq!(&buf[i..i + 3], &MISSING);
    }

    #[test]
    fn degenerate_inputs_do_not_panic() {
        let t = Terrain::new(Grid::from_fn(1, 1, 1.0, [0.0, 0.0], |_, _| 0.0).unwrap());
        let far = [[1e300, -1e300, f64::NAN], [f64::NAN, 0.0, 0.0]];
        let o = Overlay {
            points: &far,
            waypoints: &[],
            start: [f64::INFINITY, 0.0],
            goal: [f64::NAN, f64::NAN],
        };
        let opts = MapOptions {
            max_slope_deg: Some(f64::NAN),
        };
        let png = map_png(&t, Some(&o), &opts);
        assert!(decode(&png).0 > 0);
    }

    #[test]
    fn the_world_file_places_pixels_where_the_drawing_puts_them() {
        let g = Grid::from_fn(30, 50, 2.0, [1000.0, 500.0], |_, _| 0.0).unwrap();
        let t = Terrain::new(g);
        let w: Vec<f64> = world_file(&t).lines().map(|l| l.parse().unwrap()).collect();
        let layout = Layout::new(30, 50, false);
        for (x, y) in [(1000.0, 500.0), (1098.0, 558.0), (1040.0, 520.0)] {
            // pixel_of gives continuous image coordinates: pixel (i, j) spans [i, i+1).
            let (px, py) = layout.pixel_of(&t, x, y);
            let (wx, wy) = (w[4] + (px - 0.5) * w[0], w[5] + (py - 0.5) * w[3]);
            assert!(
                (wx - x).abs() < 1e-9 && (wy - y).abs() < 1e-9,
                "({x}, {y}) -> ({wx}, {wy})"
            );
        }
    }
}

#[cfg(test)]
mod timing {
    use super::*;
    use crate::terrain::Grid;

    /// Prints the time of a 1024 x 1024 map with a path; fails only when it is
    /// grossly slow (shared CI machines, debug builds), not at the release target.
    #[test]
    fn a_1024_square_map_renders_quickly() {
        let n = 1024;
        let g = Grid::from_fn(n, n, 1.0, [0.0, 0.0], |x, y| {
            (x * 0.02).sin() * 8.0 + (y * 0.013).cos() * 5.0
        })
        .unwrap();
        let t = Terrain::new(g);
        let points: Vec<[f64; 3]> = (0..n).map(|i| [i as f64, i as f64, 0.0]).collect();
        let o = Overlay {
            points: &points,
            waypoints: &[],
            start: [0.0, 0.0],
            goal: [(n - 1) as f64, (n - 1) as f64],
        };
        let t0 = std::time::Instant::now();
        let png = map_png(&t, Some(&o), &MapOptions::default());
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        eprintln!("1024x1024 map with path: {ms:.1} ms, {} bytes", png.len());
        assert_eq!(png, map_png(&t, Some(&o), &MapOptions::default()));
        assert!(ms < 5000.0, "{ms} ms");
    }
}
