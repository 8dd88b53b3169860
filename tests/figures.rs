//! The figures' text and furniture, checked from the outside: pixels where the
//! layout says labels go differ from the background, the colour bar's numbers
//! (read back from the SVG's `<text>`) bracket the terrain's heights as computed
//! here (and, for the real lidar DEM, as read from its raw f32 copy and stated in
//! SOURCE.md), and the slope-limit line and simulation panels appear exactly
//! when they should. Over HTTP: the SVG forms and their parameters. And the
//! CLI draws the same bytes with the font search paths pointed at nothing.

mod common;
mod terrain_support;

use common::{TestApp, spawn_app};
use rover_planner::render::panels::LIMIT;
use rover_planner::render::{Colour, Layout, MapOptions, Overlay, Rect, map_png, map_svg};
use rover_planner::rover::{SimulationSettings, simulate};
use rover_planner::terrain::{Grid, Terrain};
use serde_json::{Value, json};

const ROWS: usize = 90;
const COLS: usize = 120;
const CELL: f64 = 2.0;

fn height(x: f64, y: f64) -> f64 {
    250.0 + 18.0 * (x / 37.0).sin() + 11.0 * (y / 23.0).cos() + 0.05 * x
}

/// Hills on a 120 x 90 grid of 2 m cells, no CRS.
fn hills() -> Terrain {
    Terrain::new(Grid::from_fn(ROWS, COLS, CELL, [1000.0, 2000.0], height).unwrap())
}

/// The heights' range, computed here from the formula at the cell centres.
fn hills_range() -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for r in 0..ROWS {
        for c in 0..COLS {
            let z = height(1000.0 + c as f64 * CELL, 2000.0 + r as f64 * CELL);
            lo = lo.min(z);
            hi = hi.max(z);
        }
    }
    (lo, hi)
}

/// A diagonal path across the hills, with heights.
fn diagonal() -> Vec<[f64; 3]> {
    (0..60)
        .map(|i| {
            let x = 1010.0 + 3.5 * i as f64;
            let y = 2010.0 + 2.5 * i as f64;
            [x, y, height(x, y)]
        })
        .collect()
}

fn overlay(points: &[[f64; 3]]) -> Overlay<'_> {
    Overlay {
        points,
        waypoints: &[],
        start: [points[0][0], points[0][1]],
        goal: [points[points.len() - 1][0], points[points.len() - 1][1]],
        keep_out: &[],
        zones: &[],
        slope_limit: None,
        simulation: None,
    }
}

struct Img {
    w: usize,
    h: usize,
    rgb: Vec<u8>,
}

fn decode(bytes: &[u8]) -> Img {
    let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .unwrap();
    let mut rgb = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut rgb).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    Img {
        w: info.width as usize,
        h: info.height as usize,
        rgb,
    }
}

impl Img {
    fn at(&self, x: usize, y: usize) -> [u8; 3] {
        let i = (y * self.w + x) * 3;
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    /// Pixels of `r` satisfying `f`.
    fn count(&self, r: Rect, f: impl Fn([u8; 3]) -> bool) -> usize {
        assert!(r.right() <= self.w && r.bottom() <= self.h, "{r:?} outside");
        let mut n = 0;
        for y in r.y..r.bottom() {
            for x in r.x..r.right() {
                n += f(self.at(x, y)) as usize;
            }
        }
        n
    }

    /// Dark pixels (text is near-black on white) in `r`.
    fn ink(&self, r: Rect) -> usize {
        self.count(r, |p| p.iter().map(|&v| v as u32).sum::<u32>() < 3 * 150)
    }
}

fn overlaps(a: Rect, b: Rect) -> bool {
    a.x < b.right() && b.x < a.right() && a.y < b.bottom() && b.y < a.bottom()
}

/// (x, y, text) of every `<text>` element of an SVG document.
fn svg_texts(doc: &str) -> Vec<(f64, f64, String)> {
    let doc = roxmltree::Document::parse(doc).expect("the SVG is well-formed XML");
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| {
            let num = |a: &str| {
                n.attribute(a)
                    .and_then(|v| v.parse().ok())
                    .unwrap_or(f64::NAN)
            };
            (
                num("x"),
                num("y"),
                n.text().unwrap_or("").trim().to_string(),
            )
        })
        .collect()
}

