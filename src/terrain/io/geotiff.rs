//! GeoTIFF through the pure-Rust `tiff` crate: one band of f32, f64, i16, u16, i32
//! (and the other 8- and 32-bit integer types), in strips or tiles, with whatever
//! compression and predictor the crate decodes (none, PackBits, LZW, DEFLATE;
//! horizontal and floating-point predictors).
//!
//! Geometry comes from ModelPixelScale (33550) + ModelTiepoint (33922), or from
//! ModelTransformation (34264) when it has no rotation, with the raster type
//! (PixelIsArea or PixelIsPoint) from the GeoKey directory. The usual north-up file
//! has its top row north, so rows are flipped into our row 0 = south. GDAL_NODATA
//! (42113) marks missing cells. A file without georeferencing needs `cell_size`.
//!
//! What cannot be a square-celled terrain is refused with a message that says why:
//! several bands (415), rotated or sheared transforms and non-square pixels (422).

use super::error::{ImportError, grid, positive_cell_size, shape};
use super::geographic::{DegreeRaster, to_metric};
use super::geotiff_tags::{Affine, affine, geokeys, nodata, tiff_error};
use super::options::ImportOptions;
use super::raster::Raster;
use super::resample::{Resample, resample_square};
use crate::terrain::grid::Grid;
use rayon::prelude::*;
use std::io::Cursor;
use tiff::decoder::{Decoder, DecodingResult, Limits};
use tiff::tags::Tag;

/// Relative tolerance for "square" pixels: GDAL writes scales that went through
/// decimal text, so exact equality would refuse ordinary files.
const SQUARE_TOLERANCE: f64 = 1e-6;

/// Converts decoded samples to heights, flipping rows when the file is north-up;
/// row-parallel, since at 4096 x 4096 this pass costs as much as the decode.
fn heights<T: Copy + Sync>(
    samples: &[T],
    width: usize,
    height: usize,
    flip: bool,
    to_f64: impl Fn(T) -> f64 + Sync,
    is_nodata: impl Fn(T) -> bool + Sync,
    allow_nan: bool,
) -> Result<Vec<f64>, ImportError> {
    // A layer may hold NaN for "blocked"; a terrain's missing cells are GDAL_NODATA.
    let is_nodata = |s: T| is_nodata(s) || (allow_nan && to_f64(s).is_nan());
    let file_row = |r: usize| if flip { height - 1 - r } else { r };
    let mut out = vec![0.0; width * height];
    let all_finite = out
        .par_chunks_mut(width)
        .enumerate()
        .map(|(r, row_out)| {
            let src = &samples[file_row(r) * width..(file_row(r) + 1) * width];
            let mut ok = true;
            for (o, &s) in row_out.iter_mut().zip(src) {
                *o = if is_nodata(s) {
                    f64::NAN
                } else {
                    let v = to_f64(s);
                    // NaN too: in a GeoTIFF, missing is what GDAL_NODATA says.
                    ok &= v.is_finite();
                    v
                };
            }
            ok
        })
        .reduce(|| true, |a, b| a && b);
    if !all_finite {
        // Name the first offending pixel in file order, whichever thread saw it.
        let (j, c) = (0..height)
            .flat_map(|j| (0..width).map(move |c| (j, c)))
            .find(|&(j, c)| {
                let s = samples[j * width + c];
                !is_nodata(s) && !to_f64(s).is_finite()
            })
            .expect("a non-finite sample was seen");
        let v = to_f64(samples[j * width + c]);
        return Err(ImportError::invalid(
            "body",
            format!(
                "pixel row {j} (from the top of the file), column {c} is {v}: heights must be finite or the GDAL_NODATA value"
            ),
        ));
    }
    Ok(out)
}

/// What the tags say, before any sample is decoded.
struct Header {
    width: usize,
    height: usize,
    nodata: Option<f64>,
    geo: Option<Affine>,
    point: bool,
    crs: Option<crate::terrain::crs::Crs>,
}

