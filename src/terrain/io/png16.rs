//! 16-bit greyscale PNG heightmaps: height = `z_offset + z_scale * grey`, north row
//! first (an image's top row), with `cell_size` given beside the file since a PNG
//! carries no geometry. An optional `nodata` grey level marks missing cells.
//!
//! The size is checked from the IHDR chunk before any pixel is decoded; only the
//! 16-bit greyscale variant is read, since an 8-bit or colour image is almost always
//! a rendering of a terrain and not its heights.

use super::error::{ImportError, ImportErrorKind, grid, shape};
use super::options::ImportOptions;
use crate::terrain::grid::Grid;
use png::{BitDepth, ColorType, Decoder, DecodingError, Limits, Transformations};
use std::io::Cursor;

fn png_error(e: DecodingError) -> ImportError {
    match e {
        DecodingError::LimitsExceeded => ImportError::new(
            ImportErrorKind::TooLarge,
            "body",
            "decoding the PNG needs more memory than the cell limit allows",
        ),
        DecodingError::IoError(io) if io.kind() == std::io::ErrorKind::UnexpectedEof => {
            ImportError::malformed("body", "the PNG ends early (truncated file)")
        }
        e => ImportError::malformed("body", format!("damaged PNG: {e}")),
    }
}

/// Decodes a 16-bit greyscale PNG heightmap.
pub fn read(bytes: &[u8], o: &ImportOptions, max_cells: usize) -> Result<Grid, ImportError> {
    let cell = o.required_cell_size("a PNG heightmap carries no geometry")?;
    let z_scale = o.z_scale.unwrap_or(1.0);
    if !(z_scale.is_finite() && z_scale != 0.0) {
        return Err(ImportError::invalid(
            "z_scale",
            format!("must be a finite non-zero number (got {z_scale})"),
        ));
    }
    let z_offset = o.z_offset.unwrap_or(0.0);
    let nodata = match o.nodata {
        None => None,
        Some(n) if n.fract() == 0.0 && (0.0..=65535.0).contains(&n) => Some(n as u16),
        Some(n) => {
            return Err(ImportError::invalid(
                "nodata",
                format!("for a PNG, a grey level 0..65535 (got {n})"),
            ));
        }
    };
    // The decoder's own allocations: the image plus its row buffers and chunks.
    let limits = Limits {
        bytes: max_cells.saturating_mul(2).saturating_add(8 << 20),
    };
    let mut dec = Decoder::new_with_limits(Cursor::new(bytes), limits);
    dec.set_transformations(Transformations::IDENTITY);
    let (width, height, color, depth) = {
        let info = dec.read_header_info().map_err(png_error)?;
        (
            info.width as usize,
            info.height as usize,
            info.color_type,
            info.bit_depth,
        )
    };
    shape("height", height, width, max_cells)?;
    if color != ColorType::Grayscale || depth != BitDepth::Sixteen {
        return Err(ImportError::unsupported(
            "body",
            format!(
                "the PNG is {color:?} with {} bits per sample; a heightmap must be 16-bit greyscale",
                depth as u8
            ),
        ));
    }
    let mut reader = dec.read_info().map_err(png_error)?;
    let size = reader.output_buffer_size().ok_or_else(|| {
        ImportError::new(
            ImportErrorKind::TooLarge,
            "body",
            "the PNG is too large to decode",
        )
    })?;
    let mut buf = vec![0u8; size];
    let frame = reader.next_frame(&mut buf).map_err(png_error)?;
    let line = frame.line_size;
    if line < width * 2 || buf.len() < line * height {
        return Err(ImportError::malformed(
            "body",
            "the decoded PNG is smaller than its header says",
        ));
    }
    let mut heights = Vec::with_capacity(width * height);
    for r in 0..height {
        let file_row = height - 1 - r;
        let row = &buf[file_row * line..file_row * line + width * 2];
        for px in row.chunks_exact(2) {
            let grey = u16::from_be_bytes([px[0], px[1]]);
            heights.push(if Some(grey) == nodata {
                f64::NAN
            } else {
                z_offset + z_scale * f64::from(grey)
            });
        }
    }
    grid(height, width, cell, o.origin(), heights)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn encode(width: u32, height: u32, grey: &[u16], color: ColorType, depth: BitDepth) -> Vec<u8> {
        let mut out = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut out, width, height);
            enc.set_color(color);
            enc.set_depth(depth);
            let mut w = enc.write_header().unwrap();
            let data: Vec<u8> = if depth == BitDepth::Sixteen {
                grey.iter().flat_map(|g| g.to_be_bytes()).collect()
            } else {
                grey.iter().map(|&g| g as u8).collect()
            };
            w.write_image_data(&data).unwrap();
        }
        out
    }

    #[test]
    fn scales_offsets_and_flips() {
        let bytes = encode(
            2,
            2,
            &[0, 1, 1000, 65535],
            ColorType::Grayscale,
            BitDepth::Sixteen,
        );
        let o = ImportOptions {
            cell_size: Some(3.0),
            z_scale: Some(0.5),
            z_offset: Some(100.0),
            nodata: Some(65535.0),
            ..ImportOptions::default()
        };
        let g = read(&bytes, &o, 100).unwrap();
        assert_eq!(g.cell_size(), 3.0);
        // Top image row is north = our last row.
        assert_eq!(g.height(1, 0), Some(100.0));
        assert_eq!(g.height(1, 1), Some(100.5));
        assert_eq!(g.height(0, 0), Some(600.0));
        assert_eq!(g.height(0, 1), None);
    }

    #[test]
    fn refuses_other_variants_and_missing_parameters() {
        let grey8 = encode(2, 2, &[0, 1, 2, 3], ColorType::Grayscale, BitDepth::Eight);
        let o = ImportOptions {
            cell_size: Some(1.0),
            ..ImportOptions::default()
        };
        let e = read(&grey8, &o, 100).unwrap_err();
        assert_eq!(e.kind, ImportErrorKind::Unsupported);
        let good = encode(2, 2, &[0, 1, 2, 3], ColorType::Grayscale, BitDepth::Sixteen);
        let e = read(&good, &ImportOptions::default(), 100).unwrap_err();
        assert_eq!(e.error.field, "cell_size");
        let e = read(&good, &o, 3).unwrap_err();
        assert_eq!(e.kind, ImportErrorKind::TooLarge);
        for cut in [0, 7, 20, good.len() - 5] {
            let e = read(&good[..cut], &o, 100).unwrap_err();
            assert_eq!(e.kind, ImportErrorKind::Malformed, "cut {cut}");
        }
        let e = read(
            &good,
            &ImportOptions {
                z_scale: Some(0.0),
                ..o.clone()
            },
            100,
        )
        .unwrap_err();
        assert_eq!(e.error.field, "z_scale");
    }
}
