//! Obstacles on any terrain: circles and polygons in metres, or a mask of cells.
//! An obstacle cell becomes missing, which every planner already treats as not
//! traversable (`cost-model.md`), so no layer or planner needs to know about them.

use crate::field::FieldError;
use crate::terrain::grid::Grid;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// A circle of radius `r` metres centred on (x, y); cells whose centres lie within
/// it are obstacles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Circle {
    /// Centre x, m (terrain frame); finite.
    pub x: f64,
    /// Centre y, m (terrain frame); finite.
    pub y: f64,
    /// Radius, m; finite and > 0.
    pub r: f64,
}

/// Obstacle cells by index: a list of `[row, col]`, or a full row-major `values`
/// array (row 0 = south) where non-zero marks an obstacle. Exactly one is given.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Mask {
    /// Obstacle cells as `[row, col]` pairs, each on the grid; give this or `values`,
    /// not both.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cells: Option<Vec<[usize; 2]>>,
    /// One value per cell, row-major (row 0 = south), exactly rows x cols of them;
    /// non-zero marks an obstacle. Give this or `cells`, not both.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub values: Option<Vec<u8>>,
}

/// One obstacle: `{"circle": {...}}`, `{"polygon": [[x, y], ...]}` (metres, at
/// least three vertices, even-odd rule) or `{"mask": {...}}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Obstacle {
    /// A circle; cells whose centres lie within it are obstacles.
    Circle(Circle),
    /// Polygon vertices `[x, y]` in metres (terrain frame), at least three, finite;
    /// cells whose centres lie inside it (even-odd rule) are obstacles.
    Polygon(Vec<[f64; 2]>),
    /// Obstacle cells by index.
    Mask(Mask),
}

impl Obstacle {
    /// Validates against a grid's size, naming the field (relative to the obstacle).
    pub fn check(&self, rows: usize, cols: usize) -> Result<(), FieldError> {
        match self {
            Obstacle::Circle(c) => {
                for (name, v) in [("x", c.x), ("y", c.y)] {
                    if !v.is_finite() {
                        return Err(FieldError::new(format!("circle.{name}"), "must be finite"));
                    }
                }
                if !(c.r.is_finite() && c.r > 0.0) {
                    return Err(FieldError::new(
                        "circle.r",
                        format!("must be a finite radius > 0 (got {})", c.r),
                    ));
                }
            }
            Obstacle::Polygon(p) => {
                if p.len() < 3 {
                    return Err(FieldError::new(
                        "polygon",
                        format!("needs at least 3 vertices (got {})", p.len()),
                    ));
                }
                if let Some(i) = p
                    .iter()
                    .position(|v| !(v[0].is_finite() && v[1].is_finite()))
                {
                    return Err(FieldError::new(format!("polygon[{i}]"), "must be finite"));
                }
            }
            Obstacle::Mask(m) => match (&m.cells, &m.values) {
                (Some(cells), None) => {
                    if let Some(i) = cells.iter().position(|[r, c]| *r >= rows || *c >= cols) {
                        let [r, c] = cells[i];
                        return Err(FieldError::new(
                            format!("mask.cells[{i}]"),
                            format!("cell [{r}, {c}] is off the {rows} x {cols} grid"),
                        ));
                    }
                }
                (None, Some(values)) => {
                    if values.len() != rows * cols {
                        return Err(FieldError::new(
                            "mask.values",
                            format!(
                                "has {} values, expected rows x cols = {}",
                                values.len(),
                                rows * cols
                            ),
                        ));
                    }
                }
                _ => {
                    return Err(FieldError::new(
                        "mask",
                        "give exactly one of `cells` ([[row, col], ...]) or `values` (row-major, non-zero = obstacle)",
                    ));
                }
            },
        }
        Ok(())
    }

