//! The shared job store: PostgreSQL, for any number of planner replicas on one
//! database. tokio-postgres over a deadpool pool, driven by a small runtime of
//! the store's own: the service calls its store from planner threads, the
//! committer and (briefly) async handlers, and a blocking call that waits on a
//! channel works from all of them, where `block_on` would panic inside the
//! server's runtime.

use super::compact;
use super::migrate;
use super::rows::{Final, JobStore, StoreError, StoreResult, StoredJob};
use crate::jobs::cost_distance::StoredRaster;
use crate::jobs::metrics::StoreErrors;
use deadpool_postgres::{Manager, ManagerConfig, Pool, RecyclingMethod};
use std::future::Future;
use tokio_postgres::NoTls;

/// Connections the pool keeps at most: the committer, a few planner threads and
/// request handlers at once; PostgreSQL's default limit is 100 for all replicas.
const POOL_SIZE: usize = 16;

pub(super) const COLS: &str = "id, owner, status, priority, created_ms, started_ms, finished_ms, deadline_ms, request, result, error, terrain_id, algorithm, node, progress, cancel_requested, result_z";

/// A final state, its result compact (`$5`, bytes); with a lease (`$7`), only
/// while the row still holds it: a runner whose lease ran out, and whose job
/// another replica took, writes nothing.
const FINISH: &str = "UPDATE jobs SET status = $2, started_ms = COALESCE($3, started_ms), finished_ms = $4, result = NULL, result_z = $5, error = $6,
     node = COALESCE($8, node), lease_token = NULL, lease_until = NULL
     WHERE id = $1 AND ($7::text IS NULL OR lease_token = $7)";

const PUT_RASTER: &str = "INSERT INTO rasters (job_id, rows, cols, cost, from_codes) VALUES ($1, $2, $3, $4, $5)
     ON CONFLICT (job_id) DO UPDATE SET rows = EXCLUDED.rows, cols = EXCLUDED.cols, cost = EXCLUDED.cost, from_codes = EXCLUDED.from_codes";

/// A row as [`StoredJob`], its result read back into JSON: from the compact
/// bytes, or the text of a row written before migration 4.
pub(super) fn row(r: &tokio_postgres::Row) -> StoreResult<StoredJob> {
    let result = match r.get::<_, Option<&[u8]>>(16) {
        Some(z) => Some(compact::decompress(z)?),
        None => r.get(9),
    };
    Ok(StoredJob {
        id: r.get(0),
        owner: r.get(1),
        status: r.get(2),
        priority: r.get(3),
        created_ms: r.get(4),
        started_ms: r.get(5),
        finished_ms: r.get(6),
        deadline_ms: r.get(7),
        request: r.get(8),
        result,
        error: r.get(10),
        terrain_id: r.get(11),
        algorithm: r.get(12),
        node: r.get(13),
        progress: r.get(14),
        cancel_requested: r.get(15),
    })
}

pub(super) fn pool_error(e: impl std::fmt::Display) -> StoreError {
    StoreError::Pool(e.to_string())
}

/// Runs `fut` on `rt` and blocks the calling thread (any thread, a runtime's own
/// included) until it is done.
pub(super) fn wait<T: Send + 'static>(
    rt: &tokio::runtime::Runtime,
    fut: impl Future<Output = StoreResult<T>> + Send + 'static,
) -> StoreResult<T> {
    let (tx, rx) = std::sync::mpsc::sync_channel(1);
    rt.spawn(async move {
        let _ = tx.send(fut.await);
    });
    rx.recv()
        .map_err(|_| pool_error("the store's runtime stopped"))?
}

pub struct PgStore {
    pub(super) pool: Pool,
    /// `Some` until dropped: a runtime is shut down in the background, since
    /// dropping one inside another runtime's thread panics.
    rt: Option<tokio::runtime::Runtime>,
    pub(super) url: String,
    errors: StoreErrors,
}

impl Drop for PgStore {
    fn drop(&mut self) {
        if let Some(rt) = self.rt.take() {
            rt.shutdown_background();
        }
    }
}

/// Opens a connection of its own (not pooled) and applies the missing
/// migrations under the advisory lock; returns the versions applied.
async fn migrate_at(url: String) -> StoreResult<Vec<i64>> {
    let (mut client, conn) = tokio_postgres::connect(&url, NoTls).await?;
    let driver = tokio::spawn(conn);
    let applied = migrate::apply(&mut client).await;
    drop(client);
    let _ = driver.await;
    applied
}

impl PgStore {
    /// Connects to `url` (`postgres://user@host:port/db`), applies the missing
    /// migrations, and returns the store.
    pub fn connect(url: &str) -> StoreResult<Self> {
        let store = Self::connect_unmigrated(url)?;
        store.migrate()?;
        Ok(store)
    }

