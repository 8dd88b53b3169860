//! Exposing jobs over HTTP: routes, problem+json errors, OpenAPI, startup.
//! The only module that knows axum; it talks to the core through `jobs`.

pub mod auth;
pub mod error;
pub mod generators;
pub mod limit;
pub mod links;
pub mod router;
pub mod routes;
pub mod startup;
pub mod state;

pub use router::{openapi_json, router};
pub use startup::Application;
pub use state::AppState;