type Dec<'a> = Decoder<Cursor<&'a [u8]>>;

/// Opens a TIFF and reads its single-band geometry, refusing anything over
/// `max_cells` from the header alone.
fn open<'a>(
    bytes: &'a [u8],
    o: &ImportOptions,
    max_cells: usize,
) -> Result<(Dec<'a>, Header), ImportError> {
    let limits = {
        let mut l = Limits::default();
        // The whole image is decoded at once; f64 samples are the widest we take.
        l.decoding_buffer_size = max_cells.saturating_mul(8);
        l
    };
    let mut dec = Decoder::new(Cursor::new(bytes))
        .map_err(tiff_error)?
        .with_limits(limits);
    let (w, h) = dec.dimensions().map_err(tiff_error)?;
    let (width, height) = (w as usize, h as usize);
    shape("ImageLength", height, width, max_cells)?;
    let samples = dec
        .find_tag_unsigned::<u16>(Tag::SamplesPerPixel)
        .map_err(tiff_error)?
        .unwrap_or(1);
    if samples != 1 {
        return Err(ImportError::unsupported(
            "SamplesPerPixel",
            format!("the TIFF has {samples} bands; a terrain is one band of heights"),
        ));
    }
    let nodata = nodata(&mut dec)?;
    let geo = affine(&mut dec)?;
    if let Some(a) = geo {
        if a.dx.is_nan() || a.dx <= 0.0 {
            return Err(ImportError::invalid(
                "ModelPixelScaleTag",
                format!("the pixel width is {}: columns must run west to east", a.dx),
            ));
        }
        if a.dy == 0.0 {
            return Err(ImportError::invalid(
                "ModelPixelScaleTag",
                "the pixel height is 0",
            ));
        }
    }
    let keys = geokeys(&mut dec)?;
    let point = keys.pixel_is_point();
    // An explicit crs wins over the file's keys (which then need not be readable).
    let crs = match &o.crs {
        Some(c) => Some(c.clone()),
        None => keys.crs().map_err(|e| {
            ImportError::invalid(
                "GeoKeyDirectoryTag",
                format!("{}; pass crs=... to name the system", e.0),
            )
        })?,
    };
    let header = Header {
        width,
        height,
        nodata,
        geo,
        point,
        crs,
    };
    Ok((dec, header))
}

impl Header {
    /// Centre of the south-west pixel: PixelIsArea transforms locate corners, so
    /// the centre is half a pixel in.
    fn south_west_centre(&self, a: &Affine) -> [f64; 2] {
        let half = if self.point { 0.0 } else { 0.5 };
        let south_row = if a.dy < 0.0 {
            self.height as f64 - 1.0
        } else {
            0.0
        };
        [
            a.x_corner + a.dx * half,
            a.y_corner + a.dy * (south_row + half),
        ]
    }
}

