//! Orientation and round trips: one asymmetric terrain written in every format
//! (by writers independent of the readers) reads back as the identical grid, and
//! random grids survive every format exactly.

mod terrain_support;

use proptest::prelude::*;
use rover_planner::terrain::io::{self, Format, ImportOptions};
use rover_planner::terrain::{Grid, content_id, import, source};
use terrain_support::*;
use tiff::encoder::Compression;
use tiff::encoder::compression::DeflateLevel;
use tiff::tags::Predictor;

const MAX: usize = 1 << 20;

fn geometry(g: &Grid) -> ImportOptions {
    ImportOptions {
        rows: Some(g.rows()),
        cols: Some(g.cols()),
        cell_size: Some(g.cell_size()),
        x0: Some(g.origin()[0]),
        y0: Some(g.origin()[1]),
        ..ImportOptions::default()
    }
}

fn png_options(g: &Grid, z_scale: f64, z_offset: f64, nodata: u16) -> ImportOptions {
    ImportOptions {
        cell_size: Some(g.cell_size()),
        x0: Some(g.origin()[0]),
        y0: Some(g.origin()[1]),
        z_scale: Some(z_scale),
        z_offset: Some(z_offset),
        nodata: Some(f64::from(nodata)),
        ..ImportOptions::default()
    }
}

/// Every way this test suite can write `g`, with what the reader needs beside it.
fn encodings(g: &Grid) -> Vec<(&'static str, Format, Vec<u8>, ImportOptions)> {
    let none = ImportOptions::default;
    let deflate = || Compression::Deflate(DeflateLevel::Balanced);
    vec![
        ("json", Format::Json, to_json(g), none()),
        (
            "asc, corner convention",
            Format::Asc,
            to_asc_corner(g),
            none(),
        ),
        (
            "asc, library writer",
            Format::Asc,
            io::asc::write(
                g.rows(),
                g.cols(),
                g.cell_size(),
                g.origin(),
                g.heights(),
                -9999.0,
            )
            .into_bytes(),
            none(),
        ),
        ("raw f32", Format::F32, to_f32(g), geometry(g)),
        (
            "tiff f32",
            Format::GeoTiff,
            to_tiff_f32(g, Compression::Uncompressed, Predictor::None),
            none(),
        ),
        (
            "tiff f32 deflate",
            Format::GeoTiff,
            to_tiff_f32(g, deflate(), Predictor::None),
            none(),
        ),
        (
            "tiff f32 lzw",
            Format::GeoTiff,
            to_tiff_f32(g, Compression::Lzw, Predictor::None),
            none(),
        ),
        (
            "tiff f32 packbits",
            Format::GeoTiff,
            to_tiff_f32(g, Compression::Packbits, Predictor::None),
            none(),
        ),
        (
            "tiff f32 tiled",
            Format::GeoTiff,
            to_tiff_tiled_f32(g, 16),
            none(),
        ),
        (
            "tiff f64",
            Format::GeoTiff,
            to_tiff_f64(g, Compression::Uncompressed, Predictor::None),
            none(),
        ),
        (
            "tiff i16 lzw + horizontal predictor",
            Format::GeoTiff,
            to_tiff_i16(g, Compression::Lzw, Predictor::Horizontal),
            none(),
        ),
        (
            "tiff u16",
            Format::GeoTiff,
            to_tiff_u16(g, Compression::Uncompressed, Predictor::None),
            none(),
        ),
        (
            "tiff i32 deflate + horizontal predictor",
            Format::GeoTiff,
            to_tiff_i32(g, deflate(), Predictor::Horizontal),
            none(),
        ),
        (
            "png16",
            Format::Png16,
            to_png16(g, 0.25, 50.0, 0),
            png_options(g, 0.25, 50.0, 0),
        ),
    ]
}

#[test]
fn one_asymmetric_terrain_reads_back_identically_from_every_format() {
    // 21 x 37 with 16-pixel tiles: partial tiles on the right and bottom edges;
    // strips of 3 rows leave a short last strip. Dyadic geometry, so converting
    // between corner and centre conventions is exact.
    let g = asymmetric(21, 37, 0.5, [1000.25, -20.5]);
    let id = content_id(&g);
    for (name, format, bytes, options) in encodings(&g) {
        let got = import(format, &bytes, &options, MAX).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_same_grid(&g, &got, name);
        // The same terrain is the same stored terrain, whatever it came as.
        assert_eq!(content_id(&got), id, "{name}");
    }
    // By hand, so the helper cannot hide a shared mistake: the south-west cell is
    // the lowest corner, the north-east the highest, the bump one third up.
    assert_eq!(g.height(0, 0), Some(100.0));
    assert_eq!(g.height(20, 36), Some(100.0 + 60.0 + 36.0));
    assert_eq!(g.height(7, 24), Some(100.0 + 21.0 + 24.0 + 7.0));
}