    fn apply(&self, grid: &mut Grid) {
        let (rows, cols, s) = (grid.rows(), grid.cols(), grid.cell_size());
        let [x0, y0] = grid.origin();
        // Cell ranges whose centres lie inside [lo, hi] along one axis.
        let span = |lo: f64, hi: f64, o: f64, n: usize| {
            let a = ((lo - o) / s).ceil().max(0.0);
            let b = ((hi - o) / s).floor().min(n as f64 - 1.0);
            (a <= b).then(|| a as usize..b as usize + 1)
        };
        match self {
            Obstacle::Circle(c) => {
                let (Some(rs), Some(cs)) = (
                    span(c.y - c.r, c.y + c.r, y0, rows),
                    span(c.x - c.r, c.x + c.r, x0, cols),
                ) else {
                    return;
                };
                for r in rs {
                    for col in cs.clone() {
                        let (x, y) = grid.xy(r, col);
                        if (x - c.x).powi(2) + (y - c.y).powi(2) <= c.r * c.r {
                            grid.set_missing(grid.index(r, col));
                        }
                    }
                }
            }
            Obstacle::Polygon(p) => {
                let (xl, xh) = p
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                        (a.min(v[0]), b.max(v[0]))
                    });
                let (yl, yh) = p
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                        (a.min(v[1]), b.max(v[1]))
                    });
                let (Some(rs), Some(cs)) = (span(yl, yh, y0, rows), span(xl, xh, x0, cols)) else {
                    return;
                };
                for r in rs {
                    for col in cs.clone() {
                        let (x, y) = grid.xy(r, col);
                        if inside(p, x, y) {
                            grid.set_missing(grid.index(r, col));
                        }
                    }
                }
            }
            Obstacle::Mask(m) => {
                if let Some(cells) = &m.cells {
                    for &[r, c] in cells {
                        grid.set_missing(grid.index(r, c));
                    }
                }
                if let Some(values) = &m.values {
                    for (i, v) in values.iter().enumerate() {
                        if *v != 0 {
                            grid.set_missing(i);
                        }
                    }
                }
            }
        }
    }
}

/// Even-odd point-in-polygon test.
fn inside(p: &[[f64; 2]], x: f64, y: f64) -> bool {
    let mut odd = false;
    let mut j = p.len() - 1;
    for i in 0..p.len() {
        let ([xi, yi], [xj, yj]) = (p[i], p[j]);
        if (yi > y) != (yj > y) && x < (xj - xi) * (y - yi) / (yj - yi) + xi {
            odd = !odd;
        }
        j = i;
    }
    odd
}

/// Validates and applies obstacles to a grid; errors name `obstacles[i]...`.
pub fn apply_obstacles(grid: &mut Grid, obstacles: &[Obstacle]) -> Result<(), FieldError> {
    for (i, o) in obstacles.iter().enumerate() {
        o.check(grid.rows(), grid.cols())
            .map_err(|e| e.within(&format!("obstacles[{i}]")))?;
    }
    for o in obstacles {
        o.apply(grid);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flat(rows: usize, cols: usize) -> Grid {
        Grid::new(rows, cols, 1.0, [0.0, 0.0], vec![0.0; rows * cols]).unwrap()
    }

    fn missing(g: &Grid) -> Vec<(usize, usize)> {
        (0..g.len())
            .filter(|&i| g.heights()[i].is_nan())
            .map(|i| g.cell_of(i))
            .collect()
    }

    #[test]
    fn circle_polygon_and_mask_mark_the_cells_they_cover() {
        let mut g = flat(5, 5);
        apply_obstacles(
            &mut g,
            &[Obstacle::Circle(Circle {
                x: 2.0,
                y: 2.0,
                r: 1.0,
            })],
        )
        .unwrap();
        // Centre and its four neighbours at distance exactly 1; diagonals are at 1.41.
        assert_eq!(missing(&g), vec![(1, 2), (2, 1), (2, 2), (2, 3), (3, 2)]);

        let mut g = flat(5, 5);
        // Triangle (0,0) (4,0) (0,4) in (x, y): cells with x + y < 4, strictly inside or
        // on the lower-left edges by the even-odd rule.
        let tri = Obstacle::Polygon(vec![[-0.5, -0.5], [4.5, -0.5], [-0.5, 4.5]]);
        apply_obstacles(&mut g, &[tri]).unwrap();
        let m = missing(&g);
        assert!(m.contains(&(0, 0)) && m.contains(&(0, 3)) && m.contains(&(3, 0)));
        assert!(!m.contains(&(4, 4)) && !m.contains(&(2, 3)));

        let mut g = flat(2, 3);
        let mask = Obstacle::Mask(Mask {
            cells: None,
            values: Some(vec![0, 0, 1, 1, 0, 0]),
        });
        apply_obstacles(&mut g, &[mask]).unwrap();
        assert_eq!(missing(&g), vec![(0, 2), (1, 0)]);
    }

    #[test]
    fn bad_obstacles_are_named() {
        let mut g = flat(2, 2);
        let e = apply_obstacles(&mut g, &[Obstacle::Mask(Mask::default())]).unwrap_err();
        assert_eq!(e.field, "obstacles[0].mask");
        let e = apply_obstacles(&mut g, &[Obstacle::Polygon(vec![[0.0, 0.0], [1.0, 1.0]])])
            .unwrap_err();
        assert_eq!(e.field, "obstacles[0].polygon");
        let e = apply_obstacles(
            &mut g,
            &[Obstacle::Mask(Mask {
                cells: None,
                values: Some(vec![1]),
            })],
        )
        .unwrap_err();
        assert_eq!(e.field, "obstacles[0].mask.values");
    }
}
