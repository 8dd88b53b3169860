//! Maps through the API: the real UTM DEM's CRS, lon/lat endpoints, RFC 7946
//! GeoJSON checked against pyproj, GPX and KML, the EPSG:4326 plane's path length
//! against GeographicLib's geodesic, the Mars DEM across a restart, and layers as
//! GeoTIFFs that GDAL reads with the source's transform and CRS.

mod common;
mod gis_support;
mod terrain_support;

use common::{TestApp, spawn_app, spawn_app_with};
use gis_support::{fixture, fixture_json, python_gis, run_py};
use rover_planner::config::Settings;
use serde_json::{Value, json};

async fn upload(app: &TestApp, bytes: Vec<u8>, query: &str) -> (u16, Value) {
    let res = app
        .client
        .post(app.url(&format!("/v1/terrains{query}")))
        .header("content-type", "image/tiff")
        .body(bytes)
        .send()
        .await
        .unwrap();
    let status = res.status().as_u16();
    (status, res.json().await.unwrap())
}

async fn plan(app: &TestApp, job: Value) -> Value {
    let res = app.post_json("/v1/plan", &job).await;
    let status = res.status().as_u16();
    let v: Value = res.json().await.unwrap();
    assert_eq!(status, 200, "{v}");
    assert_eq!(v["status"], "succeeded", "{v}");
    v
}

async fn result(app: &TestApp, id: &str, query: &str) -> (u16, String) {
    let res = app.get(&format!("/v1/jobs/{id}/result?{query}")).await;
    (res.status().as_u16(), res.text().await.unwrap())
}

