//! The real DEMs of `../shared/data/real` load with the dimensions, cell size,
//! origin and height range their SOURCE.md states, from every format given there,
//! and the formats agree with each other cell by cell.

mod terrain_support;

use rover_planner::terrain::io::{Format, ImportOptions};
use rover_planner::terrain::layers::Limits;
use rover_planner::terrain::{Grid, Layers, import};
use terrain_support::{assert_same_grid, real};

const MAX: usize = 1 << 24;

fn load(name: &str, format: Format, options: &ImportOptions) -> Grid {
    import(format, &real(name), options, MAX)
        .unwrap_or_else(|e| panic!("{name} does not load: {e}"))
}

/// The `.f32` files with their `.json` sidecar `{rows, cols, cell_size, x0?, y0?}`.
fn load_f32(stem: &str) -> Grid {
    let side: serde_json::Value =
        serde_json::from_slice(&real(&format!("{stem}.json"))).expect("a JSON sidecar");
    let options = ImportOptions {
        rows: side["rows"].as_u64().map(|v| v as usize),
        cols: side["cols"].as_u64().map(|v| v as usize),
        cell_size: side["cell_size"].as_f64(),
        x0: side["x0"].as_f64(),
        y0: side["y0"].as_f64(),
        ..ImportOptions::default()
    };
    load(&format!("{stem}.f32"), Format::F32, &options)
}

fn range(g: &Grid) -> (f64, f64) {
    g.heights()
        .iter()
        .filter(|z| !z.is_nan())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &z| {
            (lo.min(z), hi.max(z))
        })
}

fn near(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn lidar_loads_alike_from_all_five_files() {
    let tif = load("lidar_dem.tif", Format::GeoTiff, &ImportOptions::default());
    // SOURCE.md: 400 x 400 cells of 1 m; top-left corner E 429252.313,
    // N 5150885.425, so the south-west cell centre is half a metre in from
    // (429252.313, 5150885.425 - 400).
    assert_eq!((tif.rows(), tif.cols(), tif.cell_size()), (400, 400, 1.0));
    let [x0, y0] = tif.origin();
    assert!(near(x0, 429252.313 + 0.5, 1e-3), "x0 = {x0}");
    assert!(near(y0, 5150885.425 - 400.0 + 0.5, 1e-3), "y0 = {y0}");
    // Heights 379.659 ... 410.759 m; declared nodata, none present.
    let (lo, hi) = range(&tif);
    assert!(
        near(lo, 379.659, 5e-4) && near(hi, 410.759, 5e-4),
        "{lo} .. {hi}"
    );
    assert_eq!(tif.missing_count(), 0);
    // 99.7 % of cells at or under 30 degrees.
    let layers = Layers::compute(&tif);
    let share = layers.traversability(&tif, &Limits::default()).share;
    assert!(near(share, 0.997, 5e-4), "share at 30 degrees = {share}");

    // Tiled + DEFLATE + floating-point predictor, LZW + predictor, the ASCII grid
    // and the raw f32: the very same heights and geometry.
    for name in ["lidar_dem_tiled_deflate.tif", "lidar_dem_lzw.tif"] {
        let g = load(name, Format::GeoTiff, &ImportOptions::default());
        assert_same_grid(&tif, &g, name);
    }
    assert_same_grid(
        &tif,
        &load("lidar1m.asc", Format::Asc, &ImportOptions::default()),
        "lidar1m.asc",
    );
    let raw = load_f32("lidar1m");
    // The sidecar's origin is decimal text, the GeoTIFF's computed from its tie point.
    assert!(near(raw.origin()[0], x0, 1e-6) && near(raw.origin()[1], y0, 1e-6));
    assert_eq!(raw.heights().len(), tif.heights().len());
    for (a, b) in raw.heights().iter().zip(tif.heights()) {
        assert_eq!(a.to_bits(), b.to_bits());
    }
}

#[test]
fn jacksboro_loads_alike_from_asc_f32_int16_tiff_and_png() {
    let asc = load("jacksboro75m.asc", Format::Asc, &ImportOptions::default());
    // 423 rows x 400 cols of 75 m, heights 238.45 ... 1072.64 m.
    assert_eq!((asc.rows(), asc.cols(), asc.cell_size()), (423, 400, 75.0));
    assert_eq!(asc.origin(), [0.0, 0.0]);
    let (lo, hi) = range(&asc);
    assert!(
        near(lo, 238.45, 5e-3) && near(hi, 1072.64, 5e-3),
        "{lo} .. {hi}"
    );
    assert_same_grid(&asc, &load_f32("jacksboro75m"), "jacksboro75m.f32");

    // int16 GeoTIFF: whole metres 238 ... 1073, nodata -32768 in the 3 x 3
    // north-west corner cells, which are our last three rows, first three columns.
    let i16 = load(
        "jacksboro75m_int16.tif",
        Format::GeoTiff,
        &ImportOptions::default(),
    );
    assert_eq!((i16.rows(), i16.cols(), i16.cell_size()), (423, 400, 75.0));
    assert_eq!(range(&i16), (238.0, 1073.0));
    let missing: Vec<_> = (0..i16.len())
        .filter(|&i| i16.heights()[i].is_nan())
        .map(|i| i16.cell_of(i))
        .collect();
    let corner: Vec<_> = (420..423)
        .flat_map(|r| (0..3).map(move |c| (r, c)))
        .collect();
    assert_eq!(missing, corner);
    for (a, b) in asc.heights().iter().zip(i16.heights()) {
        assert!(b.is_nan() || (a - b).abs() <= 0.5, "{a} rounds to {b}?");
    }
    // Its tie point (-37.5, 31725) is the top-left corner of a PixelIsArea
    // raster: the south-west cell centre is (0, 31725 - 423 * 75 + 37.5). The
    // .asc puts that centre at y = 0: the two files disagree by half a cell in y,
    // and the GeoTIFF is read as its tags say.
    assert_eq!(i16.origin(), [0.0, 37.5]);

    // PNG: height = 200 + 0.02 * grey, north row first.
    let png_opts = ImportOptions {
        cell_size: Some(75.0),
        z_scale: Some(0.02),
        z_offset: Some(200.0),
        ..ImportOptions::default()
    };
    let png = load("jacksboro75m.png", Format::Png16, &png_opts);
    assert_eq!(
        (png.rows(), png.cols(), png.origin()),
        (423, 400, [0.0, 0.0])
    );
    // Half a grey level (0.01 m), plus the f32 rounding of the .asc values (the
    // PNG was quantised from the unrounded heights).
    for (a, b) in asc.heights().iter().zip(png.heights()) {
        assert!(
            (a - b).abs() <= 0.01 + 1e-4,
            "{a} vs {b}: more than half a grey level apart"
        );
    }
}
