//! Layers as single-band float32 GeoTIFFs that GIS tools lay over the source DEM:
//! north-up, PixelIsArea, DEFLATE, the grid's georeference and its CRS as GeoKeys,
//! and NaN declared as nodata through GDAL's tag.

use crate::terrain::crs::{Crs, geokeys};
use std::io::Cursor;
use tiff::encoder::{Compression, DeflateLevel, TiffEncoder, colortype};
use tiff::tags::Tag;

/// GDAL's private tag holding the nodata value as ASCII text.
const GDAL_NODATA: u16 = 42113;

/// Writes `values` (row 0 = south, row-major) as a GeoTIFF of the grid's geometry.
pub fn write(
    rows: usize,
    cols: usize,
    cell_size: f64,
    origin: [f64; 2],
    values: &[f64],
    crs: Option<&Crs>,
) -> Result<Vec<u8>, String> {
    assert_eq!(values.len(), rows * cols, "one value per cell");
    let keys = crs.map(geokeys::write).transpose().map_err(|e| e.0)?;
    let mut data = Vec::with_capacity(rows * cols);
    for j in 0..rows {
        let r = rows - 1 - j;
        data.extend(values[r * cols..(r + 1) * cols].iter().map(|&v| v as f32));
    }
    let fail = |e: tiff::TiffError| format!("cannot encode the GeoTIFF: {e}");
    let mut buf = Vec::new();
    {
        let mut enc = TiffEncoder::new(Cursor::new(&mut buf))
            .map_err(fail)?
            .with_compression(Compression::Deflate(DeflateLevel::Balanced));
        let mut img = enc
            .new_image::<colortype::Gray32Float>(cols as u32, rows as u32)
            .map_err(fail)?;
        let d = img.encoder();
        let top = origin[1] + (rows as f64 - 0.5) * cell_size;
        let left = origin[0] - 0.5 * cell_size;
        d.write_tag(Tag::ModelPixelScaleTag, &[cell_size, cell_size, 0.0][..])
            .map_err(fail)?;
        d.write_tag(Tag::ModelTiepointTag, &[0.0, 0.0, 0.0, left, top, 0.0][..])
            .map_err(fail)?;
        if let Some(k) = &keys {
            d.write_tag(Tag::GeoKeyDirectoryTag, &k.directory[..])
                .map_err(fail)?;
            if !k.doubles.is_empty() {
                d.write_tag(Tag::GeoDoubleParamsTag, &k.doubles[..])
                    .map_err(fail)?;
            }
            if !k.ascii.is_empty() {
                d.write_tag(Tag::GeoAsciiParamsTag, k.ascii.as_str())
                    .map_err(fail)?;
            }
        }
        if values.iter().any(|v| v.is_nan()) {
            d.write_tag(Tag::Unknown(GDAL_NODATA), "nan")
                .map_err(fail)?;
        }
        img.write_data(&data).map_err(fail)?;
    }
    Ok(buf)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::io::{FileFormat, ImportOptions, import};

    #[test]
    fn our_reader_gets_back_geometry_crs_and_values() {
        let crs = Crs::parse("IAU_2015:49910").unwrap();
        let values = [1.0, 2.0, 3.0, f64::NAN, 5.0, 6.0];
        let bytes = write(2, 3, 20.0, [1000.0, 2000.0], &values, Some(&crs)).unwrap();
        let g = import(
            FileFormat::Geotiff,
            &bytes,
            &ImportOptions::default(),
            10_000,
        )
        .unwrap();
        assert_eq!(
            (g.rows(), g.cols(), g.cell_size(), g.origin()),
            (2, 3, 20.0, [1000.0, 2000.0])
        );
        assert_eq!(g.crs().unwrap().code.as_deref(), Some("IAU_2015:49910"));
        assert_eq!(g.height(0, 0), Some(1.0));
        assert_eq!(g.height(1, 0), None);
        assert_eq!(g.height(1, 2), Some(6.0));
    }
}
