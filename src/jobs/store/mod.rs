//! The durable job store behind one trait ([`JobStore`]): SQLite in the data dir
//! (the embedded default, one process) or PostgreSQL (any number of replicas on
//! one database). A job is committed here before its 202 is sent, so an accepted
//! job survives a crash. Stored terrains, their owners and layers are a second
//! trait ([`TerrainStore`]) over the same three places: memory, the data dir, or
//! the same PostgreSQL database.

mod checkpoint;
pub mod compact;
pub mod migrate;
pub mod pg_queue;
pub mod postgres;
pub mod rows;
pub mod sqlite;
pub mod terrain_files;
pub mod terrain_memory;
pub mod terrain_pg;
pub mod terrain_rows;

pub use migrate::{MIGRATIONS, Migration};
pub use postgres::PgStore;
pub use rows::{
    Claimed, Final, Held, JobStore, Notice, NoticeHandler, SharedQueue, StoreError, StoreResult,
    StoredJob,
};
pub use sqlite::{DEFAULT_MAX_WAL_BYTES, SqliteStore};
pub use terrain_files::FilesTerrainStore;
pub use terrain_memory::MemoryTerrainStore;
pub use terrain_rows::{Put, Revoked, TerrainStore, TerrainStoreError};