    /// A store over `url` that leaves the schema as it is (`migrate` does that).
    fn connect_unmigrated(url: &str) -> StoreResult<Self> {
        let config: tokio_postgres::Config = url
            .parse()
            .map_err(|e| StoreError::Invalid(format!("--database-url: {e}")))?;
        let rt = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .thread_name("job-store-pg")
            .enable_all()
            .build()
            .map_err(pool_error)?;
        let manager = Manager::from_config(
            config,
            NoTls,
            ManagerConfig {
                recycling_method: RecyclingMethod::Fast,
            },
        );
        let pool = {
            let _guard = rt.enter();
            Pool::builder(manager)
                .max_size(POOL_SIZE)
                .runtime(deadpool_postgres::Runtime::Tokio1)
                .build()
                .map_err(pool_error)?
        };
        Ok(Self {
            pool,
            rt: Some(rt),
            url: url.to_string(),
            errors: StoreErrors::default(),
        })
    }

    /// Applies the missing migrations (what `rover-planner migrate` runs); returns
    /// the versions applied now.
    pub fn migrate(&self) -> StoreResult<Vec<i64>> {
        wait(self.rt(), migrate_at(self.url.clone()))
    }

    /// Applies the missing migrations at `url` without opening a store.
    pub fn migrate_url(url: &str) -> StoreResult<Vec<i64>> {
        Self::connect_unmigrated(url)?.migrate()
    }

    pub(super) fn rt(&self) -> &tokio::runtime::Runtime {
        self.rt
            .as_ref()
            .expect("the runtime lives until the store is dropped")
    }

    /// Runs `f` with a pooled connection, blocking until it is done.
    pub(super) fn with<T, F, Fut>(&self, f: F) -> StoreResult<T>
    where
        T: Send + 'static,
        F: FnOnce(deadpool_postgres::Object) -> Fut + Send + 'static,
        Fut: Future<Output = StoreResult<T>> + Send,
    {
        let pool = self.pool.clone();
        wait(self.rt(), async move {
            let client = pool.get().await.map_err(pool_error)?;
            f(client).await
        })
    }
}

