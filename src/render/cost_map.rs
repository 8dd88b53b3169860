//! A cost-to-come raster as a figure: reachable cells on a perceptual ramp,
//! unreachable ones grey (or hillshaded), the isochrones as thin black lines, a
//! colour bar in the cost model's unit with a line at each threshold, axes,
//! north arrow, scale bar and legend. Same map panel as the terrain maps
//! (`Layout`), so their world file fits it too.

use super::frame::{self, Image, Scene};
use super::furniture::{self, Placement, Symbol};
use super::isochrone::CostField;
use super::layout::Layout;
use super::raster::Rgb;
use super::shade::{sample_index, sun};
use super::ticks;
use crate::terrain::Terrain;
use plotters::coord::Shift;
use plotters::prelude::*;

/// Unreachable cells when no terrain is given (a grey the ramp never takes).
pub const UNREACHABLE: Rgb = [150, 150, 150];
/// Isochrone lines and the colour bar's ticks.
pub const ISOLINE: Rgb = [0, 0, 0];

/// Viridis (matplotlib's), sampled at nine stops: perceptually uniform, readable
/// in greyscale and by most colour-blind readers, dark at zero cost.
pub fn ramp(t: f64) -> Rgb {
    const STOPS: [Rgb; 9] = [
        [68, 1, 84],
        [71, 45, 123],
        [59, 82, 139],
        [44, 114, 142],
        [33, 145, 140],
        [40, 174, 128],
        [94, 201, 98],
        [173, 220, 48],
        [253, 231, 37],
    ];
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) } * (STOPS.len() - 1) as f64;
    let i = (t.floor() as usize).min(STOPS.len() - 2);
    let f = t - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    std::array::from_fn(|k| (a[k] as f64 + (b[k] as f64 - a[k] as f64) * f).round() as u8)
}

/// The cost the top of the ramp stands for: the largest threshold when there
/// are thresholds, else the largest finite cost (1 when there is none above 0).
pub fn ramp_top(field: &CostField, thresholds: &[f64]) -> f64 {
    let finite_max = |v: &[f64]| {
        v.iter()
            .copied()
            .filter(|v| v.is_finite())
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let top = match finite_max(thresholds) {
        t if t > 0.0 => t,
        _ => finite_max(field.cost),
    };
    if top > 0.0 { top } else { 1.0 }
}

/// What a cost map shows besides the field.
#[derive(Debug, Clone, Copy, Default)]
pub struct CostMapOptions<'a> {
    /// Unreachable cells are lit like the terrain maps when this terrain has
    /// the raster's size (another size is ignored).
    pub hillshade: Option<&'a Terrain>,
    /// The cost model's unit (`m`, `Wh`, `s`), for the colour bar and legend.
    pub unit: &'a str,
    /// The CRS's name, when the raster has one.
    pub crs: Option<&'a str>,
}

/// The cost map as PNG bytes (deterministic). A cell's colour is `ramp(cost /
/// ramp_top)`, costs above the top at its end; unreachable cells are
/// [`UNREACHABLE`], or lit when `hillshade` is given. A pixel is black where its
/// cell is within a threshold and the pixel beside it (4-neighbours, in the
/// panel) is not, so the lines are one pixel wide however the raster is scaled.
pub fn cost_png(field: &CostField, thresholds: &[f64], opts: &CostMapOptions) -> Vec<u8> {
    frame::png(&CostScene::new(field, thresholds, opts))
}

/// The same figure as [`cost_png`] as an SVG document.
pub fn cost_svg(field: &CostField, thresholds: &[f64], opts: &CostMapOptions) -> String {
    frame::svg(&CostScene::new(field, thresholds, opts))
}

struct CostScene {
    layout: Layout,
    place: Placement,
    top: f64,
    thresholds: Vec<f64>,
    unit: String,
    images: Vec<Image>,
}