/// Heights in quarter metres (exact in every format, PNG with z_scale 0.25), some
/// missing; geometry in dyadic fractions so the georeferencing arithmetic is exact.
fn arb_grid() -> impl Strategy<Value = Grid> {
    (2usize..14, 2usize..14, 1u32..40, -400i32..400, -400i32..400).prop_flat_map(
        |(rows, cols, cell8, x4, y4)| {
            proptest::collection::vec(proptest::option::weighted(0.9, -4000i32..4000), rows * cols)
                .prop_map(move |hs| {
                    let heights = hs
                        .into_iter()
                        .map(|h| h.map_or(f64::NAN, |q| f64::from(q) / 4.0))
                        .collect();
                    Grid::new(
                        rows,
                        cols,
                        f64::from(cell8) / 8.0,
                        [f64::from(x4) / 4.0, f64::from(y4) / 4.0],
                        heights,
                    )
                    .unwrap()
                })
        },
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn every_format_round_trips_exactly(g in arb_grid()) {
        let float_formats = encodings(&g)
            .into_iter()
            .filter(|(name, ..)| !name.contains("i16") && !name.contains("u16") && !name.contains("i32") && !name.contains("png"));
        for (name, format, bytes, options) in float_formats {
            let got = import(format, &bytes, &options, MAX).map_err(|e| TestCaseError::fail(format!("{name}: {e}")))?;
            assert_same_grid(&g, &got, name);
        }
        // PNG: grey = (z + 1000) * 4 stays within 0..=32000; 65535 marks missing.
        let png = to_png16(&g, 0.25, -1000.0, 65535);
        let got = import(Format::Png16, &png, &png_options(&g, 0.25, -1000.0, 65535), MAX).unwrap();
        assert_same_grid(&g, &got, "png16");
    }

    #[test]
    fn integer_geotiffs_round_trip_whole_metres(g in arb_grid()) {
        let z: Vec<f64> = g.heights().iter().map(|h| h.floor()).collect();
        let g = Grid::new(g.rows(), g.cols(), g.cell_size(), g.origin(), z).unwrap();
        // u16 cannot hold negative heights: lift them by 1000 m for it.
        let up = Grid::new(g.rows(), g.cols(), g.cell_size(), g.origin(),
            g.heights().iter().map(|h| h + 1000.0).collect()).unwrap();
        for (name, want, bytes) in [
            ("i16", &g, to_tiff_i16(&g, Compression::Lzw, Predictor::Horizontal)),
            ("i16 plain", &g, to_tiff_i16(&g, Compression::Uncompressed, Predictor::None)),
            ("u16", &up, to_tiff_u16(&up, Compression::Packbits, Predictor::None)),
            ("i32", &g, to_tiff_i32(&g, Compression::Deflate(DeflateLevel::Fast), Predictor::Horizontal)),
        ] {
            let got = import(Format::GeoTiff, &bytes, &ImportOptions::default(), MAX).unwrap();
            assert_same_grid(want, &got, name);
        }
    }

    #[test]
    fn asc_and_json_round_trip_arbitrary_f64_heights(
        rows in 1usize..8, cols in 1usize..8,
        seed in proptest::collection::vec(proptest::num::f64::NORMAL | proptest::num::f64::ZERO, 64),
    ) {
        // Any finite f64, at any magnitude, comes back bit for bit.
        let z: Vec<f64> = seed.iter().cycle().take(rows * cols).copied().collect();
        let g = Grid::new(rows, cols, 0.1, [0.3, -7.7], z).unwrap();
        let asc = io::asc::write(rows, cols, 0.1, [0.3, -7.7], g.heights(), -9999.0);
        let got = io::asc::read(asc.as_bytes(), MAX).unwrap();
        // Values equal to the nodata value would read as missing; none are here
        // unless the generator produced exactly -9999.
        if !g.heights().contains(&-9999.0) {
            assert_same_grid(&g, &got, "asc");
        }
        let got = source::read_json(&to_json(&g), MAX).unwrap();
        assert_same_grid(&g, &got, "json");
    }
}
