//! Building and running the server (the zero-to-production `Application` shape:
//! tests build it on port 0 and read the port back).

use super::{AppState, router};
use crate::config::Settings;
use crate::jobs::Service;
use std::net::SocketAddr;
use tokio::net::TcpListener;

pub struct Application {
    listener: TcpListener,
    state: AppState,
}

impl Application {
    /// Binds the listener; the server accepts once [`Application::run`] is awaited.
    pub async fn build(settings: &Settings) -> std::io::Result<Self> {
        let listener = TcpListener::bind(&settings.addr).await?;
        let mut config = settings.service.clone();
        // Terrains persist in the data directory unless the caller chose another.
        config
            .data_dir
            .get_or_insert_with(|| settings.data_dir.clone());
        let service = Service::new(config);
        Ok(Self {
            listener,
            state: AppState {
                service,
                max_body_bytes: settings.max_body_bytes,
                max_terrain_body_bytes: settings.max_terrain_body_bytes,
            },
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

    /// Serves until `shutdown` resolves.
    pub async fn run(
        self,
        shutdown: impl std::future::Future<Output = ()> + Send + 'static,
    ) -> std::io::Result<()> {
        axum::serve(self.listener, router(self.state))
            .with_graceful_shutdown(shutdown)
            .await
    }
}
