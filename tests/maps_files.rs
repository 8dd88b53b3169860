//! Maps at the file level: every GeoTIFF variant GDAL writes for DEMs reads as the
//! same heights and georeference; CRSs come out of GeoKeys; our transforms agree
//! with pyproj's (the reference points were computed by pyproj, see
//! tests/data/gis/README.md); degree DEMs become true metres.

mod gis_support;

use gis_support::{fixture, fixture_json};
use rover_planner::terrain::crs::Crs;
use rover_planner::terrain::io::{FileFormat, ImportErrorKind, ImportOptions, import};
use rover_planner::terrain::{Grid, Terrain};

const MAX: usize = 1 << 22;

fn read(name: &str) -> Grid {
    import(
        FileFormat::Geotiff,
        &fixture(name),
        &ImportOptions::default(),
        MAX,
    )
    .unwrap_or_else(|e| panic!("{name}: {e:?}"))
}

/// The window as rasterio read it: row 0 = south, f32.
fn reference() -> Vec<f32> {
    fixture("window.f32")
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
        .collect()
}

#[test]
fn every_gdal_variant_reads_as_the_reference_window() {
    let meta = fixture_json("window.json");
    let z = reference();
    let float = [
        "v_deflate_pred3_tiled.tif",
        "v_zstd_pred3_strip.tif",
        "v_packbits_strip.tif",
        "v_bigtiff_deflate.tif",
        "v_cog.tif",
        "v_float64_deflate_pred3.tif",
    ];
    let int16 = ["v_lzw_pred2_int16.tif", "v_zstd_pred2_tiled_int16.tif"];
    for name in float.iter().chain(int16.iter()) {
        let g = read(name);
        assert_eq!((g.rows(), g.cols(), g.cell_size()), (64, 64, 1.0), "{name}");
        assert!(
            (g.origin()[0] - meta["x0"].as_f64().unwrap()).abs() < 1e-6,
            "{name}"
        );
        assert!(
            (g.origin()[1] - meta["y0"].as_f64().unwrap()).abs() < 1e-6,
            "{name}"
        );
        let crs = g.crs().unwrap_or_else(|| panic!("{name} has no CRS"));
        assert_eq!(crs.epsg, Some(26915), "{name}");
        for (i, (&got, &want)) in g.heights().iter().zip(&z).enumerate() {
            // int16 files hold round(z * 10).
            let want = if int16.contains(name) {
                (f64::from(want) * 10.0).round()
            } else {
                f64::from(want)
            };
            assert_eq!(got, want, "{name}: cell {i}");
        }
    }
}

#[test]
fn nodata_marks_the_north_west_corner_and_no_heights_is_refused() {
    let g = read("v_nodata_minus9999.tif");
    assert_eq!(g.missing_count(), 16);
    // The file's top-left 4 x 4 pixels are our rows 60..63 (row 0 = south), cols 0..3.
    for r in 60..64 {
        for c in 0..4 {
            assert_eq!(g.height(r, c), None, "({r}, {c})");
        }
    }
    assert!(g.height(59, 0).is_some() && g.height(60, 4).is_some());
    let e = import(
        FileFormat::Geotiff,
        &fixture("v_all_nodata.tif"),
        &ImportOptions::default(),
        MAX,
    )
    .unwrap_err();
    assert_eq!(e.kind, ImportErrorKind::Invalid);
    assert!(e.error.message.contains("no valid height"), "{e:?}");
}

#[test]
fn our_utm_transform_matches_pyproj_to_1e_9_degrees() {
    let t = Crs::parse("EPSG:26915").unwrap().lonlat().unwrap();
    let pts = &fixture_json("reference_points.json")["utm15n"]["points"];
    let mut worst: f64 = 0.0;
    for p in pts.as_array().unwrap() {
        let f = |k: &str| p[k].as_f64().unwrap();
        let (lon, lat) = t.to_lonlat(f("x"), f("y")).unwrap();
        worst = worst
            .max((lon - f("lon")).abs())
            .max((lat - f("lat")).abs());
        let (x, y) = t.from_lonlat(f("lon"), f("lat")).unwrap();
        assert!(
            (x - f("x")).abs() < 1e-4 && (y - f("y")).abs() < 1e-4,
            "inverse at {p}"
        );
    }
    assert!(
        worst < 1e-9,
        "worst difference from pyproj {worst:e} degrees"
    );
}