impl CostScene {
    fn new(field: &CostField, thresholds: &[f64], opts: &CostMapOptions) -> Self {
        let (rows, cols) = (field.rows, field.cols);
        let layout = Layout::with_legend(rows, cols);
        let top = ramp_top(field, thresholds);
        let mut ts: Vec<f64> = thresholds
            .iter()
            .copied()
            .filter(|t| t.is_finite())
            .collect();
        ts.sort_by(f64::total_cmp);
        let terrain = opts
            .hillshade
            .filter(|t| t.grid.rows() == rows && t.grid.cols() == cols);
        let (w, h) = (layout.map_w, layout.map_h);
        let mut rgb = vec![0u8; w * h * 3];
        if rows > 0 && cols > 0 && field.cost.len() >= rows * cols {
            let col_of = sample_index(w, cols);
            // Image rows run from the top; grid row 0 is the south edge.
            let mut row_of = sample_index(h, rows);
            row_of.reverse();
            let cost = |px: usize, py: usize| {
                let c = field.cost[row_of[py] * cols + col_of[px]];
                Some(c).filter(|c| c.is_finite())
            };
            // How many thresholds lie below a pixel's cost (all for unreachable):
            // a line separates two pixels exactly when their counts differ.
            let band: Vec<usize> = (0..h * w)
                .map(|k| match cost(k % w, k / w) {
                    Some(c) => ts.partition_point(|&t| t < c),
                    None => ts.len(),
                })
                .collect();
            for py in 0..h {
                for px in 0..w {
                    let b = band[py * w + px];
                    let higher = |x: usize, y: usize| band[y * w + x] > b;
                    let line = (px > 0 && higher(px - 1, py))
                        || (px + 1 < w && higher(px + 1, py))
                        || (py > 0 && higher(px, py - 1))
                        || (py + 1 < h && higher(px, py + 1));
                    let colour = if line {
                        ISOLINE
                    } else {
                        match cost(px, py) {
                            Some(c) => ramp(c / top),
                            None => unreachable(terrain, row_of[py] * cols + col_of[px]),
                        }
                    };
                    let o = (py * w + px) * 3;
                    rgb[o..o + 3].copy_from_slice(&colour);
                }
            }
        } else {
            rgb = UNREACHABLE.repeat(w * h);
        }
        let map = Image {
            x: layout.map_x,
            y: layout.map_y,
            w,
            h,
            rgb,
        };
        let bar = furniture::bar_image(&layout, (0.0, top), &|v| ramp(v / top));
        Self {
            layout,
            place: Placement {
                rows,
                cols,
                cell: field.cell_size,
                origin: field.origin,
                crs: opts.crs.map(str::to_string),
            },
            top,
            thresholds: ts,
            unit: opts.unit.to_string(),
            images: vec![map, bar],
        }
    }
}

impl Scene for CostScene {
    fn size(&self) -> (usize, usize) {
        (self.layout.width, self.layout.height)
    }

    fn images(&self) -> &[Image] {
        &self.images
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let l = &self.layout;
        furniture::title(root, l, "Cost to reach from the sources")?;
        furniture::axes(root, l, &self.place)?;
        let bar_ticks = ticks::within(0.0, self.top, ticks::nice_step(self.top, 6));
        let unit = if self.unit.is_empty() {
            "cost"
        } else {
            &self.unit
        };
        furniture::bar(
            root,
            l,
            (0.0, self.top),
            &bar_ticks,
            &self.thresholds,
            &format!("Cost to reach ({unit})"),
        )?;
        furniture::north_arrow(root, l)?;
        furniture::scale_bar(root, l, &self.place)?;
        let mut entries = vec![(Symbol::Area(UNREACHABLE, 1.0), "not reached".to_string())];
        if !self.thresholds.is_empty() {
            let list: Vec<String> = self.thresholds.iter().map(|t| ticks::short(*t)).collect();
            entries.push((
                Symbol::Line(ISOLINE),
                format!("isochrones at {} {unit}", list.join(", ")),
            ));
        }
        furniture::legend(root, l, &entries)
    }
}

