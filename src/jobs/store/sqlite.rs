//! The embedded job store: SQLite in WAL mode in the data dir, for one process. On
//! start, queued and interrupted jobs are read back and run again.

use super::checkpoint::{self, brief_waits, io_error};
use super::compact;
use super::rows::{Final, JobStore, StoreResult, StoredJob};
use crate::jobs::cost_distance::StoredRaster;
use crate::jobs::metrics::StoreErrors;
use parking_lot::Mutex;
use rusqlite::types::{FromSqlError, ValueRef};
use rusqlite::{Connection, OptionalExtension, params};
use std::path::Path;

pub struct SqliteStore {
    conn: Mutex<Connection>,
    errors: StoreErrors,
    /// Dropped with the store, which ends the checkpoint thread.
    _checkpoints: Option<std::sync::mpsc::Sender<()>>,
}

/// Default bound on the WAL: 256 MiB, about 5 s of writes at 1,050 jobs/s of the
/// thesis mix (13 pages a job). A restart at the bound held writers for 1.5-8 ms
/// here; smaller bounds mean more of them.
pub const DEFAULT_MAX_WAL_BYTES: u64 = 256 << 20;

const SCHEMA: &str = "
CREATE TABLE IF NOT EXISTS jobs (
    id           TEXT PRIMARY KEY,
    owner        TEXT NOT NULL,
    status       TEXT NOT NULL,
    priority     INTEGER NOT NULL,
    created_ms   INTEGER NOT NULL,
    started_ms   INTEGER,
    finished_ms  INTEGER,
    deadline_ms  INTEGER,
    request      TEXT NOT NULL,
    result       BLOB,
    error        TEXT,
    terrain_id   TEXT NOT NULL,
    algorithm    TEXT NOT NULL,
    idem_key     TEXT,
    idem_hash    TEXT,
    node         TEXT
);
CREATE INDEX IF NOT EXISTS jobs_owner_created ON jobs(owner, created_ms, id);
CREATE INDEX IF NOT EXISTS jobs_status ON jobs(status);
CREATE UNIQUE INDEX IF NOT EXISTS jobs_idem ON jobs(owner, idem_key) WHERE idem_key IS NOT NULL;
CREATE TABLE IF NOT EXISTS rasters (
    job_id     TEXT PRIMARY KEY,
    rows       INTEGER NOT NULL,
    cols       INTEGER NOT NULL,
    cost       BLOB NOT NULL,
    from_codes BLOB NOT NULL
);
";

const PUT_RASTER: &str = "INSERT OR REPLACE INTO rasters (job_id, rows, cols, cost, from_codes) VALUES (?1, ?2, ?3, ?4, ?5)";

/// A job's final state; its start time where it started (else the one stored),
/// and the node that ran it. (One process: no leases to check.)
const FINISH: &str = "UPDATE jobs SET status = ?2, started_ms = COALESCE(?3, started_ms), finished_ms = ?4, result = ?5, error = ?6, node = COALESCE(?7, node) WHERE id = ?1";

const COLS: &str = "id, owner, status, priority, created_ms, started_ms, finished_ms, deadline_ms, request, result, error, terrain_id, algorithm, node";

/// Data dirs written before jobs named their node lack the column.
fn add_node_column(c: &Connection) -> rusqlite::Result<()> {
    let has: i64 = c.query_row(
        "SELECT COUNT(*) FROM pragma_table_info('jobs') WHERE name = 'node'",
        [],
        |r| r.get(0),
    )?;
    if has == 0 {
        c.execute_batch("ALTER TABLE jobs ADD COLUMN node TEXT")?;
    }
    Ok(())
}

/// A stored result's JSON: compact bytes (`compact.rs`), or the text of a row
/// written before compaction (data dirs made then keep the column's TEXT type,
/// and SQLite keeps a BLOB put there as it is).
fn result(v: ValueRef<'_>) -> rusqlite::Result<Option<String>> {
    let bytes = match v {
        ValueRef::Null => return Ok(None),
        ValueRef::Text(t) | ValueRef::Blob(t) => t,
        _ => return Err(FromSqlError::InvalidType.into()),
    };
    compact::decompress(bytes)
        .map(Some)
        .map_err(|e| rusqlite::Error::FromSqlConversionFailure(9, v.data_type(), Box::new(e)))
}