#[test]
fn the_mars_dem_keeps_its_iau_crs_and_planetocentric_degrees_match_pyproj() {
    let g = read("mars_eqc.tif");
    let crs = g.crs().unwrap();
    assert_eq!(crs.code.as_deref(), Some("IAU_2015:49910"));
    assert_eq!((crs.body.as_str(), crs.units.as_str()), ("Mars", "metre"));
    assert_eq!((g.rows(), g.cols(), g.cell_size()), (100, 100, 20.0));
    assert_eq!(g.origin(), [1_000_010.0, 198_010.0]);
    let t = crs.lonlat().unwrap();
    for p in fixture_json("reference_points.json")["mars_eqc"]["points"]
        .as_array()
        .unwrap()
    {
        let f = |k: &str| p[k].as_f64().unwrap();
        let (lon, lat) = t.to_lonlat(f("x"), f("y")).unwrap();
        assert!(
            (lon - f("lon")).abs() < 1e-9 && (lat - f("lat")).abs() < 1e-9,
            "{p}"
        );
    }
}

/// Geodesic distance on WGS 84 (GeographicLib, independent of proj4rs).
fn geodesic(a: (f64, f64), b: (f64, f64)) -> f64 {
    use geographiclib_rs::{Geodesic, InverseGeodesic};
    let g = Geodesic::wgs84();
    let d: f64 = g.inverse(a.1, a.0, b.1, b.0);
    d
}

#[test]
fn geographiclib_agrees_with_pyproj_on_the_plane_segments() {
    // The oracle the next tests rely on, checked against a second one.
    for s in fixture_json("reference_points.json")["plane10"]["segments"]
        .as_array()
        .unwrap()
    {
        let p = |k: &str| (s[k][0].as_f64().unwrap(), s[k][1].as_f64().unwrap());
        let d = geodesic(p("from"), p("to"));
        assert!((d - s["distance_m"].as_f64().unwrap()).abs() < 1e-6, "{s}");
    }
}

#[test]
fn a_ten_degree_plane_in_epsg_4326_reads_ten_degrees_in_metres() {
    let g = read("plane10_4326.tif");
    let crs = g.crs().unwrap().clone();
    assert_eq!(crs.units, "metre");
    assert!(
        crs.proj.contains("+proj=tmerc") && crs.name.contains("WGS 84"),
        "{crs:?}"
    );
    // 1-arcsecond pixels at 60 N are ~15.5 m east-west: the cell is the smaller side.
    assert!((g.cell_size() - 15.47).abs() < 0.05, "{}", g.cell_size());
    let t = Terrain::new(g);
    let g = &t.grid;
    let mut inside = 0;
    let border = 4;
    for r in border..g.rows() - border {
        for c in border..g.cols() - border {
            let i = g.index(r, c);
            // Only cells whose whole 3 x 3 neighbourhood lies on the source.
            let full =
                (r - 1..=r + 1).all(|rr| (c - 1..=c + 1).all(|cc| g.height(rr, cc).is_some()));
            if !full {
                continue;
            }
            let s = t.layers.slope_deg(i);
            assert!((s - 10.0).abs() <= 0.2, "slope {s} at ({r}, {c})");
            inside += 1;
        }
    }
    assert!(inside > 100_000, "{inside} cells checked");
    // Ground distances: a cell's neighbours are cell_size apart on the ellipsoid.
    let ll = crs.lonlat().unwrap();
    let (r, c) = (g.rows() / 2, g.cols() / 2);
    let p = |r: usize, c: usize| {
        let (x, y) = g.xy(r, c);
        ll.to_lonlat(x, y).unwrap()
    };
    for (dr, dc) in [(0, 100), (100, 0), (70, 70)] {
        let d = geodesic(p(r, c), p(r + dr, c + dc));
        let want = g.cell_size() * ((dr * dr + dc * dc) as f64).sqrt();
        assert!((d / want - 1.0).abs() < 1e-4, "{d} vs {want}");
    }
}
