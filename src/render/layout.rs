//! Where each part of a figure lands, in pixels: the map panel (fixed offset, so
//! one world file serves every map of a terrain), its axes, the colour bar, north
//! arrow, scale bar, legend, profile and simulation panels. Computed before
//! drawing and published, so tests can look at the pixels where text must be.

use crate::terrain::Terrain;

/// Longest side of the map panel, pixels: big grids are sampled, small ones enlarged.
pub const MAX_SIDE: usize = 1024;
/// Shortest the long side of the map panel may be, pixels (room for its labels).
pub const MIN_SIDE: usize = 480;

/// Outer margin.
pub const PAD: usize = 12;
const TITLE_H: usize = 36;
/// Left of the map: the y tick labels and the rotated axis caption.
const Y_AXIS_W: usize = 92;
/// Below the map: the x tick labels and the axis caption.
pub const X_AXIS_H: usize = 46;
/// Map to colour bar.
const GAP: usize = 16;
/// Colour bar width.
pub const BAR_W: usize = 20;
const BAR_LABELS: usize = 58;
const BAR_CAPTION: usize = 22;
/// The north arrow's share of the right column, above the bar.
const ARROW_H: usize = 64;
const MIN_BAR_H: usize = 120;
const MIN_WIDTH: usize = 600;
/// One legend entry's width and one legend row's height.
pub const LEGEND_ITEM_W: usize = 128;
pub const LEGEND_ROW_H: usize = 22;
/// Most legend entries (start, goal, path, waypoints, keep-out, penalty zone).
const LEGEND_ITEMS: usize = 6;
const PROFILE_H: usize = 240;
/// One simulation trace panel's height (two rows of two).
const TRACE_H: usize = 210;

/// A rectangle in image pixels: top-left corner and size.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Rect {
    pub x: usize,
    pub y: usize,
    pub w: usize,
    pub h: usize,
}

impl Rect {
    pub fn right(&self) -> usize {
        self.x + self.w
    }
    pub fn bottom(&self) -> usize {
        self.y + self.h
    }
    pub fn contains(&self, x: usize, y: usize) -> bool {
        (self.x..self.right()).contains(&x) && (self.y..self.bottom()).contains(&y)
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
    /// The title line.
    pub title: Rect,
    /// The x (easting) tick labels, under the map.
    pub x_ticks: Rect,
    /// The y (northing) tick labels, left of the map.
    pub y_ticks: Rect,
    /// The colour bar itself.
    pub bar: Rect,
    /// The colour bar's tick labels, right of it.
    pub bar_ticks: Rect,
    /// The north arrow and its `N`.
    pub arrow: Rect,
    /// The scale bar and its labels.
    pub scale: Rect,
    /// The legend (figures with an overlay).
    pub legend: Option<Rect>,
    /// The elevation and slope profile (figures with an overlay).
    pub profile: Option<Rect>,
    /// The simulation traces (simulated results).
    pub traces: Option<Rect>,
}

impl Layout {
    /// The layout for a `rows x cols` grid, with or without the overlay's legend
    /// and profile panel (no simulation panels).
    pub fn new(rows: usize, cols: usize, profile: bool) -> Self {
        Self::figure(rows, cols, profile, false)
    }

    /// The layout for a `rows x cols` grid; `overlay` adds the legend and profile,
    /// `traces` the simulation panels beneath them.
    pub fn figure(rows: usize, cols: usize, overlay: bool, traces: bool) -> Self {
        Self::parts(rows, cols, overlay, overlay, traces)
    }

    /// The layout of a map with a legend but no profile (the cost map).
    pub fn with_legend(rows: usize, cols: usize) -> Self {
        Self::parts(rows, cols, true, false, false)
    }