fn row(r: &rusqlite::Row<'_>) -> rusqlite::Result<StoredJob> {
    Ok(StoredJob {
        id: r.get(0)?,
        owner: r.get(1)?,
        status: r.get(2)?,
        priority: r.get(3)?,
        created_ms: r.get(4)?,
        started_ms: r.get(5)?,
        finished_ms: r.get(6)?,
        deadline_ms: r.get(7)?,
        request: r.get(8)?,
        result: result(r.get_ref(9)?)?,
        error: r.get(10)?,
        terrain_id: r.get(11)?,
        algorithm: r.get(12)?,
        node: r.get(13)?,
        progress: None,
        cancel_requested: false,
    })
}

impl SqliteStore {
    /// Opens (or creates) `<dir>/jobs.sqlite3` with the default WAL bound.
    pub fn open(dir: &Path) -> StoreResult<Self> {
        Self::open_with(dir, DEFAULT_MAX_WAL_BYTES)
    }

    /// Opens (or creates) `<dir>/jobs.sqlite3`; the WAL starts over once it holds
    /// `max_wal_bytes`, or sooner whenever writes pause (see [`WalKeeper`]).
    pub fn open_with(dir: &Path, max_wal_bytes: u64) -> StoreResult<Self> {
        std::fs::create_dir_all(dir).map_err(|e| io_error(&dir.display(), e))?;
        let path = dir.join("jobs.sqlite3");
        let conn = Connection::open(&path)?;
        // WAL + NORMAL: a commit survives a process crash (the WAL is written before
        // the call returns); only an OS crash can lose the last commits.
        conn.pragma_update(None, "journal_mode", "WAL")?;
        conn.pragma_update(None, "synchronous", "NORMAL")?;
        conn.busy_handler(Some(brief_waits))?;
        conn.execute_batch(SCHEMA)?;
        add_node_column(&conn)?;
        let page: i64 = conn.query_row("PRAGMA page_size", [], |r| r.get(0))?;
        // SQLite takes the backstop's threshold as a C int.
        let max_frames = (max_wal_bytes / page.max(512) as u64).clamp(64, 1 << 30) as i64;
        // Checkpoints run on a thread of their own (below). SQLite's own, run inside
        // the commit that crosses its threshold, is only the backstop should that
        // thread fall behind: it held every submission behind two fsyncs.
        conn.pragma_update(
            None,
            "wal_autocheckpoint",
            max_frames.saturating_add(max_frames / 4),
        )?;
        let errors = StoreErrors::default();
        let stop = checkpoint::start(&path, max_frames, errors.clone())?;
        Ok(Self {
            conn: Mutex::new(conn),
            errors,
            _checkpoints: Some(stop),
        })
    }

    /// A private in-memory store (tests and the one-shot `plan` command).
    pub fn open_in_memory() -> StoreResult<Self> {
        let conn = Connection::open_in_memory()?;
        conn.execute_batch(SCHEMA)?;
        add_node_column(&conn)?;
        Ok(Self {
            conn: Mutex::new(conn),
            errors: StoreErrors::default(),
            _checkpoints: None,
        })
    }

    /// The state that releases before 2026-12-15 wrote when a job started (now
    /// its start time is written with its final state, one write per job fewer);
    /// kept so tests can make the rows such a data dir holds.
    #[cfg(test)]
    pub fn mark_running(&self, id: &str, started_ms: i64) -> StoreResult<()> {
        let c = self.conn.lock();
        c.prepare_cached("UPDATE jobs SET status = 'running', started_ms = ?2 WHERE id = ?1")?
            .execute(params![id, started_ms])?;
        Ok(())
    }
}

impl JobStore for SqliteStore {
    /// Removes a job that was never acknowledged.
    fn delete(&self, id: &str) -> StoreResult<()> {
        let c = self.conn.lock();
        c.execute("DELETE FROM jobs WHERE id = ?1", params![id])?;
        Ok(())
    }

    /// Puts an interrupted job back to `queued` (it runs again from the start).
    fn finish_reset(&self, id: &str) -> StoreResult<()> {
        let c = self.conn.lock();
        c.execute(
            "UPDATE jobs SET status = 'queued', started_ms = NULL WHERE id = ?1 AND status = 'running'",
            params![id],
        )?;
        Ok(())
    }