impl JobStore for PgStore {
    fn insert(&self, job: &StoredJob, idempotency: Option<(&str, &str)>) -> StoreResult<()> {
        let job = job.clone();
        let idem = idempotency.map(|(k, h)| (k.to_string(), h.to_string()));
        self.with(move |c| async move {
            let st = c
                .prepare_cached(
                    // One statement: the row, and a wake-up for idle replicas
                    // (delivered when it commits).
                    "WITH ins AS (
                        INSERT INTO jobs (id, owner, status, priority, created_ms, deadline_ms, request, terrain_id, algorithm, idem_key, idem_hash)
                        VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11) RETURNING id
                     ) SELECT pg_notify('rp_jobs', id) FROM ins",
                )
                .await?;
            let (key, hash) = (
                idem.as_ref().map(|i| i.0.as_str()),
                idem.as_ref().map(|i| i.1.as_str()),
            );
            c.execute(
                &st,
                &[
                    &job.id,
                    &job.owner,
                    &job.status,
                    &job.priority,
                    &job.created_ms,
                    &job.deadline_ms,
                    &job.request,
                    &job.terrain_id,
                    &job.algorithm,
                    &key,
                    &hash,
                ],
            )
            .await?;
            Ok(())
        })
    }

    fn delete(&self, id: &str) -> StoreResult<()> {
        let id = id.to_string();
        self.with(move |c| async move {
            c.execute("DELETE FROM jobs WHERE id = $1", &[&id]).await?;
            Ok(())
        })
    }

    fn finish_reset(&self, id: &str) -> StoreResult<()> {
        let id = id.to_string();
        self.with(move |c| async move {
            c.execute(
                "UPDATE jobs SET status = 'queued', started_ms = NULL WHERE id = $1 AND status = 'running'",
                &[&id],
            )
            .await?;
            Ok(())
        })
    }

    fn finish(
        &self,
        id: &str,
        status: &str,
        started_ms: Option<i64>,
        finished_ms: i64,
        result: Option<&str>,
        error: Option<&str>,
    ) -> StoreResult<()> {
        let (id, status) = (id.to_string(), status.to_string());
        let (result, error) = (result.map(compact::compress), error.map(str::to_string));
        self.with(move |c| async move {
            let st = c.prepare_cached(FINISH).await?;
            let none: Option<&str> = None;
            c.execute(
                &st,
                &[
                    &id,
                    &status,
                    &started_ms,
                    &finished_ms,
                    &result,
                    &error,
                    &none,
                    &none,
                ],
            )
            .await?;
            Ok(())
        })
    }

    /// Results are compacted here, on the caller's thread (the committer), not on
    /// the store's runtime.
    fn finish_many(&self, rows: &[Final]) -> StoreResult<()> {
        let rows: Vec<(Final, Option<Vec<u8>>)> = rows
            .iter()
            .map(|r| {
                let z = r.result.as_deref().map(compact::compress);
                (
                    Final {
                        result: None,
                        ..r.clone()
                    },
                    z,
                )
            })
            .collect();
        self.with(move |mut c| async move {
            let tx = c.transaction().await?;
            let finish = tx.prepare_cached(FINISH).await?;
            for (r, result) in &rows {
                tx.execute(
                    &finish,
                    &[
                        &r.id,
                        &r.status,
                        &r.started_ms,
                        &r.finished_ms,
                        result,
                        &r.error,
                        &r.lease,
                        &r.node,
                    ],
                )
                .await?;
                if let Some(raster) = &r.raster {
                    let put = tx.prepare_cached(PUT_RASTER).await?;
                    tx.execute(
                        &put,
                        &[
                            &r.id,
                            &(raster.rows as i64),
                            &(raster.cols as i64),
                            &raster.cost_bytes(),
                            &raster.from,
                        ],
                    )
                    .await?;
                }
            }
            tx.commit().await?;
            Ok(())
        })
    }

    fn raster(&self, id: &str) -> StoreResult<Option<StoredRaster>> {
        let id = id.to_string();
        self.with(move |c| async move {
            let st = c
                .prepare_cached(
                    "SELECT rows, cols, cost, from_codes FROM rasters WHERE job_id = $1",
                )
                .await?;
            let Some(r) = c.query_opt(&st, &[&id]).await? else {
                return Ok(None);
            };
            let (rows, cols): (i64, i64) = (r.get(0), r.get(1));
            let cost: Vec<u8> = r.get(2);
            Ok(StoredRaster::from_parts(
                rows as usize,
                cols as usize,
                &cost,
                r.get(3),
            ))
        })
    }

    fn get(&self, id: &str) -> StoreResult<Option<StoredJob>> {
        let id = id.to_string();
        self.with(move |c| async move {
            let st = c
                .prepare_cached(&format!("SELECT {COLS} FROM jobs WHERE id = $1"))
                .await?;
            c.query_opt(&st, &[&id])
                .await?
                .as_ref()
                .map(row)
                .transpose()
        })
    }

    fn list(
        &self,
        owner: &str,
        status: Option<&str>,
        after: Option<(i64, String)>,
        limit: usize,
    ) -> StoreResult<Vec<StoredJob>> {
        let (owner, status) = (owner.to_string(), status.map(str::to_string));
        let (after_ms, after_id) = after.unwrap_or((i64::MIN, String::new()));
        let limit = limit as i64;
        self.with(move |c| async move {
            let st = c
                .prepare_cached(&format!(
                    "SELECT {COLS} FROM jobs WHERE owner = $1 AND ($2::text IS NULL OR status = $2)
                     AND (created_ms > $3 OR (created_ms = $3 AND id > $4))
                     ORDER BY created_ms, id LIMIT $5"
                ))
                .await?;
            let rows = c
                .query(&st, &[&owner, &status, &after_ms, &after_id, &limit])
                .await?;
            rows.iter().map(row).collect()
        })
    }

    fn unfinished(&self) -> StoreResult<Vec<StoredJob>> {
        self.with(move |c| async move {
            let rows = c
                .query(
                    &format!(
                        "SELECT {COLS} FROM jobs WHERE status IN ('queued', 'running') ORDER BY created_ms, id"
                    ),
                    &[],
                )
                .await?;
            rows.iter().map(row).collect()
        })
    }

    fn find_idempotent(&self, owner: &str, key: &str) -> StoreResult<Option<(String, String)>> {
        let (owner, key) = (owner.to_string(), key.to_string());
        self.with(move |c| async move {
            let st = c
                .prepare_cached("SELECT id, idem_hash FROM jobs WHERE owner = $1 AND idem_key = $2")
                .await?;
            Ok(c.query_opt(&st, &[&owner, &key])
                .await?
                .map(|r| (r.get(0), r.get::<_, Option<String>>(1).unwrap_or_default())))
        })
    }

    fn purge_finished_before(&self, cutoff_ms: i64) -> StoreResult<usize> {
        // Rasters go with their jobs (ON DELETE CASCADE).
        self.with(move |c| async move {
            let n = c
                .execute(
                    "DELETE FROM jobs WHERE finished_ms IS NOT NULL AND finished_ms < $1",
                    &[&cutoff_ms],
                )
                .await?;
            Ok(n as usize)
        })
    }

    fn count_by_status(&self) -> StoreResult<Vec<(String, i64)>> {
        self.with(move |c| async move {
            let rows = c
                .query("SELECT status, COUNT(*) FROM jobs GROUP BY status", &[])
                .await?;
            Ok(rows.iter().map(|r| (r.get(0), r.get(1))).collect())
        })
    }

    fn errors(&self) -> &StoreErrors {
        &self.errors
    }
}
