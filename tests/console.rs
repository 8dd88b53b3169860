//! The operator console at `/`: the page and every asset it loads are served with
//! their media type and a self-only Content-Security-Policy, load without an API
//! key on a server that has keys, and name nothing off-site. (What the page does in
//! a browser is `tests/browser/`.)

mod common;

use common::{TestApp, spawn_app, spawn_app_with};
use rover_planner::api::auth::ApiKeys;
use rover_planner::config::Settings;
use std::collections::BTreeSet;

/// The values of `attr="..."` in `html`.
fn attribute_values(html: &str, attr: &str) -> Vec<String> {
    let needle = format!(" {attr}=\"");
    html.match_indices(&needle)
        .map(|(i, _)| {
            let rest = &html[i + needle.len()..];
            rest[..rest.find('"').expect("a closed attribute")].to_string()
        })
        .collect()
}

/// The specifiers of a module's static `import ... from "..."` lines.
fn imports(js: &str) -> Vec<String> {
    js.lines()
        .filter(|l| l.trim_start().starts_with("import "))
        .filter_map(|l| {
            let from = &l[l.find(" from \"")? + 7..];
            Some(from[..from.find('"')?].to_string())
        })
        .collect()
}

struct Fetched {
    status: u16,
    content_type: String,
    csp: String,
    body: String,
}

async fn fetch(app: &TestApp, path: &str) -> Fetched {
    let res = app.get(path).await;
    let header = |name: &str| {
        res.headers()
            .get(name)
            .map(|v| v.to_str().unwrap().to_string())
            .unwrap_or_default()
    };
    Fetched {
        status: res.status().as_u16(),
        content_type: header("content-type"),
        csp: header("content-security-policy"),
        body: res.text().await.unwrap(),
    }
}

/// Every directive that may load something allows this origin alone (`blob:` for
/// images the page fetched itself); nothing inline, nothing evaluated.
fn assert_self_only(csp: &str, path: &str) {
    let directives: Vec<(&str, Vec<&str>)> = csp
        .split(';')
        .map(str::trim)
        .filter(|d| !d.is_empty())
        .map(|d| {
            let mut words = d.split_whitespace();
            (words.next().unwrap(), words.collect())
        })
        .collect();
    let get = |name: &str| {
        directives
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| v.clone())
            .unwrap_or_else(|| panic!("{path}: CSP {csp:?} has no {name}"))
    };
    assert_eq!(get("default-src"), ["'none'"], "{path}");
    assert_eq!(get("script-src"), ["'self'"], "{path}");
    assert_eq!(get("style-src"), ["'self'"], "{path}");
    assert_eq!(get("connect-src"), ["'self'"], "{path}");
    assert_eq!(get("img-src"), ["'self'", "blob:"], "{path}");
    assert_eq!(get("frame-ancestors"), ["'none'"], "{path}");
    assert!(!csp.contains("unsafe"), "{path}: {csp}");
}

/// Walks the console from `/` through the stylesheets, scripts and module imports
/// it names, checking each asset; returns the paths it found.
async fn walk(app: &TestApp) -> BTreeSet<String> {
    let page = fetch(app, "/").await;
    assert_eq!(page.status, 200);
    assert!(
        page.content_type.starts_with("text/html"),
        "{}",
        page.content_type
    );
    assert_self_only(&page.csp, "/");
    assert!(page.body.starts_with("<!doctype html>"));
    let mut todo: Vec<String> = attribute_values(&page.body, "src")
        .into_iter()
        .chain(attribute_values(&page.body, "href"))
        .filter(|v| !v.starts_with('#'))
        .collect();
    let mut seen = BTreeSet::new();
    let mut bodies = vec![("/".to_string(), page.body)];
    while let Some(path) = todo.pop() {
        assert!(
            path.starts_with('/') && !path.starts_with("//"),
            "{path}: assets are named by a path on this server"
        );
        if !seen.insert(path.clone()) {
            continue;
        }
        let a = fetch(app, &path).await;
        assert_eq!(a.status, 200, "{path}");
        assert_self_only(&a.csp, &path);
        let want = match path.rsplit('.').next().unwrap() {
            "js" => "text/javascript",
            "css" => "text/css",
            other => panic!("{path}: an asset of an unexpected kind ({other})"),
        };
        assert!(
            a.content_type.starts_with(want),
            "{path}: {}",
            a.content_type
        );
        if want == "text/javascript" {
            let dir = &path[..path.rfind('/').unwrap() + 1];
            for spec in imports(&a.body) {
                let rel = spec
                    .strip_prefix("./")
                    .unwrap_or_else(|| panic!("{path}: import {spec:?} is not relative"));
                todo.push(format!("{dir}{rel}"));
            }
        }
        bodies.push((path, a.body));
    }
    for (path, body) in &bodies {
        for scheme in ["http://", "https://"] {
            assert!(
                !body.contains(scheme),
                "{path} names an off-site URL ({scheme}...)"
            );
        }
        assert!(
            !body.contains("style=\""),
            "{path}: inline style, which the CSP refuses"
        );
    }
    seen
}

#[tokio::test]
async fn the_console_and_each_asset_load_with_their_types_and_a_self_only_csp() {
    let app = spawn_app().await;
    let seen = walk(&app).await;
    // The page loads its stylesheet and its module, and the module its imports.
    for p in [
        "/console/console.css",
        "/console/console.js",
        "/console/api.js",
        "/console/map.js",
        "/console/results.js",
    ] {
        assert!(seen.contains(p), "{p} was not reached from / ({seen:?})");
    }
    // The page has no inline script for the CSP to refuse.
    let page = fetch(&app, "/").await.body;
    assert!(!page.contains("<script>") && !page.contains("<script type=\"module\">"));
    // Browsers' unbidden favicon request is no problem+json 404.
    assert_eq!(app.get("/favicon.ico").await.status().as_u16(), 204);
    // Neither the page nor its assets are in the API's document.
    let doc = fetch(&app, "/openapi.json").await.body;
    assert!(!doc.contains("/console/"));
}

#[tokio::test]
async fn with_keys_the_page_loads_without_one_and_the_api_still_asks_for_it() {
    let settings = Settings {
        api_keys: ApiKeys::parse("operator:k1"),
        ..Settings::for_tests()
    };
    let app = spawn_app_with(settings).await;
    walk(&app).await;
    assert_eq!(app.get("/v1/jobs").await.status().as_u16(), 401);
    let keyed = app
        .client
        .get(app.url("/v1/jobs"))
        .bearer_auth("k1")
        .send()
        .await
        .unwrap();
    assert_eq!(keyed.status().as_u16(), 200);
}

#[tokio::test]
async fn every_labelled_control_has_its_label() {
    // Each `<label for>` names an element of the page, and each form control written
    // in the page has a label (the point editors' inputs are made by the script, with
    // labels of their own).
    let app = spawn_app().await;
    let page = fetch(&app, "/").await.body;
    let ids: BTreeSet<String> = attribute_values(&page, "id").into_iter().collect();
    let fors: BTreeSet<String> = attribute_values(&page, "for").into_iter().collect();
    for f in &fors {
        assert!(ids.contains(f), "<label for={f:?}> names no element");
    }
    for tag in ["<input ", "<select "] {
        for (i, _) in page.match_indices(tag) {
            let el = &page[i..i + page[i..].find('>').unwrap()];
            let id = attribute_values(el, "id")
                .pop()
                .unwrap_or_else(|| panic!("{el}: no id"));
            assert!(fors.contains(&id), "{el}: no <label for=\"{id}\">");
        }
    }
}
