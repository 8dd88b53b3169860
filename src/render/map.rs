//! The terrain and result figures: the map panel (elevation tint, slope ramp or
//! slope classes, hillshaded) with axes, colour bar, north arrow, scale bar and
//! title; with a plan, its path, endpoints, waypoints and zones, a legend, the
//! profile, and the simulation traces when it was simulated. PNG or SVG.

use super::frame::{self, Image, Scene, err, rgb};
use super::furniture::{self, Placement, Symbol};
use super::layout::Layout;
use super::panels;
use super::raster::Rgb;
use super::shade::{GOAL, PATH, START, Shading, terrain_pixels};
use crate::plan::PlanOutput;
use crate::plan::trajectory::Waypoint;
use crate::plan::zones::geometry::Polygon as Shape;
use crate::rover::SimulationResult;
use crate::terrain::Terrain;
use plotters::coord::Shift;
use plotters::prelude::*;

/// Keep-out areas: outline and (translucent) fill.
pub const KEEP_OUT: Rgb = [200, 0, 120];
/// Penalty zones: outline and (translucent) fill.
pub const ZONE: Rgb = [230, 140, 0];

/// What the map's colours show without a slope limit.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Colour {
    /// Height (colour bar in metres), hillshaded.
    #[default]
    Elevation,
    /// Slope on a 0 to 45 degree ramp (colour bar in degrees), hillshaded.
    Slope,
}

/// How to draw a map.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MapOptions {
    /// When set, cells are drawn in two classes (traversable or not at this limit)
    /// whatever `colour` says, and the profile shows the limit.
    pub max_slope_deg: Option<f64>,
    /// Elevation (default) or slope colouring.
    pub colour: Colour,
}

/// What to draw over the terrain: a plan's path, waypoints and endpoints, the
/// job's zones, and what the panels beneath need.
#[derive(Debug, Clone, Copy)]
pub struct Overlay<'a> {
    /// Path vertices `[x, y, z]`, metres.
    pub points: &'a [[f64; 3]],
    pub waypoints: &'a [Waypoint],
    pub start: [f64; 2],
    pub goal: [f64; 2],
    /// Keep-out polygons, in the terrain's frame.
    pub keep_out: &'a [Shape],
    /// Penalty-zone polygons, in the terrain's frame.
    pub zones: &'a [Shape],
    /// The job's slope limit, degrees: drawn on the profile (else the map's
    /// `max_slope_deg`, if any).
    pub slope_limit: Option<f64>,
    /// The rover run, when the job was simulated: its traces are drawn.
    pub simulation: Option<&'a SimulationResult>,
}

impl<'a> Overlay<'a> {
    /// A plan's path, waypoints and endpoints; no zones, limit or simulation.
    pub fn of(plan: &'a PlanOutput) -> Self {
        Self {
            points: &plan.path.points,
            waypoints: &plan.waypoints,
            start: [plan.start.x, plan.start.y],
            goal: [plan.goal.x, plan.goal.y],
            keep_out: &[],
            zones: &[],
            slope_limit: None,
            simulation: None,
        }
    }
}

/// The layout a map of `terrain` gets with `overlay`.
pub fn layout_of(terrain: &Terrain, overlay: Option<&Overlay>) -> Layout {
    let g = &terrain.grid;
    Layout::figure(
        g.rows(),
        g.cols(),
        overlay.is_some(),
        overlay.is_some_and(|o| o.simulation.is_some()),
    )
}

/// Renders a terrain map, with the path, legend and profile (and simulation
/// traces) when `overlay` is given, as PNG bytes. Deterministic.
pub fn map_png(terrain: &Terrain, overlay: Option<&Overlay>, opts: &MapOptions) -> Vec<u8> {
    frame::png(&MapScene::new(terrain, overlay, opts))
}

/// The same figure as [`map_png`] as an SVG document.
pub fn map_svg(terrain: &Terrain, overlay: Option<&Overlay>, opts: &MapOptions) -> String {
    frame::svg(&MapScene::new(terrain, overlay, opts))
}

/// A terrain's placement for axes and scale bar.
pub fn placement(terrain: &Terrain) -> Placement {
    let g = &terrain.grid;
    Placement {
        rows: g.rows(),
        cols: g.cols(),
        cell: g.cell_size(),
        origin: g.origin(),
        crs: g.crs().map(|c| c.name.clone()),
    }
}

struct MapScene<'a> {
    terrain: &'a Terrain,
    overlay: Option<&'a Overlay<'a>>,
    layout: Layout,
    shading: Shading,
    images: Vec<Image>,
    limit: Option<f64>,
}