/// The colour bar's numbers, bottom (lowest) first: the texts inside the bar's
/// label column, which must read upwards.
fn bar_numbers(doc: &str, l: &Layout) -> Vec<f64> {
    let r = l.bar_ticks;
    let mut ticks: Vec<(f64, f64)> = svg_texts(doc)
        .into_iter()
        .filter(|(x, y, _)| {
            *x >= r.x as f64 && *x < r.right() as f64 && *y >= r.y as f64 && *y < r.bottom() as f64
        })
        .map(|(_, y, t)| (y, t.parse::<f64>().unwrap_or_else(|_| panic!("{t:?}"))))
        .collect();
    ticks.sort_by(|a, b| b.0.total_cmp(&a.0));
    let values: Vec<f64> = ticks.iter().map(|t| t.1).collect();
    assert!(
        values.windows(2).all(|w| w[0] < w[1]),
        "the bar's numbers must grow upwards: {values:?}"
    );
    values
}

/// The first and last tick bracket `[lo, hi]`, each within one tick step.
fn assert_brackets(values: &[f64], lo: f64, hi: f64) {
    assert!(values.len() >= 3, "{values:?}");
    let step = values[1] - values[0];
    let (first, last) = (values[0], values[values.len() - 1]);
    assert!(first <= lo && lo - first < step, "{values:?} vs min {lo}");
    assert!(last >= hi && last - hi < step, "{values:?} vs max {hi}");
}

#[test]
fn text_is_drawn_where_the_layout_puts_labels() {
    let t = hills();
    let plain = decode(&map_png(&t, None, &MapOptions::default()));
    let l = Layout::new(ROWS, COLS, false);
    assert_eq!((plain.w, plain.h), (l.width, l.height));
    let mut regions = vec![
        ("title", l.title),
        ("x ticks", l.x_ticks),
        ("y ticks", l.y_ticks),
        ("bar ticks", l.bar_ticks),
        ("north arrow", l.arrow),
        ("scale bar", l.scale),
    ];
    for (k, c) in l.captions().into_iter().enumerate() {
        regions.push((["y caption", "x caption", "bar caption"][k], c));
    }
    for (name, r) in &regions {
        assert!(!overlaps(*r, l.map()), "{name} {r:?} lies on the map");
        let ink = plain.ink(*r);
        assert!(ink >= 20, "{name}: {ink} dark pixels in {r:?}");
    }
    // The gap between the title line and the map is background: the check above
    // can fail.
    let gap = Rect {
        x: l.map_x,
        y: l.title.bottom() + 1,
        w: l.map_w,
        h: l.map_y - l.title.bottom() - 2,
    };
    assert_eq!(plain.ink(gap), 0);

    // The result figure: the same regions, plus the legend and the profile, and a
    // different title (so the title's pixels come from its text).
    let pts = diagonal();
    let o = overlay(&pts);
    let result = decode(&map_png(&t, Some(&o), &MapOptions::default()));
    let lr = Layout::new(ROWS, COLS, true);
    assert_eq!((result.w, result.h), (lr.width, lr.height));
    for (name, r) in regions.iter().chain(&[
        ("legend", lr.legend.unwrap()),
        ("profile", lr.profile.unwrap()),
    ]) {
        assert!(result.ink(*r) >= 20, "result figure, {name}");
    }
    let mut changed = 0;
    for y in l.title.y..l.title.bottom() {
        for x in l.title.x..l.title.right() {
            changed += (plain.at(x, y) != result.at(x, y)) as usize;
        }
    }
    assert!(changed > 100, "the titles differ by {changed} pixels only");
}