/// Grey, lit from the north-west like the terrain maps when there is a terrain.
fn unreachable(terrain: Option<&Terrain>, i: usize) -> Rgb {
    let Some(t) = terrain else {
        return UNREACHABLE;
    };
    let lit = sun(t.layers.normal(i));
    if !lit.is_finite() {
        return UNREACHABLE;
    }
    let v = (200.0 * (0.45 + 0.55 * lit.max(0.0))).round() as u8;
    [v, v, v]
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

    /// 32 x 32: cost = distance in cells from (0, 0) south-west, the north-east
    /// quarter (rows and cols 16 and up) unreachable.
    fn cones() -> Vec<f64> {
        (0..32 * 32)
            .map(|k| {
                let (r, c) = ((k / 32) as f64, (k % 32) as f64);
                if r >= 16.0 && c >= 16.0 {
                    f64::INFINITY
                } else {
                    (r * r + c * c).sqrt()
                }
            })
            .collect()
    }

    fn field(cost: &[f64]) -> CostField<'_> {
        CostField {
            rows: 32,
            cols: 32,
            cell_size: 2.0,
            origin: [1000.0, 500.0],
            cost,
        }
    }

    /// The RGB of the pixel at the middle of cell (row, col).
    fn pixel(png: &(usize, usize, Vec<u8>), l: &Layout, row: usize, col: usize) -> Rgb {
        let (w, _, buf) = png;
        let px = l.map_x + (col * l.map_w + l.map_w / 2) / 32;
        let py = l.map_y + l.map_h - 1 - (row * l.map_h + l.map_h / 2) / 32;
        let i = (py * w + px) * 3;
        [buf[i], buf[i + 1], buf[i + 2]]
    }

    #[test]
    fn cells_take_the_ramp_or_grey_and_the_bytes_repeat() {
        let cost = cones();
        let ts = [10.0, 20.0, 40.0];
        let bytes = cost_png(&field(&cost), &ts, &CostMapOptions::default());
        let png = decode(&bytes);
        let l = Layout::with_legend(32, 32);
        assert_eq!((png.0, png.1), (l.width, l.height));
        // (3, 4) has cost 5, far from the lines at 10 and 20; the ramp tops at 40.
        assert_eq!(pixel(&png, &l, 3, 4), ramp(5.0 / 40.0));
        assert_ne!(ramp(5.0 / 40.0), UNREACHABLE);
        assert_eq!(pixel(&png, &l, 24, 24), UNREACHABLE);
        assert_eq!(
            bytes,
            cost_png(&field(&cost), &ts, &CostMapOptions::default())
        );
    }

    #[test]
    fn isochrones_are_black_at_the_edge_of_the_cells_within() {
        let cost = cones();
        let png = decode(&cost_png(
            &field(&cost),
            &[10.0],
            &CostMapOptions::default(),
        ));
        let l = Layout::with_legend(32, 32);
        let (w, _, buf) = &png;
        let at = |px: usize, py: usize| {
            let i = (py * w + px) * 3;
            [buf[i], buf[i + 1], buf[i + 2]]
        };
        // Along row 0 the cost is the column: cols 0..=10 are within 10. The
        // last pixel of col 10 is black, the first of col 11 is not.
        let py = l.map_y + l.map_h - 1 - l.map_h / 64;
        let edge = l.map_x + 11 * l.map_w / 32;
        assert_eq!(at(edge - 1, py), ISOLINE);
        assert_ne!(at(edge, py), ISOLINE);
        assert_ne!(at(edge - 2, py), ISOLINE);
        // Without thresholds the ramp tops at the largest finite cost.
        assert_eq!(
            ramp_top(&field(&cost), &[]),
            (15f64 * 15.0 + 31.0 * 31.0).sqrt()
        );
    }

    #[test]
    fn a_terrain_lights_the_unreachable_cells() {
        let cost = cones();
        let g = Grid::from_fn(32, 32, 2.0, [1000.0, 500.0], |x, y| 0.3 * x + 0.1 * y).unwrap();
        let t = Terrain::new(g);
        let png = decode(&cost_png(
            &field(&cost),
            &[10.0],
            &CostMapOptions {
                hillshade: Some(&t),
                ..Default::default()
            },
        ));
        let l = Layout::with_legend(32, 32);
        let c = pixel(&png, &l, 24, 24);
        assert!(c[0] == c[1] && c[1] == c[2] && c != UNREACHABLE, "{c:?}");
        assert_eq!(pixel(&png, &l, 3, 4), ramp(5.0 / 10.0));
    }

    #[test]
    fn degenerate_fields_do_not_panic() {
        let empty = CostField {
            rows: 0,
            cols: 0,
            cell_size: 1.0,
            origin: [0.0, 0.0],
            cost: &[],
        };
        assert!(
            decode(&cost_png(
                &empty,
                &[f64::NAN, -1.0],
                &CostMapOptions::default()
            ))
            .0 > 0
        );
        let short = CostField {
            rows: 4,
            cols: 4,
            ..empty
        };
        assert!(decode(&cost_png(&short, &[], &CostMapOptions::default())).0 > 0);
    }
}
