//! What generated clients rely on: each result form's own operation answers the
//! same bytes as `result?format=`, under the one media type it declares; an upload
//! names its format by `format` whatever its Content-Type; a bad `format` is a
//! 422 naming it.

mod common;
mod terrain_support;

use common::{TestApp, spawn_app};
use serde_json::{Value, json};

async fn bytes(app: &TestApp, path: &str) -> (u16, String, Vec<u8>) {
    let res = app.get(path).await;
    let status = res.status().as_u16();
    let media = res.headers()["content-type"].to_str().unwrap().to_string();
    (status, media, res.bytes().await.unwrap().to_vec())
}

async fn finished(app: &TestApp, body: &Value) -> String {
    let res = app.post_json("/v1/jobs", body).await;
    assert_eq!(res.status(), 202, "{}", res.text().await.unwrap());
    let loc = res.headers()["location"].to_str().unwrap().to_string();
    let v = app.wait_job(&loc).await;
    assert_eq!(v["status"], "succeeded", "{v}");
    loc
}

#[tokio::test]
async fn each_form_has_its_own_operation_with_the_same_bytes() {
    let app = spawn_app().await;
    let terrain = json!({"generator": "fractal", "rows": 60, "cols": 60, "cell_size": 0.5, "seed": 2, "amplitude_m": 0.5});
    let path_job = finished(
        &app,
        &json!({"terrain": terrain, "start": {"row": 5, "col": 5}, "goal": {"row": 50, "col": 52}}),
    )
    .await;
    let reach_job = finished(
        &app,
        &json!({"terrain": terrain, "task": "reachability", "start": {"row": 30, "col": 30},
                "isochrones": [5, 10]}),
    )
    .await;
    for (job, form, format, media) in [
        (
            &path_job,
            "result.geojson",
            "geojson",
            "application/geo+json",
        ),
        (&path_job, "result.csv", "csv", "text/csv"),
        (&path_job, "result.png", "png", "image/png"),
        (&path_job, "result.svg", "svg", "image/svg+xml"),
        (
            &reach_job,
            "result.geojson",
            "geojson",
            "application/geo+json",
        ),
        (&reach_job, "result.png", "png", "image/png"),
        (&reach_job, "result.svg", "svg", "image/svg+xml"),
        (&reach_job, "result.f32", "f32", "application/octet-stream"),
        (&reach_job, "result.tif", "geotiff", "image/tiff"),
    ] {
        let (s1, m1, own) = bytes(&app, &format!("{job}/{form}")).await;
        let (s2, _, by_query) = bytes(&app, &format!("{job}/result?format={format}")).await;
        assert_eq!((s1, s2), (200, 200), "{job}/{form}");
        assert!(m1.starts_with(media), "{form}: {m1}");
        assert!(!own.is_empty());
        assert_eq!(own, by_query, "{job}/{form} differs from ?format={format}");
    }
    // A form the job does not have is refused by name, as with `?format=`.
    let (status, media, body) = bytes(&app, &format!("{path_job}/result.f32")).await;
    assert_eq!(status, 422);
    assert!(media.starts_with("application/problem+json"));
    let p: Value = serde_json::from_slice(&body).unwrap();
    assert_eq!(p["errors"][0]["field"], "format", "{p}");
}

#[tokio::test]
async fn an_upload_names_its_format_by_parameter_whatever_its_content_type() {
    let app = spawn_app().await;
    let tif = terrain_support::real("lidar_dem.tif");
    let upload = |content_type: &'static str, query: &'static str| {
        app.client
            .post(app.url(&format!("/v1/terrains{query}")))
            .header("content-type", content_type)
            .body(tif.clone())
            .send()
    };
    let by_type: Value = upload("image/tiff", "")
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let res = upload("application/octet-stream", "?format=geotiff")
        .await
        .unwrap();
    // Content-addressed: the same file read the same way is the same terrain.
    assert_eq!(res.status(), 200, "stored already");
    let by_param: Value = res.json().await.unwrap();
    assert_eq!(by_param["id"], by_type["id"]);
    assert_eq!(by_param["crs"], by_type["crs"]);

    let res = upload("application/octet-stream", "?format=jpeg")
        .await
        .unwrap();
    assert_eq!(res.status(), 422);
    let p: Value = res.json().await.unwrap();
    assert_eq!(p["errors"][0]["field"], "format", "{p}");
    // Without `format`, octet-stream is raw f32, which needs its shape.
    let res = upload("application/octet-stream", "").await.unwrap();
    assert!(res.status().is_client_error(), "{}", res.status());
}