#[test]
fn the_colour_bar_numbers_bracket_the_generated_heights() {
    let t = hills();
    let (lo, hi) = hills_range();
    let l = Layout::new(ROWS, COLS, false);
    let doc = map_svg(&t, None, &MapOptions::default());
    assert_brackets(&bar_numbers(&doc, &l), lo, hi);
    let texts: Vec<String> = svg_texts(&doc).into_iter().map(|t| t.2).collect();
    assert!(texts.iter().any(|t| t == "Elevation (m)"), "{texts:?}");
    assert!(texts.iter().any(|t| t == "x (m, local)"), "{texts:?}");
    // Another range moves the numbers: twice the relief.
    let steep = Terrain::new(
        Grid::from_fn(ROWS, COLS, CELL, [1000.0, 2000.0], |x, y| {
            2.0 * height(x, y)
        })
        .unwrap(),
    );
    let doc = map_svg(&steep, None, &MapOptions::default());
    assert_brackets(&bar_numbers(&doc, &l), 2.0 * lo, 2.0 * hi);

    // Slope colouring: degrees from 0 to 45; slope classes: 0 to 90 with the limit.
    let slope = MapOptions {
        colour: Colour::Slope,
        ..Default::default()
    };
    let doc = map_svg(&t, None, &slope);
    let v = bar_numbers(&doc, &l);
    assert_eq!((v[0], v[v.len() - 1]), (0.0, 45.0));
    assert!(svg_texts(&doc).iter().any(|t| t.2 == "Slope (°)"));
    let classes = MapOptions {
        max_slope_deg: Some(20.0),
        ..Default::default()
    };
    let doc = map_svg(&t, None, &classes);
    let v = bar_numbers(&doc, &l);
    assert_eq!((v[0], v[v.len() - 1]), (0.0, 90.0));
    assert!(
        svg_texts(&doc)
            .iter()
            .any(|t| t.2 == "Slope (°), limit 20°")
    );
}

#[tokio::test]
async fn the_colour_bar_numbers_bracket_the_lidar_dem() {
    // The heights from the raw f32 copy (row 0 south, little-endian), read here.
    let raw = terrain_support::real("lidar1m.f32");
    let (lo, hi) = raw
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64)
        .filter(|v| v.is_finite() && *v > -1e30)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    // SOURCE.md: heights 379.659 ... 410.759 m.
    assert!(
        (lo - 379.659).abs() < 1e-3 && (hi - 410.759).abs() < 1e-3,
        "{lo} {hi}"
    );

    let app = spawn_app().await;
    let res = app
        .client
        .post(app.url("/v1/terrains"))
        .header("content-type", "image/tiff")
        .body(terrain_support::real("lidar_dem.tif"))
        .send()
        .await
        .unwrap();
    assert!(res.status().is_success());
    let info: Value = res.json().await.unwrap();
    let id = info["id"].as_str().unwrap();
    let res = app.get(&format!("/v1/terrains/{id}/render.svg")).await;
    assert_eq!(res.status(), 200);
    assert_eq!(res.headers()["content-type"], "image/svg+xml");
    let doc = res.text().await.unwrap();
    let l = Layout::new(400, 400, false);
    assert_brackets(&bar_numbers(&doc, &l), lo, hi);
    let texts: Vec<String> = svg_texts(&doc).into_iter().map(|t| t.2).collect();
    assert!(
        texts
            .iter()
            .any(|t| t == "Easting (m), NAD83 / UTM zone 15N"),
        "{texts:?}"
    );
    // Northing tick labels are whole metres inside the DEM's span.
    let (s, n) = (5_150_885.425 - 400.0, 5_150_885.425);
    let northings: Vec<f64> = svg_texts(&doc)
        .into_iter()
        .filter(|(x, _, _)| *x < l.map_x as f64)
        .filter_map(|(_, _, t)| t.parse::<f64>().ok())
        .collect();
    assert!(northings.len() >= 3, "{northings:?}");
    assert!(
        northings.iter().all(|v| (s..=n).contains(v)),
        "{northings:?}"
    );
}

#[test]
fn the_slope_limit_line_is_drawn_exactly_when_there_is_a_limit() {
    let t = hills();
    let pts = diagonal();
    let l = Layout::new(ROWS, COLS, true);
    let profile = l.profile.unwrap();
    let limit_pixels = |o: &Overlay, opts: &MapOptions| {
        let img = decode(&map_png(&t, Some(o), opts));
        let whole = Rect {
            x: 0,
            y: 0,
            w: img.w,
            h: img.h,
        };
        (
            img.count(profile, |p| p == LIMIT),
            img.count(whole, |p| p == LIMIT),
        )
    };
    let none = overlay(&pts);
    assert_eq!(limit_pixels(&none, &MapOptions::default()), (0, 0));
    let with = Overlay {
        slope_limit: Some(20.0),
        ..none
    };
    let (inside, all) = limit_pixels(&with, &MapOptions::default());
    assert!(inside > 200, "{inside} limit pixels in the profile");
    assert_eq!(inside, all, "the limit colour is drawn outside the profile");
    // The map's class limit stands in when the job gives none.
    let classes = MapOptions {
        max_slope_deg: Some(25.0),
        ..Default::default()
    };
    assert!(limit_pixels(&none, &classes).0 > 200);
    let doc = map_svg(&t, Some(&with), &MapOptions::default());
    assert!(svg_texts(&doc).iter().any(|t| t.2 == "slope limit 20°"));
    let doc = map_svg(&t, Some(&none), &MapOptions::default());
    assert!(!doc.contains("slope limit"));
    // A terrain render has no profile at all.
    let plain = decode(&map_png(&t, None, &classes));
    assert_eq!(plain.h, Layout::new(ROWS, COLS, false).height);
    assert!(Layout::new(ROWS, COLS, false).profile.is_none());
}

