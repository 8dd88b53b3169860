//! Shared by the `terrain_*` tests: where the real DEMs are, an asymmetric test
//! terrain, and writers for every format (the GeoTIFF and PNG ones through the
//! `tiff` and `png` crates' encoders, independent of our readers).
#![allow(dead_code)]

use rover_planner::terrain::Grid;
use std::io::Cursor;
use std::path::PathBuf;
use tiff::encoder::{Compression, TiffEncoder, colortype};
use tiff::tags::{Predictor, Tag};

/// `<clone>/../shared/data/real` (CI clones the repository with `shared/` beside
/// it), else `/work/shared/data/real`; a clear failure when neither exists.
pub fn real_dir() -> PathBuf {
    let beside = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data/real");
    if beside.is_dir() {
        return beside;
    }
    let fixed = PathBuf::from("/work/shared/data/real");
    if fixed.is_dir() {
        return fixed;
    }
    panic!(
        "the real DEMs are missing: expected {} (shared/ beside the clone) or {}",
        beside.display(),
        fixed.display()
    );
}

pub fn real(name: &str) -> Vec<u8> {
    let p = real_dir().join(name);
    std::fs::read(&p).unwrap_or_else(|e| panic!("cannot read {}: {e}", p.display()))
}

/// A terrain where every orientation mistake shows: heights grow faster along rows
/// than along columns, a bump sits off-centre, and two cells are missing (one near
/// the south-west corner, one near the north-east). Heights are whole metres so
/// every format, the integer ones included, holds them exactly.
pub fn asymmetric(rows: usize, cols: usize, cell: f64, origin: [f64; 2]) -> Grid {
    let mut z = Vec::with_capacity(rows * cols);
    for r in 0..rows {
        for c in 0..cols {
            let bump = if r == rows / 3 && c == 2 * cols / 3 {
                7.0
            } else {
                0.0
            };
            z.push(100.0 + 3.0 * r as f64 + c as f64 + bump);
        }
    }
    z[cols + 1] = f64::NAN;
    z[(rows - 2) * cols + cols - 2] = f64::NAN;
    Grid::new(rows, cols, cell, origin, z).unwrap()
}

/// Grids equal in shape, geometry and every height bit for bit (NaN = NaN).
pub fn assert_same_grid(a: &Grid, b: &Grid, what: &str) {
    assert_eq!(
        (a.rows(), a.cols(), a.cell_size(), a.origin()),
        (b.rows(), b.cols(), b.cell_size(), b.origin()),
        "{what}: geometry differs"
    );
    for (i, (x, y)) in a.heights().iter().zip(b.heights()).enumerate() {
        assert!(
            x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()),
            "{what}: cell {:?} is {y}, expected {x}",
            a.cell_of(i)
        );
    }
}

/// The grid's rows north first, as image formats store them, each height mapped.
fn north_first<T>(g: &Grid, f: impl Fn(f64) -> T) -> Vec<T> {
    let mut out = Vec::with_capacity(g.len());
    for r in (0..g.rows()).rev() {
        out.extend(
            g.heights()[r * g.cols()..(r + 1) * g.cols()]
                .iter()
                .map(|&z| f(z)),
        );
    }
    out
}

pub fn to_json(g: &Grid) -> Vec<u8> {
    let heights: Vec<Option<f64>> = g
        .heights()
        .iter()
        .map(|z| (!z.is_nan()).then_some(*z))
        .collect();
    serde_json::to_vec(&serde_json::json!({
        "rows": g.rows(), "cols": g.cols(), "cell_size": g.cell_size(),
        "origin": g.origin(), "heights": heights
    }))
    .unwrap()
}