fn temp(name: &str, bytes: &[u8]) -> std::path::PathBuf {
    let p = std::env::temp_dir().join(format!("rover-maps-{}-{name}", std::process::id()));
    std::fs::write(&p, bytes).unwrap();
    p
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

#[tokio::test]
async fn the_real_utm_dem_speaks_lon_lat() {
    let app = spawn_app().await;
    let (status, info) = upload(&app, terrain_support::real("lidar_dem.tif"), "").await;
    assert_eq!(status, 201, "{info}");
    assert_eq!(info["crs"]["epsg"], 26915);
    assert_eq!(info["crs"]["name"], "NAD83 / UTM zone 15N");
    assert_eq!(info["crs"]["units"], "metre");
    assert!(info["crs"]["wkt"].as_str().unwrap().starts_with("PROJCS["));
    let id = info["id"].as_str().unwrap().to_string();

    // pyproj's lon/lat of the SW and NE corner cell centres (reference_points.json).
    let pts = fixture_json("reference_points.json")["utm15n"]["points"].clone();
    let (sw, ne) = (&pts[2], &pts[1]);
    let ll = |p: &Value| json!({"lon": p["lon"], "lat": p["lat"]});
    let xy = |p: &Value| json!({"x": p["x"], "y": p["y"]});
    let job = |a: Value, b: Value| {
        json!({"terrain": {"id": id}, "start": a, "goal": b,
               "planner": {"algorithm": "astar"}, "constraints": {"max_slope_deg": 45}})
    };
    let by_ll = plan(&app, job(ll(sw), ll(ne))).await;
    let by_xy = plan(&app, job(xy(sw), xy(ne))).await;
    let r = &by_ll["result"];
    assert_eq!(r["path"]["cells"], by_xy["result"]["path"]["cells"]);
    assert_eq!(r["path"]["cost"], by_xy["result"]["path"]["cost"]);
    assert_eq!(
        (&r["start"]["row"], &r["start"]["col"]),
        (&json!(0), &json!(0))
    );
    assert_eq!(
        (&r["goal"]["row"], &r["goal"]["col"]),
        (&json!(399), &json!(399))
    );
    // Endpoints echo every form, and their lon/lat is pyproj's to 1e-7 degrees.
    for (e, p) in [(&r["start"], sw), (&r["goal"], ne)] {
        assert!((f(&e["x"]) - f(&p["x"])).abs() < 1e-6);
        assert!((f(&e["lon"]) - f(&p["lon"])).abs() < 1e-7, "{e} {p}");
        assert!((f(&e["lat"]) - f(&p["lat"])).abs() < 1e-7, "{e} {p}");
    }
    // A via point in lon/lat too: the leg ends at the centre cell, echoed in lon/lat.
    let centre = &pts[4];
    let mut with_via = job(ll(sw), ll(ne));
    with_via["via"] = json!([ll(centre)]);
    let v = plan(&app, with_via).await;
    let to = &v["result"]["legs"][0]["to"];
    assert!(
        (f(&to["x"]) - f(&centre["x"])).abs() <= 0.5,
        "{to} {centre}"
    );
    assert!(
        (f(&to["lon"]) - f(&centre["lon"])).abs() < 1e-5,
        "{to} {centre}"
    );
    let jid = by_ll["id"].as_str().unwrap();

    // RFC 7946: WGS 84 lon/lat, no crs member; the endpoints agree with pyproj.
    let (status, text) = result(&app, jid, "format=geojson").await;
    assert_eq!(status, 200, "{text}");
    let fc: Value = serde_json::from_str(&text).unwrap();
    assert!(fc.get("crs").is_none());
    let line = fc["features"][0]["geometry"]["coordinates"]
        .as_array()
        .unwrap();
    let points = r["path"]["points"].as_array().unwrap();
    assert_eq!(line.len(), points.len());
    for (i, p) in [(0, sw), (line.len() - 1, ne)] {
        assert!((f(&line[i][0]) - f(&p["lon"])).abs() < 1e-7);
        assert!((f(&line[i][1]) - f(&p["lat"])).abs() < 1e-7);
    }
    // crs=native: terrain coordinates with the GDAL-style crs member.
    let (_, native) = result(&app, jid, "format=geojson&crs=native").await;
    let native: Value = serde_json::from_str(&native).unwrap();
    assert_eq!(
        native["crs"],
        json!({"type": "name", "properties": {"name": "urn:ogc:def:crs:EPSG::26915"}})
    );
    assert_eq!(
        native["features"][0]["geometry"]["coordinates"][0][0],
        points[0][0]
    );
    let (status, bad) = result(&app, jid, "format=geojson&crs=wgs84").await;
    assert_eq!(status, 422, "{bad}");
    assert!(bad.contains("\"crs\""), "{bad}");

    // GPX and KML, read back by their georust readers.
    let (status, gpx_text) = result(&app, jid, "format=gpx").await;
    assert_eq!(status, 200, "{gpx_text}");
    let g = gpx::read(gpx_text.as_bytes()).expect("GPX parses");
    let track = &g.tracks[0].segments[0].points;
    assert_eq!(track.len(), points.len());
    let first = track[0].point();
    assert!((first.x() - f(&sw["lon"])).abs() < 1e-7 && (first.y() - f(&sw["lat"])).abs() < 1e-7);
    assert_eq!(g.waypoints.len(), 2);
    let (status, kml_text) = result(&app, jid, "format=kml").await;
    assert_eq!(status, 200, "{kml_text}");
    assert!(
        kml_text.contains(r#"<kml xmlns="http://www.opengis.net/kml/2.2">"#),
        "{kml_text}"
    );
    let k: kml::Kml = kml_text.parse().expect("KML parses");
    assert!(format!("{k:?}").contains("LineString"));

    // The whole line against pyproj, vertex by vertex (and read by a GIS library).
    if python_gis() {
        let xy: Vec<Value> = points.iter().map(|p| json!([p[0], p[1]])).collect();
        let gj = temp("utm.geojson", text.as_bytes());
        let pj = temp("utm-xy.json", json!(xy).to_string().as_bytes());
        let out = run_py(
            "geojson_lonlat.py",
            &[
                gj.as_path(),
                std::path::Path::new("EPSG:26915"),
                pj.as_path(),
            ],
        );
        eprintln!("{out}");
        eprintln!("{}", run_py("read_geojson.py", &[gj.as_path()]));
        // GDAL's GPX and KML drivers read the tracks too, in WGS 84.
        for (name, text) in [("utm.gpx", &gpx_text), ("utm.kml", &kml_text)] {
            let out = run_py("read_geojson.py", &[temp(name, text.as_bytes()).as_path()]);
            assert!(out.contains("crs: EPSG:4326"), "{name}: {out}");
            eprintln!("{out}");
        }
    }
}

#[tokio::test]
async fn layers_come_back_as_geotiffs_with_the_source_georeference() {
    let app = spawn_app().await;
    for (name, bytes) in [
        ("lidar_dem.tif", terrain_support::real("lidar_dem.tif")),
        ("mars_eqc.tif", fixture("mars_eqc.tif")),
    ] {
        let (status, info) = upload(&app, bytes, "").await;
        assert_eq!(status, 201, "{info}");
        let id = info["id"].as_str().unwrap();
        let res = app
            .get(&format!("/v1/terrains/{id}/layers/slope?format=geotiff"))
            .await;
        assert_eq!(res.status().as_u16(), 200);
        assert!(
            res.headers()["content-type"]
                .to_str()
                .unwrap()
                .starts_with("image/tiff")
        );
        let tif = res.bytes().await.unwrap().to_vec();
        // Our own reader sees the same geometry and CRS ...
        let g = rover_planner::terrain::io::import(
            rover_planner::terrain::FileFormat::Geotiff,
            &tif,
            &Default::default(),
            1 << 22,
        )
        .unwrap();
        assert_eq!(g.origin()[0], f(&info["origin"][0]), "{name}");
        assert_eq!(g.origin()[1], f(&info["origin"][1]), "{name}");
        assert_eq!(
            g.crs().unwrap().epsg,
            info["crs"]["epsg"].as_u64().map(|e| e as u32)
        );
        assert_eq!(
            g.crs().unwrap().code.as_deref(),
            info["crs"]["code"].as_str()
        );
        // ... and so does GDAL, compared with the file as uploaded.
        if python_gis() {
            let ours = temp(&format!("slope-{name}"), &tif);
            let source = if name == "lidar_dem.tif" {
                terrain_support::real_dir().join(name)
            } else {
                gis_support::gis_dir().join(name)
            };
            run_py("same_georef.py", &[ours.as_path(), source.as_path()]);
        }
    }
    // The map PNG's world file: six numbers, square pixels over the terrain.
    let (_, info) = upload(&app, terrain_support::real("lidar_dem.tif"), "").await;
    let id = info["id"].as_str().unwrap();
    let pgw = app
        .get(&format!("/v1/terrains/{id}/render.pgw"))
        .await
        .text()
        .await
        .unwrap();
    let w: Vec<f64> = pgw.lines().map(|l| l.parse().unwrap()).collect();
    assert_eq!(w.len(), 6, "{pgw}");
    assert!(
        w[0] > 0.0 && (w[0] + w[3]).abs() < 1e-12 && w[1] == 0.0 && w[2] == 0.0,
        "{pgw}"
    );
    // The top-left pixel lies up and to the left of the DEM's north-west corner.
    assert!(w[4] < 429_252.313 && w[5] > 5_150_885.425, "{pgw}");
    if python_gis() {
        let dir = std::env::temp_dir().join(format!("rover-maps-pgw-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let png = app
            .get(&format!("/v1/terrains/{id}/render.png"))
            .await
            .bytes()
            .await
            .unwrap();
        std::fs::write(dir.join("map.png"), &png).unwrap();
        std::fs::write(dir.join("map.pgw"), &pgw).unwrap();
        // GDAL picks the world file up beside the PNG.
        let out = std::process::Command::new("python3")
            .args([
                "-c",
                "import rasterio,sys; print(tuple(rasterio.open(sys.argv[1]).transform)[:6])",
            ])
            .arg(dir.join("map.png"))
            .output()
            .unwrap();
        let t = String::from_utf8_lossy(&out.stdout);
        assert!(
            t.contains(&format!("{:?}", w[0])),
            "GDAL read {t} from {pgw}"
        );
    }
    let res = app
        .get("/v1/terrains/t-000000000000000000000000/layers/normals?format=geotiff")
        .await;
    assert_eq!(res.status().as_u16(), 422, "normals cannot be one band");
}

#[tokio::test]
async fn a_degree_dem_plans_in_metres_and_its_length_is_geodesic() {
    let app = spawn_app().await;
    let (status, info) = upload(&app, fixture("plane10_4326.tif"), "").await;
    assert_eq!(status, 201, "{info}");
    assert_eq!(info["crs"]["units"], "metre");
    assert!(
        info["crs"]["proj"]
            .as_str()
            .unwrap()
            .contains("+proj=tmerc")
    );
    let id = info["id"].as_str().unwrap();
    // Slope layer: 10 +- 0.2 degrees wherever the whole neighbourhood is on the source.
    let res = app.get(&format!("/v1/terrains/{id}/layers/slope")).await;
    let slope: Vec<f32> = res
        .bytes()
        .await
        .unwrap()
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
        .collect();
    let finite: Vec<f32> = slope.iter().copied().filter(|s| s.is_finite()).collect();
    assert!(finite.len() > 100_000);
    let (rows, cols) = (
        info["rows"].as_u64().unwrap() as usize,
        info["cols"].as_u64().unwrap() as usize,
    );
    let (mut checked, mut lo, mut hi) = (0, f32::MAX, f32::MIN);
    for r in 5..rows - 5 {
        for c in 5..cols - 5 {
            let near = (r - 2..=r + 2)
                .all(|rr| (c - 2..=c + 2).all(|cc| slope[rr * cols + cc].is_finite()));
            if near {
                let s = slope[r * cols + c];
                assert!((s - 10.0).abs() <= 0.2, "slope {s} at ({r}, {c})");
                checked += 1;
                (lo, hi) = (lo.min(s), hi.max(s));
            }
        }
    }
    assert!(checked > 90_000, "{checked}");
    eprintln!("plane slope over {checked} cells: {lo} .. {hi} degrees");
    // A diagonal path between two lon/lat points inside the plane.
    let job = json!({"terrain": {"id": id},
        "start": {"lon": 10.01, "lat": 60.01}, "goal": {"lon": 10.055, "lat": 60.055},
        "planner": {"algorithm": "astar", "smoothing": "any-angle"}, "constraints": {"max_slope_deg": 30}});
    let v = plan(&app, job).await;
    let (_, text) = result(&app, v["id"].as_str().unwrap(), "format=geojson").await;
    let fc: Value = serde_json::from_str(&text).unwrap();
    let line = fc["features"][0]["geometry"]["coordinates"]
        .as_array()
        .unwrap();
    use geographiclib_rs::{Geodesic, InverseGeodesic};
    let geod = Geodesic::wgs84();
    let geodesic: f64 = line
        .windows(2)
        .map(|w| -> f64 { geod.inverse(f(&w[0][1]), f(&w[0][0]), f(&w[1][1]), f(&w[1][0])) })
        .sum();
    let reported = f(&v["result"]["path"]["length_m"]);
    assert!(geodesic > 5_000.0, "{geodesic}");
    assert!(
        (reported / geodesic - 1.0).abs() < 0.005,
        "reported {reported} m, geodesic {geodesic} m"
    );
    eprintln!(
        "plane path: reported {reported} m, geodesic {geodesic} m, ratio - 1 = {:e}",
        reported / geodesic - 1.0
    );
    // The start echoes the requested lon/lat to within half a cell.
    let s = &v["result"]["start"];
    let d: f64 = geod.inverse(60.01, 10.01, f(&s["lat"]), f(&s["lon"]));
    assert!(d < 0.75 * f(&info["cell_size"]), "{d} m");
}

#[tokio::test]
async fn the_mars_dem_keeps_its_crs_across_a_restart_and_in_geojson() {
    let settings = Settings::for_tests();
    let app = spawn_app_with(settings.clone()).await;
    let (status, info) = upload(&app, fixture("mars_eqc.tif"), "").await;
    assert_eq!(status, 201, "{info}");
    assert_eq!(info["crs"]["code"], "IAU_2015:49910");
    assert_eq!(info["crs"]["body"], "Mars");
    let id = info["id"].as_str().unwrap().to_string();
    let again = spawn_app_with(settings).await;
    let back: Value = again
        .get(&format!("/v1/terrains/{id}"))
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(back["crs"], info["crs"]);
    // Planetocentric lon/lat endpoints (pyproj's, reference_points.json).
    let pts = fixture_json("reference_points.json")["mars_eqc"]["points"].clone();
    let job = json!({"terrain": {"id": id},
        "start": {"lon": pts[2]["lon"], "lat": pts[2]["lat"]},
        "goal": {"lon": pts[1]["lon"], "lat": pts[1]["lat"]}});
    let v = plan(&again, job).await;
    let r = &v["result"];
    assert_eq!(
        (&r["start"]["row"], &r["start"]["col"]),
        (&json!(0), &json!(0))
    );
    assert_eq!(
        (&r["goal"]["row"], &r["goal"]["col"]),
        (&json!(99), &json!(99))
    );
    // Metres: the diagonal of 99 x 99 cells of 20 m, give or take the bowl's detours.
    let len = f(&r["path"]["length_m"]);
    assert!((2800.0..3200.0).contains(&len), "{len}");
    let jid = v["id"].as_str().unwrap();
    let (_, text) = result(&again, jid, "format=geojson").await;
    let fc: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(
        fc["crs"]["properties"]["name"],
        "urn:ogc:def:crs:IAU_2015::49910"
    );
    assert_eq!(
        fc["features"][0]["geometry"]["coordinates"][0][0],
        r["path"]["points"][0][0]
    );
    let (status, gpx) = result(&again, jid, "format=gpx").await;
    assert_eq!(status, 422, "{gpx}");
    assert!(gpx.contains("Mars"), "{gpx}");
}

#[tokio::test]
async fn explicit_crs_local_terrains_and_bad_input() {
    let app = spawn_app().await;
    // An ESRI ASCII grid says nothing of its CRS; the query does.
    let asc = terrain_support::real("lidar1m.asc");
    let res = app
        .client
        .post(app.url("/v1/terrains?crs=EPSG:26915"))
        .header("content-type", "text/plain")
        .body(asc.clone())
        .send()
        .await
        .unwrap();
    let info: Value = res.json().await.unwrap();
    assert_eq!(info["crs"]["epsg"], 26915, "{info}");
    let res = app
        .client
        .post(app.url("/v1/terrains?crs=EPSG:0"))
        .header("content-type", "text/plain")
        .body(asc)
        .send()
        .await
        .unwrap();
    assert_eq!(res.status().as_u16(), 422);
    let p: Value = res.json().await.unwrap();
    assert_eq!(p["errors"][0]["field"], "crs", "{p}");
    // A JSON grid in degrees is resampled onto metres.
    let heights: Vec<f64> = (0..400).map(|i| (i / 20) as f64).collect();
    let res = app
        .post_json(
            "/v1/terrains",
            &json!({"rows": 20, "cols": 20, "cell_size": 0.0001, "origin": [10.0, 60.0],
                    "heights": heights, "crs": "EPSG:4326"}),
        )
        .await;
    let info: Value = res.json().await.unwrap();
    assert_eq!(info["crs"]["units"], "metre", "{info}");
    assert!(
        f(&info["cell_size"]) > 5.0 && f(&info["cell_size"]) < 6.0,
        "{info}"
    );
    // A terrain with no CRS: lon/lat is refused naming the field, GeoJSON stays local.
    let job = json!({"terrain": {"generator": "plane", "rows": 20, "cols": 20},
                     "start": {"lon": 10.0, "lat": 60.0}});
    let res = app.post_json("/v1/plan", &job).await;
    assert_eq!(res.status().as_u16(), 422);
    let p: Value = res.json().await.unwrap();
    assert_eq!(p["errors"][0]["field"], "start", "{p}");
    assert!(
        p["errors"][0]["message"]
            .as_str()
            .unwrap()
            .contains("no CRS"),
        "{p}"
    );
    let v = plan(
        &app,
        json!({"terrain": {"generator": "plane", "rows": 20, "cols": 20}}),
    )
    .await;
    let jid = v["id"].as_str().unwrap();
    let (_, text) = result(&app, jid, "format=geojson").await;
    assert!(text.contains("the terrain has no CRS"), "{text}");
    assert!(v["result"]["start"].get("lon").is_none());
    let (status, gpx) = result(&app, jid, "format=gpx").await;
    assert_eq!(status, 422, "{gpx}");
    // lon/lat mixed with x/y is refused.
    let res = app
        .post_json(
            "/v1/plan",
            &json!({"terrain": {"generator": "plane"}, "goal": {"lon": 1.0, "lat": 2.0, "x": 3.0}}),
        )
        .await;
    assert_eq!(res.status().as_u16(), 422);
    // A GeoTIFF whose every cell is nodata is refused, not stored.
    let (status, p) = upload(&app, fixture("v_all_nodata.tif"), "").await;
    assert_eq!(status, 422, "{p}");
    assert!(
        p["detail"]
            .as_str()
            .unwrap_or("")
            .contains("no valid height")
            || p.to_string().contains("no valid height"),
        "{p}"
    );
}