#[test]
fn simulation_panels_appear_exactly_when_simulated() {
    let t = hills();
    let pts = diagonal();
    let run = simulate(&t, &pts, &SimulationSettings::default()).unwrap();
    assert!(run.samples.len() > 10);
    let without = overlay(&pts);
    let with = Overlay {
        simulation: Some(&run),
        ..without
    };
    let l = Layout::figure(ROWS, COLS, true, true);
    let img = decode(&map_png(&t, Some(&with), &MapOptions::default()));
    assert_eq!((img.w, img.h), (l.width, l.height));
    let traces = l.traces.unwrap();
    assert!(img.ink(traces) > 500, "the trace panels are empty");
    let plain = decode(&map_png(&t, Some(&without), &MapOptions::default()));
    let l0 = Layout::figure(ROWS, COLS, true, false);
    assert_eq!((plain.w, plain.h), (l0.width, l0.height));
    assert!(l0.traces.is_none() && plain.h < traces.y + traces.h);

    let count = |doc: &str, s: &str| svg_texts(doc).iter().filter(|t| t.2 == s).count();
    let doc = map_svg(&t, Some(&with), &MapOptions::default());
    assert_eq!(count(&doc, "Time (s)"), 4);
    for unit in ["Speed (m/s)", "Cross-track (m)", "Angle (°)", "Power (W)"] {
        assert_eq!(count(&doc, unit), 1, "{unit}");
    }
    let doc = map_svg(&t, Some(&without), &MapOptions::default());
    assert_eq!(count(&doc, "Time (s)"), 0);
}

/// A 48 x 48 grid of 1 m cells with a ridge, as a job's inline terrain.
fn grid() -> Value {
    let n = 48;
    let heights: Vec<f64> = (0..n * n)
        .map(|k| {
            let (r, c) = ((k / n) as f64, (k % n) as f64);
            0.04 * c + 0.03 * r + 2.0 * (-((c - 24.0).powi(2)) / 40.0).exp()
        })
        .collect();
    json!({"rows": n, "cols": n, "cell_size": 1.0, "heights": heights})
}

async fn finished(app: &TestApp, job: Value) -> String {
    let res = app.post_json("/v1/jobs", &job).await;
    assert_eq!(res.status().as_u16(), 202);
    let location = res.headers()["location"].to_str().unwrap().to_string();
    let view = app.wait_job(&location).await;
    assert_eq!(view["status"], "succeeded", "{view}");
    location
}

async fn get(app: &TestApp, path: &str) -> (u16, String, Vec<u8>) {
    let res = app.get(path).await;
    let status = res.status().as_u16();
    let ct = res
        .headers()
        .get("content-type")
        .map(|v| v.to_str().unwrap().to_string())
        .unwrap_or_default();
    (status, ct, res.bytes().await.unwrap().to_vec())
}