/// ESRI ASCII with the corner convention and an explicit nodata value, written here
/// (not by the library's writer) so that the reader is checked against another
/// writer's idea of the format.
pub fn to_asc_corner(g: &Grid) -> Vec<u8> {
    let s = g.cell_size();
    let mut out = format!(
        "ncols {}\nnrows {}\nxllcorner {:?}\nyllcorner {:?}\ncellsize {:?}\nNODATA_value -9999\n",
        g.cols(),
        g.rows(),
        g.origin()[0] - s / 2.0,
        g.origin()[1] - s / 2.0,
        s
    );
    for row in north_first(g, |z| if z.is_nan() { -9999.0 } else { z }).chunks(g.cols()) {
        let line: Vec<String> = row.iter().map(|v| format!("{v:?}")).collect();
        out.push_str(&line.join(" "));
        out.push('\n');
    }
    out.into_bytes()
}

pub fn to_f32(g: &Grid) -> Vec<u8> {
    g.heights()
        .iter()
        .flat_map(|&z| (z as f32).to_le_bytes())
        .collect()
}

/// GeoTIFF tags for a north-up grid: pixel scale and the top-left corner tie point.
fn georeference<W: std::io::Write + std::io::Seek, K: tiff::encoder::TiffKind>(
    d: &mut tiff::encoder::DirectoryEncoder<'_, W, K>,
    g: &Grid,
    nodata: Option<&str>,
) {
    let s = g.cell_size();
    let left = g.origin()[0] - s / 2.0;
    let top = g.origin()[1] + (g.rows() as f64 - 0.5) * s;
    d.write_tag(Tag::ModelPixelScaleTag, &[s, s, 0.0][..])
        .unwrap();
    d.write_tag(Tag::ModelTiepointTag, &[0.0, 0.0, 0.0, left, top, 0.0][..])
        .unwrap();
    if let Some(nd) = nodata {
        d.write_tag(Tag::Unknown(42113), nd).unwrap();
    }
}

macro_rules! tiff_writer {
    ($name:ident, $color:ty, $t:ty, $nodata:expr, $nodata_text:expr) => {
        pub fn $name(g: &Grid, compression: Compression, predictor: Predictor) -> Vec<u8> {
            let data: Vec<$t> = north_first(g, |z| if z.is_nan() { $nodata } else { z as $t });
            let mut buf = Vec::new();
            {
                let mut enc = TiffEncoder::new(Cursor::new(&mut buf))
                    .unwrap()
                    .with_compression(compression)
                    .with_predictor(predictor);
                let mut img = enc
                    .new_image::<$color>(g.cols() as u32, g.rows() as u32)
                    .unwrap();
                georeference(img.encoder(), g, Some($nodata_text));
                // Several strips, so strip boundaries are exercised.
                img.rows_per_strip(3).unwrap();
                img.write_data(&data).unwrap();
            }
            buf
        }
    };
}

tiff_writer!(to_tiff_f32, colortype::Gray32Float, f32, -9999.0, "-9999");
tiff_writer!(to_tiff_f64, colortype::Gray64Float, f64, f64::NAN, "nan");
tiff_writer!(to_tiff_i16, colortype::GrayI16, i16, -32768, "-32768");
tiff_writer!(to_tiff_u16, colortype::Gray16, u16, 65535, "65535");
tiff_writer!(
    to_tiff_i32,
    colortype::GrayI32,
    i32,
    i32::MIN,
    "-2147483648"
);

