//! Building and running the server (the zero-to-production `Application` shape:
//! tests build it on port 0 and read the port back).

use super::router::router;
use super::state::AppState;
use crate::config::Settings;
use crate::jobs::Service;
use crate::jobs::service::host_name;
use axum::serve::ListenerExt;
use std::net::SocketAddr;
use tokio::net::TcpListener;

pub struct Application {
    listener: TcpListener,
    state: AppState,
    drain_timeout: std::time::Duration,
}

impl Application {
    /// Opens the store (re-queuing unfinished jobs) and binds the listener; the
    /// server accepts once [`Application::run`] is awaited.
    pub async fn build(settings: &Settings) -> std::io::Result<Self> {
        let listener = TcpListener::bind(&settings.addr).await?;
        let mut config = settings.service.clone();
        config.data_dir = Some(settings.data_dir.clone());
        if config.node_name.is_empty() {
            // The default node name: where this replica is reached.
            config.node_name = format!("{}:{}", host_name(), listener.local_addr()?.port());
        }
        let service = tokio::task::spawn_blocking(move || Service::new(config))
            .await
            .map_err(std::io::Error::other)?
            .map_err(std::io::Error::other)?;
        Ok(Self {
            listener,
            state: AppState {
                service,
                max_body_bytes: settings.max_body_bytes,
                api_keys: settings.api_keys.clone(),
                body_timeout: settings.body_timeout,
                max_terrain_body_bytes: settings.max_terrain_body_bytes,
                in_flight: std::sync::Arc::new(tokio::sync::Semaphore::new(
                    settings.max_concurrent_requests,
                )),
                max_concurrent_requests: settings.max_concurrent_requests,
            },
            drain_timeout: settings.drain_timeout,
        })
    }

    pub fn local_addr(&self) -> SocketAddr {
        self.listener
            .local_addr()
            .expect("a bound listener has an address")
    }

    pub fn service(&self) -> &Service {
        &self.state.service
    }

    /// Serves until `shutdown` resolves; then stops taking jobs (readyz turns 503),
    /// finishes open requests, and lets running jobs finish within the drain
    /// timeout. Queued jobs stay in the store for the next start.
    pub async fn run(
        self,
        shutdown: impl std::future::Future<Output = ()> + Send + 'static,
    ) -> std::io::Result<()> {
        let service = self.state.service.clone();
        let drain = self.drain_timeout;
        let svc = service.clone();
        let signal = async move {
            shutdown.await;
            tracing::info!("shutting down: draining");
            let _ = tokio::task::spawn_blocking(move || svc.drain(std::time::Duration::ZERO)).await;
        };
        // No Nagle: a response whose head and body leave in two writes must not
        // wait for the client's delayed ACK (up to 40 ms on Linux) before the body
        // goes out. (hyper mostly writes both at once; the load test's figures did
        // not move with this.)
        let listener = self.listener.tap_io(|tcp| {
            if let Err(e) = tcp.set_nodelay(true) {
                tracing::debug!("cannot set TCP_NODELAY on a connection: {e}");
            }
        });
        let served = axum::serve(listener, router(self.state))
            .with_graceful_shutdown(signal)
            .await;
        let finished = tokio::task::spawn_blocking(move || service.drain(drain))
            .await
            .unwrap_or(false);
        tracing::info!(running_jobs_finished = finished, "stopped");
        served
    }
}