impl<'a> MapScene<'a> {
    fn new(terrain: &'a Terrain, overlay: Option<&'a Overlay<'a>>, opts: &MapOptions) -> Self {
        let layout = layout_of(terrain, overlay);
        let classes = opts
            .max_slope_deg
            .filter(|d| d.is_finite())
            .map(|d| d.clamp(0.0, 90.0));
        let shading = match (classes, opts.colour) {
            (Some(limit), _) => Shading::Classes { limit },
            (None, Colour::Slope) => Shading::Slope,
            (None, Colour::Elevation) => Shading::elevation(terrain),
        };
        let map = Image {
            x: layout.map_x,
            y: layout.map_y,
            w: layout.map_w,
            h: layout.map_h,
            rgb: terrain_pixels(terrain, layout.map_w, layout.map_h, &shading),
        };
        let bar = furniture::bar_image(&layout, shading.span(), &|v| shading.colour(v));
        let limit = overlay
            .and_then(|o| o.slope_limit)
            .filter(|d| d.is_finite())
            .or(classes);
        Self {
            terrain,
            overlay,
            layout,
            shading,
            images: vec![map, bar],
            limit,
        }
    }

    fn title(&self) -> String {
        let what = match &self.shading {
            Shading::Classes { limit } => {
                format!("slope classes at {}°", super::ticks::short(*limit))
            }
            Shading::Slope => "slope".into(),
            Shading::Elevation { .. } => "elevation".into(),
        };
        match self.overlay {
            None => format!("Terrain: {what}, hillshaded"),
            Some(o) => {
                let len = o.waypoints.last().map(|w| w.s_m).filter(|s| s.is_finite());
                let len = len.map_or(String::new(), |s| format!(", {s:.0} m"));
                let sim = o.simulation.map_or("", |s| {
                    if s.verdict.feasible {
                        " (simulated: feasible)"
                    } else {
                        " (simulated: not feasible)"
                    }
                });
                format!("Planned path{len}{sim}")
            }
        }
    }

    /// Path, zones, waypoints and endpoints, clipped to the map panel.
    fn overlay<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        o: &Overlay,
    ) -> Result<(), String> {
        let l = &self.layout;
        let panel = root.clone().shrink(
            (l.map_x as i32, l.map_y as i32),
            (l.map_w as u32, l.map_h as u32),
        );
        // Pixel (in the panel) containing a world point; none when wildly off.
        let px = |x: f64, y: f64| -> Option<(i32, i32)> {
            let (fx, fy) = l.pixel_of(self.terrain, x, y);
            let (fx, fy) = (fx - l.map_x as f64, fy - l.map_y as f64);
            let ok = |v: f64| v.is_finite() && v.abs() < 1e6;
            (ok(fx) && ok(fy)).then(|| (fx.floor() as i32, fy.floor() as i32))
        };
        let ring = |r: &Vec<[f64; 2]>| -> Vec<(i32, i32)> {
            r.iter().filter_map(|p| px(p[0], p[1])).collect()
        };
        for (polys, colour, alpha) in [(o.zones, ZONE, 0.22), (o.keep_out, KEEP_OUT, 0.35)] {
            for poly in polys {
                for (k, r) in poly.iter().enumerate() {
                    let pts = ring(r);
                    if pts.len() < 3 {
                        continue;
                    }
                    if k == 0 {
                        panel
                            .draw(&Polygon::new(pts.clone(), rgb(colour).mix(alpha).filled()))
                            .map_err(err)?;
                    }
                    panel
                        .draw(&PathElement::new(pts, rgb(colour).stroke_width(2)))
                        .map_err(err)?;
                }
            }
        }
        // Waypoints first, as rings, so the path drawn after them stays red.
        for w in o.waypoints {
            if let Some(c) = px(w.x, w.y) {
                panel
                    .draw(&Circle::new(c, 4, WHITE.stroke_width(2)))
                    .map_err(err)?;
            }
        }
        let pts: Vec<(i32, i32)> = o.points.iter().filter_map(|p| px(p[0], p[1])).collect();
        if pts.len() == 1 {
            panel
                .draw(&Circle::new(pts[0], 2, rgb(PATH).filled()))
                .map_err(err)?;
        }
        panel
            .draw(&PathElement::new(pts, rgb(PATH).stroke_width(3)))
            .map_err(err)?;
        for (p, colour) in [(o.start, START), (o.goal, GOAL)] {
            if let Some(c) = px(p[0], p[1]) {
                panel
                    .draw(&Circle::new(c, 8, WHITE.filled()))
                    .map_err(err)?;
                panel
                    .draw(&Circle::new(c, 6, rgb(colour).filled()))
                    .map_err(err)?;
            }
        }
        Ok(())
    }

    fn legend(&self, o: &Overlay) -> Vec<(Symbol, String)> {
        let mut v = vec![
            (Symbol::Disc(START), "start".to_string()),
            (Symbol::Disc(GOAL), "goal".to_string()),
            (Symbol::Line(PATH), "path".to_string()),
        ];
        if !o.waypoints.is_empty() {
            v.push((Symbol::Ring, "waypoints".into()));
        }
        if !o.keep_out.is_empty() {
            v.push((Symbol::Area(KEEP_OUT, 0.35), "keep-out".into()));
        }
        if !o.zones.is_empty() {
            v.push((Symbol::Area(ZONE, 0.22), "penalty zone".into()));
        }
        v
    }

    /// The profile's (s, z, slope) samples: the waypoint table when it has two
    /// rows or more, else the path's vertices (slope unknown).
    fn profile_samples(o: &Overlay) -> Vec<(f64, f64, f64)> {
        if o.waypoints.len() >= 2 {
            return o
                .waypoints
                .iter()
                .map(|w| (w.s_m, w.z, w.slope_deg))
                .collect();
        }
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
    }
}

