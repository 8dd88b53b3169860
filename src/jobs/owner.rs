//! Who owns what: the owner identity jobs and stored terrains are kept under.
//! An owner is the API key's name (`api::auth`), or [`ANONYMOUS`] on an open server.

/// The owner of jobs submitted without authentication, and of terrains stored
/// before owners were recorded.
pub const ANONYMOUS: &str = "anonymous";
