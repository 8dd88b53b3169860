//! The SQLite store's checkpoint thread: it copies the WAL back into the database
//! beside the writer, syncs what it copied, and starts the log over at its bound.
//! Its errors have no caller to go to; they are counted (`/metrics`,
//! `store_errors_total{op="checkpoint"|"fsync"}`) and logged.

use crate::jobs::metrics::StoreErrors;
use rusqlite::Connection;
use std::path::Path;
use std::sync::mpsc::{RecvTimeoutError, Sender};

/// SQLite's own busy handler sleeps 1, 2, 5, 10 ... ms between tries; the locks
/// here are held for well under a millisecond, so try again every 50 us, for 5 s.
pub(super) fn brief_waits(tries: i32) -> bool {
    std::thread::sleep(std::time::Duration::from_micros(50));
    tries < 100_000
}

/// A file-system failure as the store's error type.
pub(super) fn io_error(what: &dyn std::fmt::Display, e: std::io::Error) -> rusqlite::Error {
    rusqlite::Error::InvalidPath(format!("{what}: {e}").into())
}

/// How often the checkpoint thread copies the WAL back into the database.
pub(super) const CHECKPOINT_EVERY: std::time::Duration = std::time::Duration::from_millis(100);

/// Runs one checkpoint in `mode`: (busy, frames in the WAL, frames copied back).
pub(super) fn checkpoint(c: &Connection, mode: &str) -> rusqlite::Result<(i64, i64, i64)> {
    c.query_row(&format!("PRAGMA wal_checkpoint({mode})"), [], |r| {
        Ok((r.get(0)?, r.get(1)?, r.get(2)?))
    })
}

/// When the checkpoint thread starts the WAL over. SQLite starts a log over at
/// the first commit after a checkpoint has copied every frame back; when writes
/// pause, the thread's next PASSIVE pass does that by itself. Under steady writes
/// no pass ever catches up, so at its bound the thread runs a RESTART checkpoint,
/// which holds writers off for the last copy and its fsyncs (1.5-8 ms here), and
/// submissions wait that long. Until then a long WAL costs disk, not time: copying
/// runs beside the writer, and readers look only at the frames not yet copied.
/// (Restarting at 2,000 pages, as SQLite's own checkpoint did, held writers
/// 5-14 ms five times a second at 1,050 jobs/s: a p99 submit latency of 15-20 ms
/// instead of 6-12.)
#[derive(Debug)]
struct WalKeeper {
    max_frames: i64,
    /// The WAL length at the last restart: it stays put until the next commit.
    restarted_at: Option<i64>,
}

impl WalKeeper {
    fn new(max_frames: i64) -> Self {
        Self {
            max_frames,
            restarted_at: None,
        }
    }

    /// After a pass that found `log` frames: whether to restart the WAL now.
    fn after_pass(&mut self, log: i64) -> bool {
        log >= self.max_frames && self.restarted_at != Some(log)
    }

    fn restarted(&mut self, log: i64) {
        self.restarted_at = Some(log);
    }
}

/// Starts the thread for the database at `path`; it runs until the returned
/// sender is dropped.
pub(super) fn start(
    path: &Path,
    max_frames: i64,
    errors: StoreErrors,
) -> rusqlite::Result<Sender<()>> {
    let checkpoints = Connection::open(path)?;
    checkpoints.busy_handler(Some(brief_waits))?;
    let db = std::fs::File::open(path).map_err(|e| io_error(&path.display(), e))?;
    let (stop, stopped) = std::sync::mpsc::channel::<()>();
    let checkpointer = move || {
        let mut keeper = WalKeeper::new(max_frames);
        // A PASSIVE pass copies what it can without waiting for, or blocking,
        // anyone. It syncs the WAL, but the database only when it copied the
        // whole WAL, which under steady writes it never does: the copied pages
        // would pile up for the restart's fsync to write (84 ms for 300 MB
        // here), with writers held off. So the database is synced here after
        // each pass that copied new pages (`copied` counts from the WAL's start).
        let mut synced = 0;
        let mut pass = || {
            let (_, log, copied) = checkpoint(&checkpoints, "PASSIVE")
                .inspect_err(|e| errors.record("checkpoint", e))?;
            if copied > 0 && copied != synced {
                match db.sync_data() {
                    Ok(()) => synced = copied,
                    // Tried again after the next pass.
                    Err(e) => errors.record("fsync", &e),
                }
            }
            rusqlite::Result::<i64>::Ok(log)
        };
        while let Err(RecvTimeoutError::Timeout) = stopped.recv_timeout(CHECKPOINT_EVERY) {
            let Ok(log) = pass() else { continue };
            if keeper.after_pass(log) {
                // What landed during the first pass, then the short remainder with
                // writers held off, so that the next commit starts the log over.
                if pass().is_err() {
                    continue;
                }
                match checkpoint(&checkpoints, "RESTART") {
                    Ok((0, now, _)) => keeper.restarted(now),
                    // Busy: a reader held the log; the next pass tries again.
                    Ok(_) => {}
                    Err(e) => errors.record("checkpoint", &e),
                }
            }
        }
    };
    std::thread::Builder::new()
        .name("job-checkpoint".into())
        .spawn(checkpointer)
        .map_err(|e| io_error(&"checkpoint thread", e))?;
    Ok(stop)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_wal_restarts_once_at_its_bound() {
        let mut k = WalKeeper::new(1_000);
        assert!(!k.after_pass(100));
        assert!(!k.after_pass(999));
        assert!(k.after_pass(1_000));
        k.restarted(1_020);
        // The log keeps its length until the next commit: no second restart.
        assert!(!k.after_pass(1_020));
        // Commits start it over, and it grows to the bound again.
        assert!(!k.after_pass(30));
        assert!(k.after_pass(1_500));
    }

    /// A file that is no database: every pass fails, and each failure is counted.
    #[test]
    fn failed_checkpoints_are_counted() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("jobs.sqlite3");
        std::fs::write(&path, vec![0x5a; 8192]).unwrap();
        let errors = StoreErrors::default();
        let stop = start(&path, 64, errors.clone()).unwrap();
        let t0 = std::time::Instant::now();
        while errors.count("checkpoint") < 2 {
            assert!(t0.elapsed().as_secs() < 10, "no failure counted in 10 s");
            std::thread::sleep(CHECKPOINT_EVERY);
        }
        drop(stop);
        assert_eq!(errors.count("fsync"), 0);
    }
}