/// Decodes the samples, row 0 = south (`flip` for a north-up file); missing where
/// GDAL_NODATA says, and also where a sample is NaN when `allow_nan`.
fn samples(
    dec: &mut Dec<'_>,
    head: &Header,
    flip: bool,
    allow_nan: bool,
) -> Result<Vec<f64>, ImportError> {
    let (width, height, nodata) = (head.width, head.height, head.nodata);
    let image = dec.read_image().map_err(tiff_error)?;
    let n = width * height;
    let short = |len: usize| {
        ImportError::malformed(
            "body",
            format!("the image data has {len} samples, expected {width} x {height} = {n}"),
        )
    };
    macro_rules! convert {
        ($v:expr, $to:expr, $nd:expr) => {{
            let v = $v;
            if v.len() < n {
                return Err(short(v.len()));
            }
            heights(&v[..n], width, height, flip, $to, $nd, allow_nan)?
        }};
    }
    // An integer sample is missing when it equals a nodata value it can hold.
    let int_nd = |x: f64| nodata.is_some_and(|nd| nd == x);
    Ok(match image {
        DecodingResult::F32(v) => {
            let nd = nodata.map(|x| x as f32);
            convert!(v, f64::from, |s: f32| match nd {
                Some(nd) if nd.is_nan() => s.is_nan(),
                Some(nd) => s == nd,
                None => false,
            })
        }
        DecodingResult::F64(v) => convert!(v, |s| s, |s: f64| match nodata {
            Some(nd) if nd.is_nan() => s.is_nan(),
            Some(nd) => s == nd,
            None => false,
        }),
        DecodingResult::I16(v) => convert!(v, f64::from, |s| int_nd(f64::from(s))),
        DecodingResult::U16(v) => convert!(v, f64::from, |s| int_nd(f64::from(s))),
        DecodingResult::I32(v) => convert!(v, f64::from, |s| int_nd(f64::from(s))),
        DecodingResult::U32(v) => convert!(v, f64::from, |s| int_nd(f64::from(s))),
        DecodingResult::U8(v) => convert!(v, f64::from, |s| int_nd(f64::from(s))),
        DecodingResult::I8(v) => convert!(v, f64::from, |s| int_nd(f64::from(s))),
        other => {
            let kind = match other {
                DecodingResult::F16(_) => "16-bit float",
                DecodingResult::U64(_) | DecodingResult::I64(_) => "64-bit integer",
                _ => "this",
            };
            return Err(ImportError::unsupported(
                "SampleFormat",
                format!(
                    "{kind} samples are not supported (f32, f64, i16, u16, i32, u32, i8, u8 are)"
                ),
            ));
        }
    })
}

/// Decodes a single-band GeoTIFF as it is, pixels square or not, in degrees or
/// metres: what a layer is resampled from. NaN samples are missing; a file without
/// georeferencing takes `cell_size`, `x0` and `y0` (its pixels then being square).
pub fn read_raster(
    bytes: &[u8],
    o: &ImportOptions,
    max_cells: usize,
) -> Result<Raster, ImportError> {
    let (mut dec, head) = open(bytes, o, max_cells)?;
    let (origin, dx, dy, flip) = match head.geo {
        Some(a) => (head.south_west_centre(&a), a.dx, a.dy.abs(), a.dy < 0.0),
        None => {
            let s = o.required_cell_size(
                "the TIFF has no ModelPixelScale/ModelTiepoint or ModelTransformation tags",
            )?;
            (o.origin(), s, s, true)
        }
    };
    let values = samples(&mut dec, &head, flip, true)?;
    Ok(Raster {
        rows: head.height,
        cols: head.width,
        origin,
        dx,
        dy,
        values,
        crs: head.crs,
        georeferenced: head.geo.is_some(),
    })
}

