//! The durable job store behind one trait ([`JobStore`]): SQLite in the data dir
//! (the embedded default, one process) or PostgreSQL (any number of replicas on
//! one database). A job is committed here before its 202 is sent, so an accepted
//! job survives a crash.

mod checkpoint;
pub mod compact;
pub mod migrate;
pub mod pg_queue;
pub mod postgres;
pub mod rows;
pub mod sqlite;

pub use migrate::{MIGRATIONS, Migration};
pub use postgres::PgStore;
pub use rows::{
    Claimed, Final, Held, JobStore, Notice, NoticeHandler, SharedQueue, StoreError, StoreResult,
    StoredJob,
};
pub use sqlite::{DEFAULT_MAX_WAL_BYTES, SqliteStore};
