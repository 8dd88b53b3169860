//! One drawing, two files: a [`Scene`] draws its vector parts (axes, text,
//! overlay) through plotters onto either backend, while its raster parts (the
//! terrain's cells, the colour bar) are copied into the PNG's pixels or embedded
//! in the SVG as PNG images, so both show the same picture.

use super::font;
use super::raster::{Rgb, encode_png};
use base64::Engine;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Background of every figure.
pub const BACKGROUND: Rgb = [255, 255, 255];
/// Text and frame colour.
pub const INK: RGBColor = RGBColor(20, 20, 20);

/// A block of pixels placed in a figure.
#[derive(Debug, Clone)]
pub struct Image {
    pub x: usize,
    pub y: usize,
    pub w: usize,
    pub h: usize,
    /// RGB, top row first, `w * h * 3` bytes.
    pub rgb: Vec<u8>,
}

/// A figure: its size, its raster blocks (drawn first) and its vector parts.
pub trait Scene {
    fn size(&self) -> (usize, usize);
    fn images(&self) -> &[Image];
    /// Draws everything but the images; errors are plotters' (a bug, not input).
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

/// The error of a plotters call as text.
pub fn err<E: std::fmt::Debug>(e: E) -> String {
    format!("{e:?}")
}

/// The scene as PNG bytes.
pub fn png<S: Scene>(scene: &S) -> Vec<u8> {
    font::ensure();
    let (w, h) = scene.size();
    let mut buf: Vec<u8> = BACKGROUND.repeat(w * h);
    for im in scene.images() {
        for row in 0..im.h.min(h.saturating_sub(im.y)) {
            let n = im.w.min(w.saturating_sub(im.x)) * 3;
            let src = row * im.w * 3;
            let dst = ((im.y + row) * w + im.x) * 3;
            buf[dst..dst + n].copy_from_slice(&im.rgb[src..src + n]);
        }
    }
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w as u32, h as u32)).into_drawing_area();
        // A drawing error leaves that element out; the rest is still a figure.
        let drawn = scene.draw(&root).and_then(|_| root.present().map_err(err));
        debug_assert!(drawn.is_ok(), "{drawn:?}");
    }
    encode_png(w, h, &buf)
}

/// The scene as an SVG document: the images as embedded PNGs under the vector
/// parts, text as `<text>` elements.
pub fn svg<S: Scene>(scene: &S) -> String {
    font::ensure();
    let (w, h) = scene.size();
    let mut doc = String::new();
    {
        let root = SVGBackend::with_string(&mut doc, (w as u32, h as u32)).into_drawing_area();
        let drawn = scene.draw(&root).and_then(|_| root.present().map_err(err));
        debug_assert!(drawn.is_ok(), "{drawn:?}");
    }
    let mut under = format!(
        "<rect x=\"0\" y=\"0\" width=\"{w}\" height=\"{h}\" fill=\"#{:02X}{:02X}{:02X}\"/>\n",
        BACKGROUND[0], BACKGROUND[1], BACKGROUND[2]
    );
    for im in scene.images() {
        let b64 = base64::engine::general_purpose::STANDARD.encode(encode_png(im.w, im.h, &im.rgb));
        under.push_str(&format!(
            "<image x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" preserveAspectRatio=\"none\" \
             style=\"image-rendering:pixelated\" href=\"data:image/png;base64,{b64}\"/>\n",
            im.x, im.y, im.w, im.h
        ));
    }
    // Just inside the root element, so everything plotters drew lies above.
    let at = doc
        .find("<svg")
        .and_then(|s| doc[s..].find('>').map(|e| s + e + 1))
        .unwrap_or(doc.len());
    doc.insert_str(at, &format!("\n{under}"));
    doc
}

/// A text style in the figures' font.
pub fn style(size: f64, bold: bool) -> TextStyle<'static> {
    let s = if bold {
        FontStyle::Bold
    } else {
        FontStyle::Normal
    };
    (font::FAMILY, size, s).into_font().color(&INK)
}

/// Draws `text` at pixel `at`, anchored (`h`, `v`), optionally rotated 90
/// degrees anticlockwise (reading upwards).
pub fn text<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    s: &str,
    at: (i32, i32),
    st: &TextStyle,
    (h, v): (HPos, VPos),
    upwards: bool,
) -> Result<(), String> {
    let mut st = st.pos(Pos::new(h, v));
    if upwards {
        st = st.transform(FontTransform::Rotate270);
    }
    root.draw(&Text::new(s.to_string(), at, st)).map_err(err)
}

/// An RGB triple as a plotters colour.
pub fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}