impl Scene for MapScene<'_> {
    fn size(&self) -> (usize, usize) {
        (self.layout.width, self.layout.height)
    }

    fn images(&self) -> &[Image] {
        &self.images
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let l = &self.layout;
        let place = placement(self.terrain);
        furniture::title(root, l, &self.title())?;
        furniture::axes(root, l, &place)?;
        let marks: Vec<f64> = match self.shading {
            Shading::Classes { limit } => vec![limit],
            _ => Vec::new(),
        };
        furniture::bar(
            root,
            l,
            self.shading.span(),
            &self.shading.ticks(),
            &marks,
            &self.shading.caption(),
        )?;
        furniture::north_arrow(root, l)?;
        furniture::scale_bar(root, l, &place)?;
        if let Some(o) = self.overlay {
            self.overlay(root, o)?;
            furniture::legend(root, l, &self.legend(o))?;
            if let Some(r) = l.profile {
                panels::profile(root, r, &Self::profile_samples(o), self.limit)?;
            }
            if let (Some(r), Some(sim)) = (l.traces, o.simulation) {
                panels::traces(root, r, &sim.samples)?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::shade::MISSING;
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
            keep_out: &[vec![vec![[f64::NAN, 0.0], [1e300, 1.0], [0.0, 0.0]]]],
            zones: &[],
            slope_limit: Some(f64::NAN),
            simulation: None,
        };
        let opts = MapOptions {
            max_slope_deg: Some(f64::NAN),
            ..Default::default()
        };
        assert!(decode(&map_png(&t, Some(&o), &opts)).0 > 0);
        assert!(map_svg(&t, Some(&o), &opts).ends_with("</svg>\n"));
        let all_missing = Grid::from_fn(3, 3, 1.0, [0.0, 0.0], |_, _| f64::NAN).unwrap();
        assert!(decode(&map_png(&Terrain::new(all_missing), None, &opts)).0 > 0);
    }
}

#[cfg(test)]
mod timing {
    use super::*;
    use crate::terrain::Grid;

    /// Prints the time of a 1024 x 1024 result figure with a path; fails only
    /// when it is grossly slow (shared CI machines, debug builds).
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
            keep_out: &[],
            zones: &[],
            slope_limit: Some(30.0),
            simulation: None,
        };
        // Once first: the font is parsed and registered on the first figure.
        let _ = map_png(&t, Some(&o), &MapOptions::default());
        let t0 = std::time::Instant::now();
        let png = map_png(&t, Some(&o), &MapOptions::default());
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        let t1 = std::time::Instant::now();
        let svg = map_svg(&t, Some(&o), &MapOptions::default());
        let svg_ms = t1.elapsed().as_secs_f64() * 1e3;
        eprintln!(
            "1024x1024 map with path: PNG {ms:.1} ms, {} bytes; SVG {svg_ms:.1} ms, {} bytes",
            png.len(),
            svg.len()
        );
        assert_eq!(png, map_png(&t, Some(&o), &MapOptions::default()));
        assert!(ms < 5000.0, "{ms} ms");
    }
}