    fn insert(&self, job: &StoredJob, idempotency: Option<(&str, &str)>) -> StoreResult<()> {
        let c = self.conn.lock();
        c.prepare_cached(
            "INSERT INTO jobs (id, owner, status, priority, created_ms, deadline_ms, request, terrain_id, algorithm, idem_key, idem_hash)
             VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11)",
        )?
        .execute(params![
            job.id,
            job.owner,
            job.status,
            job.priority,
            job.created_ms,
            job.deadline_ms,
            job.request,
            job.terrain_id,
            job.algorithm,
            idempotency.map(|i| i.0),
            idempotency.map(|i| i.1),
        ])?;
        Ok(())
    }

    /// Commits a job's final state, with its start time where it started. A running
    /// job's row still reads `queued` until then: after a crash it is re-run either
    /// way, and while it runs its status is served from memory.
    fn finish(
        &self,
        id: &str,
        status: &str,
        started_ms: Option<i64>,
        finished_ms: i64,
        result: Option<&str>,
        error: Option<&str>,
    ) -> StoreResult<()> {
        let result = result.map(compact::compress);
        let c = self.conn.lock();
        c.prepare_cached(FINISH)?.execute(params![
            id,
            status,
            started_ms,
            finished_ms,
            result,
            error,
            None::<String>
        ])?;
        Ok(())
    }

    /// Commits many final states in one transaction: the pages they share (the
    /// table's and the indexes' leaves) go to the WAL once, not once per job.
    /// Results are compacted before the lock is taken, on the caller's thread.
    fn finish_many(&self, rows: &[Final]) -> StoreResult<()> {
        let results: Vec<Option<Vec<u8>>> = rows
            .iter()
            .map(|r| r.result.as_deref().map(compact::compress))
            .collect();
        let mut c = self.conn.lock();
        let tx = c.transaction()?;
        {
            let mut st = tx.prepare_cached(FINISH)?;
            for (r, result) in rows.iter().zip(&results) {
                st.execute(params![
                    r.id,
                    r.status,
                    r.started_ms,
                    r.finished_ms,
                    result,
                    r.error,
                    r.node
                ])?;
                if let Some(raster) = &r.raster {
                    tx.prepare_cached(PUT_RASTER)?.execute(params![
                        r.id,
                        raster.rows as i64,
                        raster.cols as i64,
                        raster.cost_bytes(),
                        raster.from,
                    ])?;
                }
            }
        }
        tx.commit()?;
        Ok(())
    }

    /// A reachability job's raster (`None` for other jobs, or once purged).
    fn raster(&self, id: &str) -> StoreResult<Option<StoredRaster>> {
        let c = self.conn.lock();
        let row = c
            .prepare_cached("SELECT rows, cols, cost, from_codes FROM rasters WHERE job_id = ?1")?
            .query_row(params![id], |r| {
                Ok((
                    r.get::<_, i64>(0)?,
                    r.get::<_, i64>(1)?,
                    r.get::<_, Vec<u8>>(2)?,
                    r.get::<_, Vec<u8>>(3)?,
                ))
            })
            .optional()?;
        Ok(row.and_then(|(rows, cols, cost, from)| {
            StoredRaster::from_parts(rows as usize, cols as usize, &cost, from)
        }))
    }

    fn get(&self, id: &str) -> StoreResult<Option<StoredJob>> {
        let c = self.conn.lock();
        Ok(
            c.prepare_cached(&format!("SELECT {COLS} FROM jobs WHERE id = ?1"))?
                .query_row(params![id], row)
                .optional()?,
        )
    }

    /// An owner's jobs, oldest first, after the `(created_ms, id)` cursor.
    fn list(
        &self,
        owner: &str,
        status: Option<&str>,
        after: Option<(i64, String)>,
        limit: usize,
    ) -> StoreResult<Vec<StoredJob>> {
        let c = self.conn.lock();
        let (after_ms, after_id) = after.unwrap_or((i64::MIN, String::new()));
        let mut stmt = c.prepare_cached(&format!(
            "SELECT {COLS} FROM jobs WHERE owner = ?1 AND (?2 IS NULL OR status = ?2)
             AND (created_ms > ?3 OR (created_ms = ?3 AND id > ?4))
             ORDER BY created_ms, id LIMIT ?5"
        ))?;
        let rows = stmt.query_map(
            params![owner, status, after_ms, after_id, limit as i64],
            row,
        )?;
        Ok(rows.collect::<rusqlite::Result<_>>()?)
    }

    /// Jobs that were queued or running when the process last stopped.
    fn unfinished(&self) -> StoreResult<Vec<StoredJob>> {
        let c = self.conn.lock();
        let mut stmt = c.prepare(&format!(
            "SELECT {COLS} FROM jobs WHERE status IN ('queued', 'running') ORDER BY created_ms, id"
        ))?;
        let rows = stmt.query_map([], row)?;
        Ok(rows.collect::<rusqlite::Result<_>>()?)
    }

    /// The job an owner submitted under an idempotency key, with its body hash.
    fn find_idempotent(&self, owner: &str, key: &str) -> StoreResult<Option<(String, String)>> {
        let c = self.conn.lock();
        Ok(
            c.prepare_cached("SELECT id, idem_hash FROM jobs WHERE owner = ?1 AND idem_key = ?2")?
                .query_row(params![owner, key], |r| Ok((r.get(0)?, r.get(1)?)))
                .optional()?,
        )
    }

    /// Deletes finished jobs older than the cut-off; returns how many.
    fn purge_finished_before(&self, cutoff_ms: i64) -> StoreResult<usize> {
        let c = self.conn.lock();
        c.execute(
            "DELETE FROM rasters WHERE job_id IN (SELECT id FROM jobs WHERE finished_ms IS NOT NULL AND finished_ms < ?1)",
            params![cutoff_ms],
        )?;
        Ok(c.execute(
            "DELETE FROM jobs WHERE finished_ms IS NOT NULL AND finished_ms < ?1",
            params![cutoff_ms],
        )?)
    }

    /// Counts by status (for metrics).
    fn count_by_status(&self) -> StoreResult<Vec<(String, i64)>> {
        let c = self.conn.lock();
        let mut stmt = c.prepare_cached("SELECT status, COUNT(*) FROM jobs GROUP BY status")?;
        let rows = stmt.query_map([], |r| Ok((r.get(0)?, r.get(1)?)))?;
        Ok(rows.collect::<rusqlite::Result<_>>()?)
    }

    fn errors(&self) -> &StoreErrors {
        &self.errors
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn job(id: &str, created: i64) -> StoredJob {
        StoredJob {
            terrain_id: "t".into(),
            algorithm: "astar".into(),
            ..StoredJob::queued(id, "a", created)
        }
    }

    #[test]
    fn jobs_survive_reopening_and_page_in_order() {
        let dir = tempfile::tempdir().unwrap();
        {
            let s = SqliteStore::open(dir.path()).unwrap();
            for i in 0..5 {
                s.insert(&job(&format!("j{i}"), 100 + i), None).unwrap();
            }
            s.mark_running("j1", 200).unwrap();
            s.finish("j0", "succeeded", Some(250), 300, Some("{\"x\":1}"), None)
                .unwrap();
        }
        let s = SqliteStore::open(dir.path()).unwrap();
        let un: Vec<String> = s.unfinished().unwrap().into_iter().map(|j| j.id).collect();
        assert_eq!(un, ["j1", "j2", "j3", "j4"]);
        let j0 = s.get("j0").unwrap().unwrap();
        assert_eq!(j0.result.as_deref(), Some("{\"x\":1}"));
        assert_eq!((j0.started_ms, j0.finished_ms), (Some(250), Some(300)));
        let page = s.list("a", None, Some((101, "j1".into())), 2).unwrap();
        assert_eq!(
            page.iter().map(|j| j.id.as_str()).collect::<Vec<_>>(),
            ["j2", "j3"]
        );
        assert_eq!(s.list("b", None, None, 10).unwrap().len(), 0);
        assert_eq!(s.purge_finished_before(301).unwrap(), 1);
        assert!(s.get("j0").unwrap().is_none());
    }

    /// One transaction of final states: all of them are there after reopening, and
    /// the WAL is copied back while the store is open (the checkpoint thread).
    #[test]
    fn batched_final_states_survive_reopening_and_are_checkpointed() {
        let dir = tempfile::tempdir().unwrap();
        let rows: Vec<Final> = (0..40)
            .map(|i| Final {
                id: format!("j{i}"),
                status: if i % 2 == 0 { "succeeded" } else { "failed" },
                started_ms: Some(10 + i),
                finished_ms: 20 + i,
                result: (i % 2 == 0).then(|| format!("{{\"i\":{i}}}")),
                error: (i % 2 == 1).then(|| "{}".to_string()),
                raster: (i == 2).then(|| StoredRaster {
                    rows: 2,
                    cols: 3,
                    cost: vec![0.0, 1.5, f64::INFINITY, 2.25, 1e300, -0.5],
                    from: vec![254, 13, 255, 7, 12, 18],
                }),
                node: Some("n1".into()),
                lease: None,
            })
            .collect();
        {
            let s = SqliteStore::open(dir.path()).unwrap();
            for i in 0..40 {
                s.insert(&job(&format!("j{i}"), i), None).unwrap();
            }
            s.finish_many(&rows).unwrap();
            // Wait for a checkpoint: the database file takes the committed pages.
            let db = dir.path().join("jobs.sqlite3");
            let t0 = std::time::Instant::now();
            while std::fs::metadata(&db).unwrap().len() < 4 * 4096 {
                assert!(t0.elapsed().as_secs() < 10, "no checkpoint within 10 s");
                std::thread::sleep(checkpoint::CHECKPOINT_EVERY);
            }
        }
        let s = SqliteStore::open(dir.path()).unwrap();
        assert!(s.unfinished().unwrap().is_empty());
        for r in &rows {
            let j = s.get(&r.id).unwrap().unwrap();
            assert_eq!(j.status, r.status);
            assert_eq!(
                (j.started_ms, j.finished_ms),
                (r.started_ms, Some(r.finished_ms))
            );
            assert_eq!((&j.result, &j.error), (&r.result, &r.error));
            assert_eq!(s.raster(&r.id).unwrap(), r.raster, "{}", r.id);
        }
        // The janitor takes a raster with its job.
        assert_eq!(s.purge_finished_before(23).unwrap(), 3);
        assert_eq!(s.raster("j2").unwrap(), None);
    }

    /// Frames in the WAL since it last started over, as a checkpoint reports them.
    fn wal_frames(dir: &Path) -> i64 {
        let c = Connection::open(dir.join("jobs.sqlite3")).unwrap();
        checkpoint::checkpoint(&c, "PASSIVE").unwrap().1
    }

    #[test]
    fn steady_writes_keep_the_wal_near_its_bound() {
        let dir = tempfile::tempdir().unwrap();
        let s = SqliteStore::open_with(dir.path(), 64 * 4096).unwrap();
        let wal = dir.path().join("jobs.sqlite3-wal");
        let (mut longest, mut written) = (0, 0);
        let t0 = std::time::Instant::now();
        let mut i = 0;
        while t0.elapsed() < std::time::Duration::from_millis(1_500) {
            s.insert(&job(&format!("j{i}"), i), None).unwrap();
            i += 1;
            written += 4 * 4096;
            longest = longest.max(std::fs::metadata(&wal).map_or(0, |m| m.len()));
            std::thread::sleep(std::time::Duration::from_micros(500));
        }
        // Without restarts the file would hold every frame written (four pages a
        // row at least); with them it stays within a few passes' worth of frames.
        assert!(
            longest < written / 3,
            "WAL reached {longest} B for {written} B written"
        );
        assert!(s.get("j0").unwrap().is_some());
    }

    #[test]
    fn a_pause_in_writes_restarts_the_wal() {
        let dir = tempfile::tempdir().unwrap();
        // A bound no test reaches: only the pause can start the log over (50 rows
        // write some 200 frames).
        let s = SqliteStore::open_with(dir.path(), 1 << 40).unwrap();
        for i in 0..50 {
            s.insert(&job(&format!("j{i}"), i), None).unwrap();
        }
        // (Looking at the WAL here would checkpoint it, and end the test's point.)
        std::thread::sleep(checkpoint::CHECKPOINT_EVERY * 5);
        s.insert(&job("last", 50), None).unwrap();
        assert!(wal_frames(dir.path()) < 20);
        assert!(s.get("j0").unwrap().is_some() && s.get("last").unwrap().is_some());
    }

    /// A data dir written before jobs named their node: its rows read back, and
    /// new final states record the node.
    #[test]
    fn a_data_dir_from_before_nodes_gains_the_column() {
        let dir = tempfile::tempdir().unwrap();
        {
            let old = SCHEMA.replace(",\n    node         TEXT", "");
            assert!(!old.contains("node"));
            let c = Connection::open(dir.path().join("jobs.sqlite3")).unwrap();
            c.execute_batch(&old).unwrap();
            c.execute(
                "INSERT INTO jobs (id, owner, status, priority, created_ms, request, terrain_id, algorithm)
                 VALUES ('old', 'a', 'succeeded', 1, 5, '{}', 't', 'astar')",
                [],
            )
            .unwrap();
        }
        let s = SqliteStore::open(dir.path()).unwrap();
        let old = s.get("old").unwrap().unwrap();
        assert_eq!((old.status.as_str(), old.node), ("succeeded", None));
        s.insert(&job("new", 6), None).unwrap();
        s.finish_many(&[Final {
            id: "new".into(),
            status: "succeeded",
            started_ms: Some(7),
            finished_ms: 8,
            result: Some("{}".into()),
            error: None,
            raster: None,
            node: Some("n".into()),
            lease: None,
        }])
        .unwrap();
        assert_eq!(s.get("new").unwrap().unwrap().node.as_deref(), Some("n"));
        drop(s);
        // Opening again leaves the column as it is.
        let s = SqliteStore::open(dir.path()).unwrap();
        assert_eq!(s.get("new").unwrap().unwrap().node.as_deref(), Some("n"));
    }

    /// A data dir from before compaction: its TEXT results read as they were,
    /// new ones go in as compact bytes beside them, and all read back as stored.
    #[test]
    fn a_data_dir_from_before_compaction_reads_old_and_new_results() {
        let dir = tempfile::tempdir().unwrap();
        let old_json = "{\"stats\":{\"expanded\":7},\"é\":1}";
        {
            let old = SCHEMA.replace("result       BLOB", "result       TEXT");
            assert_ne!(old, SCHEMA);
            let c = Connection::open(dir.path().join("jobs.sqlite3")).unwrap();
            c.execute_batch(&old).unwrap();
            c.execute(
                "INSERT INTO jobs (id, owner, status, priority, created_ms, request, result, terrain_id, algorithm)
                 VALUES ('old', 'a', 'succeeded', 1, 5, '{}', ?1, 't', 'astar')",
                [old_json],
            )
            .unwrap();
        }
        let s = SqliteStore::open(dir.path()).unwrap();
        assert_eq!(
            s.get("old").unwrap().unwrap().result.as_deref(),
            Some(old_json)
        );
        let new_json = format!("{{\"points\":[{}]}}", vec!["[1.5,2.5,3.25]"; 400].join(","));
        s.insert(&job("new", 6), None).unwrap();
        s.finish("new", "succeeded", Some(7), 8, Some(&new_json), None)
            .unwrap();
        assert_eq!(
            s.get("new").unwrap().unwrap().result,
            Some(new_json.clone())
        );
        let listed = s.list("a", None, None, 10).unwrap();
        assert_eq!(listed[0].result.as_deref(), Some(old_json));
        assert_eq!(listed[1].result.as_deref(), Some(new_json.as_str()));
        let c = s.conn.lock();
        let stored: Vec<(String, i64)> = c
            .prepare("SELECT typeof(result), length(result) FROM jobs ORDER BY id")
            .unwrap()
            .query_map([], |r| Ok((r.get(0)?, r.get(1)?)))
            .unwrap()
            .collect::<rusqlite::Result<_>>()
            .unwrap();
        assert_eq!(stored[0].0, "blob");
        assert!(stored[0].1 * 20 < new_json.len() as i64, "{stored:?}");
        assert_eq!(stored[1], ("text".into(), old_json.chars().count() as i64));
    }

    #[test]
    fn idempotency_keys_are_unique_per_owner() {
        let dir = tempfile::tempdir().unwrap();
        let s = SqliteStore::open(dir.path()).unwrap();
        s.insert(&job("j0", 1), Some(("k", "h0"))).unwrap();
        assert_eq!(
            s.find_idempotent("a", "k").unwrap(),
            Some(("j0".into(), "h0".into()))
        );
        assert!(s.insert(&job("j1", 2), Some(("k", "h1"))).is_err());
        assert_eq!(s.find_idempotent("b", "k").unwrap(), None);
    }
}