/// Decodes a single-band GeoTIFF into a terrain grid.
pub fn read(bytes: &[u8], o: &ImportOptions, max_cells: usize) -> Result<Grid, ImportError> {
    let (mut dec, head) = open(bytes, o, max_cells)?;
    let crs = head.crs.clone();
    let geographic = crs.as_ref().is_some_and(|c| c.is_geographic());
    // (lon, lat of the south-west centre, degrees per column and row) of a degree grid.
    let mut degrees = None;
    // (method, pixel width, pixel height, target cell) when resampling on request.
    let mut resampling = None;
    let (cell, flip, origin) = match head.geo {
        Some(a) => {
            let square = (a.dx - a.dy.abs()).abs() <= SQUARE_TOLERANCE * a.dx;
            if !square && o.resample.is_none() && !geographic {
                return Err(ImportError::invalid(
                    "ModelPixelScaleTag",
                    format!(
                        "pixels are {} x {} (non-square); terrain cells must be square: pass resample=bilinear (or nearest), with cell_size if the smaller side is not wanted",
                        a.dx,
                        a.dy.abs()
                    ),
                ));
            }
            let s = a.dx;
            if o.resample.is_none()
                && !geographic
                && let Some(q) = o.cell_size
                && (q - s).abs() > SQUARE_TOLERANCE * s
            {
                return Err(ImportError::invalid(
                    "cell_size",
                    format!("the file's georeferencing says {s}, the request {q}"),
                ));
            }
            if o.x0.is_some() || o.y0.is_some() {
                return Err(ImportError::invalid(
                    if o.x0.is_some() { "x0" } else { "y0" },
                    "the file is georeferenced; its own origin is used",
                ));
            }
            let origin = head.south_west_centre(&a);
            if geographic {
                degrees = Some((origin, a.dx, a.dy.abs()));
            } else if let Some(method) = o.resample {
                let target = match o.cell_size {
                    Some(q) => positive_cell_size("cell_size", q)?,
                    None => a.dx.min(a.dy.abs()),
                };
                resampling = Some((method, a.dx, a.dy.abs(), target));
            }
            (s, a.dy < 0.0, origin)
        }
        None if o.resample.is_some() => {
            return Err(ImportError::invalid(
                "resample",
                "the TIFF has no georeferencing, so its pixels are square by definition",
            ));
        }
        None => {
            let s = o.required_cell_size(
                "the TIFF has no ModelPixelScale/ModelTiepoint or ModelTransformation tags",
            )?;
            (s, true, o.origin())
        }
    };
    let cell = positive_cell_size("cell_size", cell)?;
    let z = samples(&mut dec, &head, flip, false)?;
    let (height, width) = (head.height, head.width);
    if let (Some((o0, dlon, dlat)), Some(c)) = (degrees, crs.as_ref()) {
        let raster = DegreeRaster {
            rows: height,
            cols: width,
            lon0: o0[0],
            lat0: o0[1],
            dlon,
            dlat,
            heights: &z,
            crs: c,
        };
        let method = o.resample.unwrap_or(Resample::Bilinear);
        return to_metric(raster, o.cell_size, method, max_cells);
    }
    if let Some((method, dx, dy, target)) = resampling {
        let (rows, cols, z) =
            resample_square(&z, height, width, dx, dy, target, method, max_cells)?;
        return grid(rows, cols, target, origin, z).map(|g| g.with_crs(crs));
    }
    grid(height, width, cell, origin, z).map(|g| g.with_crs(crs))
}

#[cfg(test)]
mod tests {
    use super::super::error::ImportErrorKind;
    use super::super::geotiff_tags::GDAL_NODATA;
    use super::*;
    use tiff::encoder::{TiffEncoder, colortype};

    fn encode(
        width: u32,
        height: u32,
        data: &[f32],
        tags: impl FnOnce(
            &mut tiff::encoder::DirectoryEncoder<
                '_,
                Cursor<&mut Vec<u8>>,
                tiff::encoder::TiffKindStandard,
            >,
        ),
    ) -> Vec<u8> {
        let mut buf = Vec::new();
        {
            let mut enc = TiffEncoder::new(Cursor::new(&mut buf)).unwrap();
            let mut img = enc
                .new_image::<colortype::Gray32Float>(width, height)
                .unwrap();
            tags(img.encoder());
            img.write_data(data).unwrap();
        }
        buf
    }