/// A tiled, uncompressed, little-endian f32 GeoTIFF written byte by byte (the
/// encoder writes strips only). Tiles of `tile` x `tile` pixels; those on the right
/// and bottom edges are padded, as the format requires.
pub fn to_tiff_tiled_f32(g: &Grid, tile: usize) -> Vec<u8> {
    let (w, h) = (g.cols(), g.rows());
    let data = north_first(g, |z| if z.is_nan() { -9999.0f32 } else { z as f32 });
    let (tx, ty) = (w.div_ceil(tile), h.div_ceil(tile));
    let mut tiles = Vec::new();
    for j in 0..ty {
        for i in 0..tx {
            let mut t = Vec::with_capacity(tile * tile * 4);
            for y in 0..tile {
                for x in 0..tile {
                    let (r, c) = (j * tile + y, i * tile + x);
                    let v = if r < h && c < w { data[r * w + c] } else { 0.0 };
                    t.extend_from_slice(&v.to_le_bytes());
                }
            }
            tiles.push(t);
        }
    }
    let s = g.cell_size();
    let scale = [s, s, 0.0];
    let tie = [
        0.0,
        0.0,
        0.0,
        g.origin()[0] - s / 2.0,
        g.origin()[1] + (h as f64 - 0.5) * s,
        0.0,
    ];
    let nodata = b"-9999\0";
    // Layout: header, tile data, then the out-of-line values, then the IFD.
    let mut out = b"II*\0\0\0\0\0".to_vec();
    let mut offsets = Vec::new();
    for t in &tiles {
        offsets.push(out.len() as u32);
        out.extend_from_slice(t);
    }
    let blob = |bytes: &[u8], out: &mut Vec<u8>| {
        let at = out.len() as u32;
        out.extend_from_slice(bytes);
        if out.len() % 2 == 1 {
            out.push(0);
        }
        at
    };
    let off_at = blob(
        &offsets
            .iter()
            .flat_map(|o| o.to_le_bytes())
            .collect::<Vec<_>>(),
        &mut out,
    );
    let counts: Vec<u8> = tiles
        .iter()
        .flat_map(|t| (t.len() as u32).to_le_bytes())
        .collect();
    let cnt_at = blob(&counts, &mut out);
    let scale_at = blob(
        &scale
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect::<Vec<_>>(),
        &mut out,
    );
    let tie_at = blob(
        &tie.iter().flat_map(|v| v.to_le_bytes()).collect::<Vec<_>>(),
        &mut out,
    );
    let nd_at = blob(nodata, &mut out);
    // (tag, type, count, value or offset); types: 3 SHORT, 4 LONG, 12 DOUBLE, 2 ASCII.
    let n = tiles.len() as u32;
    let entries: Vec<(u16, u16, u32, u32)> = vec![
        (256, 4, 1, w as u32),
        (257, 4, 1, h as u32),
        (258, 3, 1, 32),
        (259, 3, 1, 1),
        (262, 3, 1, 1),
        (277, 3, 1, 1),
        (284, 3, 1, 1),
        (322, 4, 1, tile as u32),
        (323, 4, 1, tile as u32),
        (324, 4, n, if n == 1 { offsets[0] } else { off_at }),
        (
            325,
            4,
            n,
            if n == 1 {
                tiles[0].len() as u32
            } else {
                cnt_at
            },
        ),
        (339, 3, 1, 3),
        (33550, 12, 3, scale_at),
        (33922, 12, 6, tie_at),
        (42113, 2, nodata.len() as u32, nd_at),
    ];
    let ifd = out.len() as u32;
    out[4..8].copy_from_slice(&ifd.to_le_bytes());
    out.extend_from_slice(&(entries.len() as u16).to_le_bytes());
    for (tag, ty, count, value) in entries {
        out.extend_from_slice(&tag.to_le_bytes());
        out.extend_from_slice(&ty.to_le_bytes());
        out.extend_from_slice(&count.to_le_bytes());
        out.extend_from_slice(&value.to_le_bytes());
    }
    out.extend_from_slice(&0u32.to_le_bytes());
    out
}

/// A 16-bit greyscale PNG: grey = (z - offset) / scale, `nodata` for missing.
pub fn to_png16(g: &Grid, z_scale: f64, z_offset: f64, nodata: u16) -> Vec<u8> {
    let grey = north_first(g, |z| {
        if z.is_nan() {
            nodata
        } else {
            ((z - z_offset) / z_scale).round() as u16
        }
    });
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, g.cols() as u32, g.rows() as u32);
        enc.set_color(png::ColorType::Grayscale);
        enc.set_depth(png::BitDepth::Sixteen);
        let mut w = enc.write_header().unwrap();
        let bytes: Vec<u8> = grey.iter().flat_map(|v| v.to_be_bytes()).collect();
        w.write_image_data(&bytes).unwrap();
    }
    out
}
