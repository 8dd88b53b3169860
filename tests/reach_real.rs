//! A reachability job on the real 1 m LiDAR DEM (NAD83 / UTM 15N): its GeoTIFF
//! carries the DEM's CRS and georeference as GDAL reads them, its isochrones come
//! in WGS 84 lon/lat around the site, and the path to a point given in lon/lat
//! ends at the cell the lon/lat names with the raster's cost there.

mod common;
mod gis_support;
mod terrain_support;

use common::spawn_app;
use gis_support::{fixture_json, python_gis, run_py};
use serde_json::{Value, json};

#[tokio::test]
async fn a_reachability_raster_on_the_real_dem_keeps_its_crs() {
    let app = spawn_app().await;
    let res = app
        .client
        .post(app.url("/v1/terrains"))
        .header("content-type", "image/tiff")
        .body(terrain_support::real("lidar_dem.tif"))
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), 201);
    let info: Value = res.json().await.unwrap();
    let id = info["id"].as_str().unwrap();
    let pts = fixture_json("reference_points.json")["utm15n"]["points"].clone();
    let (sw, ne) = (&pts[2], &pts[1]);
    let job = json!({"terrain": {"id": id}, "task": "reachability",
                     "start": {"lon": sw["lon"], "lat": sw["lat"]},
                     "constraints": {"max_slope_deg": 45}, "isochrones": [100, 300]});
    let res = app.post_json("/v1/jobs", &job).await;
    assert_eq!(res.status(), 202, "{}", res.text().await.unwrap());
    let loc = res.headers()["location"].to_str().unwrap().to_string();
    let v = app.wait_job(&loc).await;
    assert_eq!(v["status"], "succeeded", "{v}");
    let r = &v["result"]["reachability"];
    assert_eq!(
        (r["rows"].as_u64(), r["cols"].as_u64()),
        (Some(400), Some(400))
    );
    assert_eq!(v["result"]["crs"]["epsg"], 26915);

    let f32s: Vec<f32> = app
        .get(&format!("{loc}/result?format=f32"))
        .await
        .bytes()
        .await
        .unwrap()
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
        .collect();
    // The path to the NE corner named in lon/lat, with the raster's cost there.
    let path: Value = app
        .get(&format!("{loc}/path?lon={}&lat={}", ne["lon"], ne["lat"]))
        .await
        .json()
        .await
        .unwrap();
    let last = path["path"]["cells"]
        .as_array()
        .unwrap()
        .last()
        .unwrap()
        .clone();
    let (row, col) = (
        last[0].as_u64().unwrap() as usize,
        last[1].as_u64().unwrap() as usize,
    );
    assert_eq!((row, col), (399, 399), "{}", path["goal"]);
    let c = path["path"]["cost"].as_f64().unwrap();
    let f = f64::from(f32s[row * 400 + col]);
    assert!((c - f).abs() <= 1e-6 * c, "path {c} vs raster {f}");
    // Isochrones in WGS 84 around the site (-93.92 E, 46.50 N).
    let fc: Value = app
        .get(&format!("{loc}/result?format=geojson"))
        .await
        .json()
        .await
        .unwrap();
    let first = &fc["features"][0]["geometry"]["coordinates"][0][0][0];
    let (lon, lat) = (first[0].as_f64().unwrap(), first[1].as_f64().unwrap());
    assert!(
        (lon + 93.92).abs() < 0.02 && (lat - 46.50).abs() < 0.02,
        "{lon}, {lat}"
    );
    // GDAL reads the GeoTIFF with the DEM's CRS, transform and shape.
    let tif = app
        .get(&format!("{loc}/result?format=geotiff"))
        .await
        .bytes()
        .await
        .unwrap();
    if python_gis() {
        let ours = std::env::temp_dir().join(format!("rover-reach-{}.tif", std::process::id()));
        std::fs::write(&ours, &tif).unwrap();
        let source = terrain_support::real_dir().join("lidar_dem.tif");
        run_py("same_georef.py", &[ours.as_path(), source.as_path()]);
        let _ = std::fs::remove_file(&ours);
    }
}
