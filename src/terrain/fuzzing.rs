//! Entry points for the fuzz targets (`fuzz/`) and the stable-toolchain smoke test
//! (`tests/terrain_fuzz_smoke.rs`), so both drive the parsers the same way. Each
//! takes arbitrary bytes, may fail, and must never panic; whatever parses is also
//! run through the layers and statistics, which then see odd shapes and holes.
#![doc(hidden)]

use super::io::{
    ImportError, ImportOptions, asc as asc_io, f32 as f32_io, geotiff as tiff_io, png16 as png_io,
};
use super::source;
use crate::terrain::{Grid, Terrain, TerrainStats};

/// Small enough that no input can make a fuzz run allocate more than a few MiB
/// per grid, large enough for every corpus file.
pub const MAX_CELLS: usize = 1 << 16;

fn exercise(g: Result<Grid, ImportError>) {
    if let Ok(g) = g {
        let t = Terrain::new(g);
        let _ = TerrainStats::compute(&t);
    }
}

/// A CRS text (`crs=` of an upload), and whatever parses, transformed both ways.
pub fn crs(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    if let Ok(c) = super::crs::Crs::parse(&text)
        && let Ok(t) = c.lonlat()
    {
        let _ = t.to_lonlat(1234.5, -6789.0);
        let _ = t.from_lonlat(10.0, 60.0);
        let _ = super::crs::geokeys::write(&c);
    }
}

pub fn asc(data: &[u8]) {
    exercise(asc_io::read(data, MAX_CELLS));
}

/// The last byte's low bit chooses whether a `cell_size` is given (the path for
/// files without georeferencing); the file is the whole input either way. (The
/// first byte is the byte-order mark, the same for nearly every input.)
pub fn geotiff(data: &[u8]) {
    let o = ImportOptions {
        cell_size: data.last().is_some_and(|b| b & 1 == 1).then_some(0.5),
        ..ImportOptions::default()
    };
    exercise(tiff_io::read(data, &o, MAX_CELLS));
}

pub fn png16(data: &[u8]) {
    let o = ImportOptions {
        cell_size: Some(1.0),
        z_scale: Some(0.02),
        z_offset: Some(200.0),
        nodata: Some(0.0),
        ..ImportOptions::default()
    };
    exercise(png_io::read(data, &o, MAX_CELLS));
}

/// Two leading bytes give rows and cols (0 included, to reach the size errors);
/// the rest is the body.
pub fn f32(data: &[u8]) {
    let [r, c, body @ ..] = data else {
        return;
    };
    let o = ImportOptions {
        rows: Some(usize::from(*r % 64)),
        cols: Some(usize::from(*c % 64)),
        cell_size: Some(1.0),
        nodata: Some(-9999.0),
        ..ImportOptions::default()
    };
    exercise(f32_io::read(body, &o, MAX_CELLS));
}

pub fn json(data: &[u8]) {
    exercise(source::read_json(data, MAX_CELLS));
}

/// A fuzz entry point.
pub type Target = fn(&[u8]);
