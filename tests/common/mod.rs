//! `spawn_app`: the real server on 127.0.0.1:0, one per test.
#![allow(dead_code)]

use rover_planner::api::Application;
use rover_planner::config::Settings;
use serde_json::Value;
use std::time::Duration;

pub struct TestApp {
    pub base: String,
    pub client: reqwest::Client,
}

pub async fn spawn_app_with(settings: Settings) -> TestApp {
    let app = Application::build(&settings).await.expect("server builds");
    let base = format!("http://{}", app.local_addr());
    tokio::spawn(app.run(std::future::pending()));
    TestApp {
        base,
        client: reqwest::Client::new(),
    }
}

pub async fn spawn_app() -> TestApp {
    spawn_app_with(Settings::for_tests()).await
}

impl TestApp {
    pub fn url(&self, path: &str) -> String {
        format!("{}{}", self.base, path)
    }

    pub async fn post_json(&self, path: &str, body: &Value) -> reqwest::Response {
        self.client
            .post(self.url(path))
            .json(body)
            .send()
            .await
            .expect("request sent")
    }

    pub async fn get(&self, path: &str) -> reqwest::Response {
        self.client
            .get(self.url(path))
            .send()
            .await
            .expect("request sent")
    }

    /// Polls a job until it is finished (or 60 s pass).
    pub async fn wait_job(&self, location: &str) -> Value {
        for _ in 0..1200 {
            let v: Value = self.get(location).await.json().await.unwrap();
            let status = v["status"].as_str().unwrap().to_string();
            if !["queued", "running"].contains(&status.as_str()) {
                return v;
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
        panic!("job {location} did not finish");
    }
}
