//! Versioned PostgreSQL migrations: SQL files embedded in the binary, applied in
//! order, each in its own transaction, and recorded in `schema_migrations`. Any
//! number of replicas may start at once: they take one session advisory lock
//! first, so one applies what is missing and the others find it done.

use super::rows::{StoreError, StoreResult};

/// One schema step; `version`s rise from 1. Each is applied once, whatever
/// the order it arrives in: a database may have a later version before an
/// earlier one that another branch added (none of them depend on that order).
#[derive(Debug, Clone, Copy)]
pub struct Migration {
    pub version: i64,
    pub name: &'static str,
    pub sql: &'static str,
}

/// Every migration this binary knows, oldest first.
pub const MIGRATIONS: &[Migration] = &[
    Migration {
        version: 1,
        name: "jobs",
        sql: include_str!("migrations/0001_jobs.sql"),
    },
    Migration {
        version: 2,
        name: "leases",
        sql: include_str!("migrations/0002_leases.sql"),
    },
    Migration {
        version: 3,
        name: "terrains",
        sql: include_str!("migrations/0003_terrains.sql"),
    },
    Migration {
        version: 4,
        name: "compact_results",
        sql: include_str!("migrations/0004_compact_results.sql"),
    },
];

/// The advisory lock key the migrations run under (any fixed 64-bit number; this
/// one is "roverpln" in ASCII), so they do not collide with other users' locks.
const LOCK_KEY: i64 = 0x726f_7665_7270_6c6e;

/// Applies the missing migrations over `client` (a connection of its own: the
/// lock is the session's, and closing the connection releases it whatever
/// happens). Returns the versions applied now, none when the schema was current.
pub async fn apply(client: &mut tokio_postgres::Client) -> StoreResult<Vec<i64>> {
    client
        .execute("SELECT pg_advisory_lock($1)", &[&LOCK_KEY])
        .await?;
    let applied = apply_locked(client).await;
    client
        .execute("SELECT pg_advisory_unlock($1)", &[&LOCK_KEY])
        .await?;
    applied
}

async fn apply_locked(client: &mut tokio_postgres::Client) -> StoreResult<Vec<i64>> {
    client
        .batch_execute(
            "CREATE TABLE IF NOT EXISTS schema_migrations (
                version    BIGINT PRIMARY KEY,
                name       TEXT NOT NULL,
                applied_at TIMESTAMPTZ NOT NULL DEFAULT now()
            )",
        )
        .await?;
    let done: Vec<i64> = client
        .query(
            "SELECT version FROM schema_migrations ORDER BY version",
            &[],
        )
        .await?
        .iter()
        .map(|r| r.get(0))
        .collect();
    let newest = MIGRATIONS.last().map_or(0, |m| m.version);
    if let Some(&ahead) = done.iter().find(|&&v| v > newest) {
        return Err(StoreError::Invalid(format!(
            "the database's schema is at version {ahead}, newer than this binary's {newest}: \
             run a newer rover-planner"
        )));
    }
    let mut now = Vec::new();
    for m in MIGRATIONS.iter().filter(|m| !done.contains(&m.version)) {
        let tx = client.transaction().await?;
        tx.batch_execute(m.sql).await?;
        tx.execute(
            "INSERT INTO schema_migrations (version, name) VALUES ($1, $2)",
            &[&m.version, &m.name],
        )
        .await?;
        tx.commit().await?;
        now.push(m.version);
    }
    Ok(now)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn versions_rise_from_one() {
        assert_eq!(MIGRATIONS[0].version, 1);
        for w in MIGRATIONS.windows(2) {
            assert!(
                w[0].version < w[1].version,
                "{} then {}",
                w[0].name,
                w[1].name
            );
        }
        for m in MIGRATIONS {
            assert!(!m.sql.trim().is_empty(), "{}", m.name);
            let file = format!("{:04}_{}.sql", m.version, m.name);
            assert!(m.sql.starts_with("--"), "{file} says what it does");
        }
    }
}