#[tokio::test]
async fn the_svg_forms_over_http() {
    let app = spawn_app().await;
    let keep_out = json!({"type": "Polygon",
        "coordinates": [[[20, 10], [28, 10], [28, 30], [20, 30], [20, 10]]]});
    let loc = finished(
        &app,
        json!({"terrain": grid(), "start": {"row": 2, "col": 2}, "goal": {"row": 45, "col": 45},
               "constraints": {"keep_out": [keep_out]}, "simulate": true}),
    )
    .await;
    let (status, ct, svg) = get(&app, &format!("{loc}/result?format=svg")).await;
    assert_eq!((status, ct.as_str()), (200, "image/svg+xml"));
    let (_, ct2, again) = get(&app, &format!("{loc}/result.svg")).await;
    assert_eq!((ct2.as_str(), &again), ("image/svg+xml", &svg));
    let doc = String::from_utf8(svg).unwrap();
    let texts: Vec<String> = svg_texts(&doc).into_iter().map(|t| t.2).collect();
    for want in [
        "keep-out",
        "start",
        "goal",
        "path",
        "Time (s)",
        "slope limit 30°",
    ] {
        assert!(texts.iter().any(|t| t == want), "{want} missing: {texts:?}");
    }
    assert!(!texts.iter().any(|t| t == "penalty zone"));
    // The PNG is the same figure: its size is the simulated layout's.
    let (_, _, png) = get(&app, &format!("{loc}/result?format=png")).await;
    let img = decode(&png);
    let l = Layout::figure(48, 48, true, true);
    assert_eq!((img.w, img.h), (l.width, l.height));

    // colour=slope changes the bar's caption; a bad value is a 422 naming it.
    let (_, _, slope) = get(&app, &format!("{loc}/result.svg?colour=slope")).await;
    let has = |doc: Vec<u8>, want: &str| {
        svg_texts(&String::from_utf8(doc).unwrap())
            .iter()
            .any(|t| t.2 == want)
    };
    assert!(has(slope, "Slope (°)"));
    let (status, _, body) = get(&app, &format!("{loc}/result?format=svg&colour=hue")).await;
    assert_eq!(status, 422);
    let p: Value = serde_json::from_slice(&body).unwrap();
    assert_eq!(p["errors"][0]["field"], "colour", "{p}");

    // A stored terrain's SVG, and its parameters checked the same way.
    let res = app.post_json("/v1/terrains", &grid()).await;
    let id = res.json::<Value>().await.unwrap()["id"]
        .as_str()
        .unwrap()
        .to_string();
    let (status, ct, body) = get(&app, &format!("/v1/terrains/{id}/render.svg")).await;
    assert_eq!((status, ct.as_str()), (200, "image/svg+xml"));
    assert!(has(body, "Elevation (m)"));
    for bad in ["max_slope_deg=91", "colour=grey"] {
        let (status, _, _) = get(&app, &format!("/v1/terrains/{id}/render.svg?{bad}")).await;
        assert_eq!(status, 422, "{bad}");
    }

    // A reachability job's cost map in SVG: its colour bar in the model's unit.
    let reach = finished(
        &app,
        json!({"terrain": grid(), "task": "reachability", "start": {"row": 5, "col": 5},
               "isochrones": [10, 25]}),
    )
    .await;
    let (status, ct, body) = get(&app, &format!("{reach}/result.svg")).await;
    assert_eq!((status, ct.as_str()), (200, "image/svg+xml"));
    let doc = String::from_utf8(body).unwrap();
    let texts: Vec<String> = svg_texts(&doc).into_iter().map(|t| t.2).collect();
    assert!(texts.iter().any(|t| t == "Cost to reach (m)"), "{texts:?}");
    assert!(
        texts.iter().any(|t| t == "isochrones at 10, 25 m"),
        "{texts:?}"
    );
}

#[test]
fn the_figures_do_not_depend_on_the_machines_fonts() {
    // The same map rendered by the CLI with the usual environment and with every
    // place a font library looks for fonts pointed at nothing: the same bytes.
    let bin = env!("CARGO_BIN_EXE_rover-planner");
    let dir = tempfile::tempdir().unwrap();
    let terrain = dir.path().join("t.json");
    std::fs::write(&terrain, grid().to_string()).unwrap();
    let render = |out: &str, bare: bool| {
        let mut cmd = std::process::Command::new(bin);
        cmd.args(["terrain", "render", "--terrain"])
            .arg(&terrain)
            .arg("--out")
            .arg(dir.path().join(out));
        if bare {
            let none = dir.path().join("no-fonts");
            cmd.env("FONTCONFIG_FILE", &none)
                .env("FONTCONFIG_PATH", &none)
                .env("XDG_DATA_DIRS", &none)
                .env("XDG_DATA_HOME", &none)
                .env("HOME", &none);
        }
        let st = cmd.status().unwrap();
        assert!(st.success());
        std::fs::read(dir.path().join(out)).unwrap()
    };
    let usual = render("a.png", false);
    let bare = render("b.png", true);
    assert_eq!(usual, bare);
    let img = decode(&bare);
    let l = Layout::new(48, 48, false);
    assert!(
        img.ink(l.bar_ticks) >= 20,
        "no colour bar numbers without system fonts"
    );
}