    #[test]
    fn north_up_pixel_is_area_flips_and_centres() {
        // 3 wide, 2 high, top-left corner (100, 50), 2 m pixels.
        let bytes = encode(3, 2, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0], |d| {
            d.write_tag(Tag::ModelPixelScaleTag, &[2.0f64, 2.0, 0.0][..])
                .unwrap();
            d.write_tag(
                Tag::ModelTiepointTag,
                &[0.0f64, 0.0, 0.0, 100.0, 50.0, 0.0][..],
            )
            .unwrap();
            d.write_tag(Tag::Unknown(GDAL_NODATA), "5").unwrap();
        });
        let g = read(&bytes, &ImportOptions::default(), 100).unwrap();
        assert_eq!((g.rows(), g.cols(), g.cell_size()), (2, 3, 2.0));
        // South-west cell centre: x = 100 + 1, y = 50 - 2*2 + 1.
        assert_eq!(g.origin(), [101.0, 47.0]);
        assert_eq!(g.height(0, 0), Some(4.0));
        assert_eq!(g.height(0, 1), None);
        assert_eq!(g.height(1, 2), Some(3.0));
    }

    #[test]
    fn refuses_rotation_non_square_and_missing_geometry() {
        let rotated = encode(2, 2, &[0.0; 4], |d| {
            let m = [
                1.0f64, 0.2, 0.0, 0.0, 0.1, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
            ];
            d.write_tag(Tag::ModelTransformationTag, &m[..]).unwrap();
        });
        let e = read(&rotated, &ImportOptions::default(), 100).unwrap_err();
        assert_eq!(e.kind, ImportErrorKind::Invalid);
        assert!(e.error.message.contains("rotated"), "{e}");
        let skewed = encode(2, 2, &[0.0; 4], |d| {
            d.write_tag(Tag::ModelPixelScaleTag, &[1.0f64, 2.0, 0.0][..])
                .unwrap();
            d.write_tag(Tag::ModelTiepointTag, &[0.0f64; 6][..])
                .unwrap();
        });
        let e = read(&skewed, &ImportOptions::default(), 100).unwrap_err();
        assert!(e.error.message.contains("non-square"), "{e}");
        let plain = encode(2, 2, &[0.0, 1.0, 2.0, 3.0], |_| {});
        let e = read(&plain, &ImportOptions::default(), 100).unwrap_err();
        assert_eq!(e.error.field, "cell_size");
        let o = ImportOptions {
            cell_size: Some(0.5),
            ..ImportOptions::default()
        };
        let g = read(&plain, &o, 100).unwrap();
        assert_eq!(g.height(0, 0), Some(2.0));
        let e = read(&plain, &o, 3).unwrap_err();
        assert_eq!(e.kind, ImportErrorKind::TooLarge);
        let inf = encode(2, 1, &[0.0, f32::INFINITY], |_| {});
        let e = read(&inf, &o, 100).unwrap_err();
        assert!(e.error.message.contains("column 1"), "{e}");
        // NaN is missing only when GDAL_NODATA says so.
        let nan = encode(2, 2, &[0.0, 1.0, f32::NAN, 0.0], |_| {});
        let e = read(&nan, &o, 100).unwrap_err();
        assert!(
            e.error
                .message
                .contains("pixel row 1 (from the top of the file), column 0"),
            "{e}"
        );
        let nan = encode(2, 2, &[0.0, 1.0, f32::NAN, 0.0], |d| {
            d.write_tag(Tag::Unknown(GDAL_NODATA), "nan").unwrap();
        });
        assert_eq!(read(&nan, &o, 100).unwrap().height(0, 0), None);
    }

    #[test]
    fn non_square_pixels_resample_on_request() {
        // 4 x 3 pixels, 1 m wide and 0.5 m tall, north-up, corner at (10, 20); heights
        // are the plane z = x + 2y at the pixel centres, which bilinear keeps exactly.
        let (w, h, dx, dy) = (4usize, 3usize, 1.0, 0.5);
        let centre =
            |c: usize, j: usize| (10.0 + dx * (c as f64 + 0.5), 20.0 - dy * (j as f64 + 0.5));
        let data: Vec<f32> = (0..h)
            .flat_map(|j| (0..w).map(move |c| (j, c)))
            .map(|(j, c)| {
                let (x, y) = centre(c, j);
                (x + 2.0 * y) as f32
            })
            .collect();
        let bytes = encode(w as u32, h as u32, &data, |d| {
            d.write_tag(Tag::ModelPixelScaleTag, &[dx, dy, 0.0][..])
                .unwrap();
            d.write_tag(Tag::ModelTiepointTag, &[0.0, 0.0, 0.0, 10.0, 20.0, 0.0][..])
                .unwrap();
        });
        let e = read(&bytes, &ImportOptions::default(), 100).unwrap_err();
        assert!(e.error.message.contains("resample="), "{e}");
        let o = ImportOptions {
            resample: Some(super::super::resample::Resample::Bilinear),
            ..ImportOptions::default()
        };
        let g = read(&bytes, &o, 100).unwrap();
        // Centres span 3 m in x and 1 m in y: 7 x 3 cells of 0.5 m.
        assert_eq!((g.rows(), g.cols(), g.cell_size()), (3, 7, 0.5));
        let (x0, y0) = centre(0, h - 1);
        assert_eq!(g.origin(), [x0, y0]);
        for r in 0..g.rows() {
            for c in 0..g.cols() {
                let (x, y) = g.xy(r, c);
                let z = g.height(r, c).unwrap();
                assert!(
                    (z - (x + 2.0 * y)).abs() < 1e-4,
                    "({r}, {c}): {z} at ({x}, {y})"
                );
            }
        }
        // A coarser cell on request; nearest takes source values only.
        let o = ImportOptions {
            resample: Some(super::super::resample::Resample::Nearest),
            cell_size: Some(1.0),
            ..ImportOptions::default()
        };
        let g = read(&bytes, &o, 100).unwrap();
        assert_eq!((g.rows(), g.cols()), (2, 4));
        assert!(
            g.heights()
                .iter()
                .all(|z| data.iter().any(|d| f64::from(*d) == *z))
        );
        // The resampled shape is held to the cell limit too.
        let o = ImportOptions {
            resample: Some(super::super::resample::Resample::Bilinear),
            cell_size: Some(0.01),
            ..ImportOptions::default()
        };
        let e = read(&bytes, &o, 100).unwrap_err();
        assert_eq!(e.kind, ImportErrorKind::TooLarge);
    }

    #[test]
    fn transformation_south_up_and_pixel_is_point() {
        // South-up: y grows with the file row; PixelIsPoint: the transform gives centres.
        let bytes = encode(2, 2, &[1.0, 2.0, 3.0, 4.0], |d| {
            let m = [
                0.5f64, 0.0, 0.0, 10.0, 0.0, 0.5, 0.0, 20.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
            ];
            d.write_tag(Tag::ModelTransformationTag, &m[..]).unwrap();
            // GeoKey directory: version 1.1.0, one key: GTRasterTypeGeoKey = 2.
            d.write_tag(Tag::GeoKeyDirectoryTag, &[1u16, 1, 0, 1, 1025, 0, 1, 2][..])
                .unwrap();
        });
        let g = read(&bytes, &ImportOptions::default(), 100).unwrap();
        assert_eq!(g.origin(), [10.0, 20.0]);
        assert_eq!(g.heights(), &[1.0, 2.0, 3.0, 4.0]);
    }

    #[test]
    fn garbage_and_truncation_are_malformed() {
        let e = read(b"hello", &ImportOptions::default(), 100).unwrap_err();
        assert_eq!(e.kind, ImportErrorKind::Malformed);
        let bytes = encode(8, 8, &[1.0; 64], |d| {
            d.write_tag(Tag::ModelPixelScaleTag, &[1.0f64, 1.0, 0.0][..])
                .unwrap();
            d.write_tag(Tag::ModelTiepointTag, &[0.0f64; 6][..])
                .unwrap();
        });
        for cut in [4, 9, 20, bytes.len() / 2, bytes.len() - 1] {
            assert!(
                read(&bytes[..cut], &ImportOptions::default(), 100).is_err(),
                "cut {cut}"
            );
        }
    }
}