    fn parts(rows: usize, cols: usize, legend: bool, profile: bool, traces: bool) -> Self {
        let (rows, cols) = (rows.max(1), cols.max(1));
        let long = rows.max(cols);
        let side = long.clamp(MIN_SIDE, MAX_SIDE) as f64;
        let scale = side / long as f64;
        let map_w = ((cols as f64 * scale).round() as usize).max(1);
        let map_h = ((rows as f64 * scale).round() as usize).max(1);
        let (map_x, map_y) = (PAD + Y_AXIS_W, PAD + TITLE_H);
        let width = (map_x + map_w + GAP + BAR_W + BAR_LABELS + BAR_CAPTION + PAD).max(MIN_WIDTH);
        let inner_w = width - 2 * PAD;
        let col_x = map_x + map_w + GAP;
        let block_h = map_h.max(ARROW_H + MIN_BAR_H);
        let bar = Rect {
            x: col_x,
            y: map_y + ARROW_H,
            w: BAR_W,
            h: block_h - ARROW_H,
        };
        let arrow = Rect {
            x: col_x,
            y: map_y,
            w: BAR_W + BAR_LABELS,
            h: ARROW_H - 10,
        };
        let scale_bar = Rect {
            x: col_x,
            y: map_y + block_h + 8,
            w: width - PAD - col_x,
            h: 34,
        };
        let mut bottom = (map_y + map_h + X_AXIS_H).max(scale_bar.bottom()) + 6;
        let legend = legend.then(|| {
            let per_row = (inner_w / LEGEND_ITEM_W).max(1);
            let rows = LEGEND_ITEMS.div_ceil(per_row);
            let r = Rect {
                x: PAD,
                y: bottom,
                w: inner_w,
                h: rows * LEGEND_ROW_H + 6,
            };
            bottom = r.bottom() + 10;
            r
        });
        let profile = profile.then(|| {
            let r = Rect {
                x: PAD,
                y: bottom,
                w: inner_w,
                h: PROFILE_H,
            };
            bottom = r.bottom() + 10;
            r
        });
        let traces = traces.then(|| {
            let r = Rect {
                x: PAD,
                y: bottom,
                w: inner_w,
                h: 2 * TRACE_H,
            };
            bottom = r.bottom() + 10;
            r
        });
        Self {
            width,
            height: bottom + PAD - 10,
            map_x,
            map_y,
            map_w,
            map_h,
            title: Rect {
                x: PAD,
                y: PAD,
                w: inner_w,
                h: TITLE_H - 10,
            },
            x_ticks: Rect {
                x: map_x,
                y: map_y + map_h + 4,
                w: map_w,
                h: 20,
            },
            y_ticks: Rect {
                x: PAD + BAR_CAPTION,
                y: map_y,
                w: Y_AXIS_W - BAR_CAPTION - 4,
                h: map_h,
            },
            bar,
            bar_ticks: Rect {
                x: col_x + BAR_W + 2,
                y: bar.y.saturating_sub(8),
                w: BAR_LABELS,
                h: bar.h + 16,
            },
            arrow,
            scale: scale_bar,
            legend,
            profile,
            traces,
        }
    }

    /// The map panel as a rectangle.
    pub fn map(&self) -> Rect {
        Rect {
            x: self.map_x,
            y: self.map_y,
            w: self.map_w,
            h: self.map_h,
        }
    }

    /// The left caption strip (rotated `Northing (m)`), the x caption line, and the
    /// colour bar's rotated caption.
    pub fn captions(&self) -> [Rect; 3] {
        [
            Rect {
                x: PAD,
                y: self.map_y,
                w: BAR_CAPTION,
                h: self.map_h,
            },
            Rect {
                x: self.map_x,
                y: self.map_y + self.map_h + 24,
                w: self.map_w,
                h: 20,
            },
            Rect {
                x: self.bar.x + BAR_W + BAR_LABELS,
                y: self.bar.y,
                w: BAR_CAPTION,
                h: self.bar.h,
            },
        ]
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
/// the terrain's coordinates. The map panel sits at the same place in every
/// figure of a terrain (with or without legend, profile and traces, which lie
/// below it), so one world file serves the terrain render and a job's PNG.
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::Grid;

    #[test]
    fn layout_enlarges_small_grids_caps_big_ones_and_keeps_the_map_in_place() {
        let small = Layout::new(10, 20, false);
        assert_eq!((small.map_w, small.map_h), (MIN_SIDE, MIN_SIDE / 2));
        let big = Layout::figure(4000, 2000, true, true);
        assert_eq!((big.map_w, big.map_h), (512, 1024));
        let plain = Layout::new(4000, 2000, false);
        assert_eq!((plain.map_x, plain.map_y), (big.map_x, big.map_y));
        let (p, t) = (big.profile.unwrap(), big.traces.unwrap());
        assert!(big.legend.unwrap().bottom() <= p.y && p.bottom() <= t.y);
        assert!(t.bottom() <= big.height && big.height > plain.height);
        // Nothing of the right column overlaps the map or leaves the image.
        for r in [big.bar, big.bar_ticks, big.arrow, big.scale] {
            assert!(
                r.x >= big.map_x + big.map_w && r.right() <= big.width,
                "{r:?}"
            );
        }
    }

    #[test]
    fn the_world_file_places_pixels_where_the_drawing_puts_them() {
        let g = Grid::from_fn(30, 50, 2.0, [1000.0, 500.0], |_, _| 0.0).unwrap();
        let t = Terrain::new(g);
        let w: Vec<f64> = world_file(&t).lines().map(|l| l.parse().unwrap()).collect();
        for layout in [
            Layout::new(30, 50, false),
            Layout::figure(30, 50, true, true),
        ] {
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
}
