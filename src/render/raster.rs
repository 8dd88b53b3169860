//! A minimal RGB canvas: set pixels, filled discs, thick lines, PNG out.
//! Drawing is clipped; off-canvas and non-finite coordinates draw nothing.

pub type Rgb = [u8; 3];

/// Largest radius or line length (pixels) worth drawing; bounds work on wild input.
const MAX_EXTENT: f64 = 1.0e5;

pub struct Canvas {
    w: usize,
    h: usize,
    data: Vec<u8>,
}

impl Canvas {
    pub fn new(w: usize, h: usize, bg: Rgb) -> Self {
        let mut data = Vec::with_capacity(w * h * 3);
        for _ in 0..w * h {
            data.extend_from_slice(&bg);
        }
        Self { w, h, data }
    }

    #[inline]
    pub fn set(&mut self, x: usize, y: usize, c: Rgb) {
        if x < self.w && y < self.h {
            let i = (y * self.w + x) * 3;
            self.data[i..i + 3].copy_from_slice(&c);
        }
    }

    pub fn fill_rect(&mut self, x0: usize, y0: usize, w: usize, h: usize, c: Rgb) {
        for y in y0..y0.saturating_add(h).min(self.h) {
            for x in x0..x0.saturating_add(w).min(self.w) {
                self.set(x, y, c);
            }
        }
    }

    pub fn rect_outline(&mut self, x0: usize, y0: usize, w: usize, h: usize, c: Rgb) {
        if w == 0 || h == 0 {
            return;
        }
        for x in x0..x0 + w {
            self.set(x, y0, c);
            self.set(x, y0 + h - 1, c);
        }
        for y in y0..y0 + h {
            self.set(x0, y, c);
            self.set(x0 + w - 1, y, c);
        }
    }

    /// Pixels whose centres lie within `[r_in, r_out]` of (cx, cy).
    pub fn ring(&mut self, cx: f64, cy: f64, r_in: f64, r_out: f64, c: Rgb) {
        if !(cx.is_finite() && cy.is_finite() && r_out.is_finite()) || r_out > MAX_EXTENT {
            return;
        }
        let x_lo = (cx - r_out).floor().max(0.0);
        let x_hi = (cx + r_out).ceil().min(self.w as f64);
        let y_lo = (cy - r_out).floor().max(0.0);
        let y_hi = (cy + r_out).ceil().min(self.h as f64);
        if x_lo >= x_hi || y_lo >= y_hi {
            return;
        }
        let (ri2, ro2) = (r_in.max(0.0).powi(2), r_out * r_out);
        for y in y_lo as usize..y_hi as usize {
            for x in x_lo as usize..x_hi as usize {
                let (dx, dy) = (x as f64 + 0.5 - cx, y as f64 + 0.5 - cy);
                let d2 = dx * dx + dy * dy;
                if d2 <= ro2 && d2 >= ri2 {
                    self.set(x, y, c);
                }
            }
        }
    }

    pub fn disc(&mut self, cx: f64, cy: f64, r: f64, c: Rgb) {
        self.ring(cx, cy, 0.0, r, c);
    }

    /// A line of half-width `r` with round ends: every pixel whose centre lies
    /// within `r` of the segment (so the pixel under each end is always covered).
    pub fn line(&mut self, a: (f64, f64), b: (f64, f64), r: f64, c: Rgb) {
        if ![a.0, a.1, b.0, b.1, r].iter().all(|v| v.is_finite()) {
            return;
        }
        let x_lo = (a.0.min(b.0) - r).floor().max(0.0);
        let x_hi = (a.0.max(b.0) + r).ceil().min(self.w as f64);
        let y_lo = (a.1.min(b.1) - r).floor().max(0.0);
        let y_hi = (a.1.max(b.1) + r).ceil().min(self.h as f64);
        if x_lo >= x_hi || y_lo >= y_hi {
            return;
        }
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len2 = dx * dx + dy * dy;
        let r2 = r * r;
        for y in y_lo as usize..y_hi as usize {
            for x in x_lo as usize..x_hi as usize {
                let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                let t = if len2 > 0.0 {
                    (((px - a.0) * dx + (py - a.1) * dy) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let (ex, ey) = (a.0 + t * dx - px, a.1 + t * dy - py);
                if ex * ex + ey * ey <= r2 {
                    self.set(x, y, c);
                }
            }
        }
    }

    /// 8-bit RGB PNG. Fast compression: maps are regenerated on demand.
    pub fn to_png(&self) -> Vec<u8> {
        let mut out = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut out, self.w as u32, self.h as u32);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            enc.set_compression(png::Compression::Fast);
            // Writing into a Vec fails only on a zero-sized image or an internal bug.
            let written = enc
                .write_header()
                .and_then(|mut w| w.write_image_data(&self.data));
            if written.is_err() {
                out.clear();
            }
        }
        out
    }
}
