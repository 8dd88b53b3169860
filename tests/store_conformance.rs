//! One suite for every job store: each case runs against SQLite (a temp dir) and
//! PostgreSQL (a database of its own, `rp_conf_<uuid>`, made through the one that
//! `ROVER_PLANNER_PG_URL` names and dropped afterwards).
//!
//! The PostgreSQL half never skips quietly: where no server answers it says so,
//! and with `ROVER_PLANNER_PG_TESTS=1` (as `.ci/run` sets it) or an explicit URL
//! it fails instead (`tests/pg_support`).

use rover_planner::jobs::cost_distance::StoredRaster;
use rover_planner::jobs::store::{
    Final, JobStore, Notice, PgStore, SharedQueue, SqliteStore, StoredJob,
};
use std::collections::BTreeMap;
use std::sync::Arc;

mod pg_support;
use pg_support::{TestDb, admin_url};

fn job(id: &str, owner: &str, created: i64) -> StoredJob {
    StoredJob {
        request: format!("{{\"n\":{created}}}"),
        terrain_id: "t".into(),
        algorithm: "astar".into(),
        ..StoredJob::queued(id, owner, created)
    }
}

fn done(id: &str, status: &'static str, started: i64, finished: i64) -> Final {
    Final {
        id: id.into(),
        status,
        started_ms: Some(started),
        finished_ms: finished,
        result: (status == "succeeded").then(|| format!("{{\"id\":\"{id}\"}}")),
        error: (status != "succeeded").then(|| "{\"type\":\"x\"}".to_string()),
        raster: None,
        node: Some("n1".into()),
        lease: None,
    }
}

fn ids(rows: &[StoredJob]) -> Vec<&str> {
    rows.iter().map(|j| j.id.as_str()).collect()
}

// ---- the cases: each takes a fresh, empty store ----

fn insert_and_get(s: &dyn JobStore) {
    let mut j = job("a1", "alice", 1_700_000_000_123);
    j.priority = 2;
    j.deadline_ms = Some(1_700_000_060_000);
    j.request = "{\"terrain\":{\"id\":\"é\"}, \"x\": [1,2]}".into();
    j.algorithm = "theta-star".into();
    j.terrain_id = "sha256:abc".into();
    s.insert(&j, None).unwrap();
    assert_eq!(s.get("a1").unwrap(), Some(j.clone()));
    assert_eq!(s.get("nope").unwrap(), None);
    // An id is a primary key.
    assert!(s.insert(&j, None).is_err());
}

fn list_pages_in_order(s: &dyn JobStore) {
    // Same created_ms for some, so the id breaks the tie (bytewise: "j10" < "j2").
    for (id, t) in [("j2", 5), ("j10", 5), ("j1", 3), ("j3", 9), ("j4", 9)] {
        s.insert(&job(id, "alice", t), None).unwrap();
    }
    s.insert(&job("b1", "bob", 4), None).unwrap();
    let all = s.list("alice", None, None, 100).unwrap();
    assert_eq!(ids(&all), ["j1", "j10", "j2", "j3", "j4"]);
    let first = s.list("alice", None, None, 2).unwrap();
    assert_eq!(ids(&first), ["j1", "j10"]);
    let last = first.last().unwrap();
    let next = s
        .list("alice", None, Some((last.created_ms, last.id.clone())), 2)
        .unwrap();
    assert_eq!(ids(&next), ["j2", "j3"]);
    s.finish_many(&[done("j3", "succeeded", 10, 11)]).unwrap();
    let ok = s.list("alice", Some("succeeded"), None, 10).unwrap();
    assert_eq!(ids(&ok), ["j3"]);
    let queued = s.list("alice", Some("queued"), None, 10).unwrap();
    assert_eq!(ids(&queued), ["j1", "j10", "j2", "j4"]);
    assert_eq!(ids(&s.list("bob", None, None, 10).unwrap()), ["b1"]);
    assert!(s.list("carol", None, None, 10).unwrap().is_empty());
}

fn idempotency_keys_per_owner(s: &dyn JobStore) {
    s.insert(&job("k0", "alice", 1), Some(("key", "h0")))
        .unwrap();
    assert_eq!(
        s.find_idempotent("alice", "key").unwrap(),
        Some(("k0".into(), "h0".into()))
    );
    // The same owner cannot use the key twice, another owner can.
    assert!(
        s.insert(&job("k1", "alice", 2), Some(("key", "h1")))
            .is_err()
    );
    assert_eq!(s.get("k1").unwrap(), None, "the refused row is not there");
    s.insert(&job("k2", "bob", 3), Some(("key", "h2"))).unwrap();
    assert_eq!(
        s.find_idempotent("bob", "key").unwrap(),
        Some(("k2".into(), "h2".into()))
    );
    assert_eq!(s.find_idempotent("alice", "other").unwrap(), None);
    assert_eq!(s.find_idempotent("carol", "key").unwrap(), None);
}

fn finish_one(s: &dyn JobStore) {
    s.insert(&job("f1", "alice", 1), None).unwrap();
    s.insert(&job("f2", "alice", 2), None).unwrap();
    s.finish("f1", "succeeded", Some(5), 9, Some("{\"ok\":true}"), None)
        .unwrap();
    let f1 = s.get("f1").unwrap().unwrap();
    assert_eq!(f1.status, "succeeded");
    assert_eq!((f1.started_ms, f1.finished_ms), (Some(5), Some(9)));
    assert_eq!(f1.result.as_deref(), Some("{\"ok\":true}"));
    assert_eq!(f1.error, None);
    // Cancelled before it started: no start time, an error and no result.
    s.finish("f2", "cancelled", None, 7, None, Some("{\"type\":\"c\"}"))
        .unwrap();
    let f2 = s.get("f2").unwrap().unwrap();
    assert_eq!((f2.status.as_str(), f2.started_ms), ("cancelled", None));
    assert_eq!(f2.error.as_deref(), Some("{\"type\":\"c\"}"));
    // The request and the rest of the row are untouched.
    assert_eq!(f2.request, job("f2", "alice", 2).request);
}

fn finish_many_with_rasters(s: &dyn JobStore) {
    for i in 0..30 {
        s.insert(&job(&format!("m{i:02}"), "alice", i), None)
            .unwrap();
    }
    let raster = StoredRaster {
        rows: 2,
        cols: 3,
        cost: vec![0.0, 1.5, f64::INFINITY, 2.25, 1e300, -0.5],
        from: vec![254, 13, 255, 7, 12, 18],
    };
    let rows: Vec<Final> = (0..30)
        .map(|i| {
            let status = ["succeeded", "failed", "cancelled"][i % 3];
            let mut f = done(&format!("m{i:02}"), status, 100 + i as i64, 200 + i as i64);
            if i == 3 {
                f.raster = Some(raster.clone());
            }
            f
        })
        .collect();
    s.finish_many(&rows).unwrap();
    s.finish_many(&[]).unwrap();
    for r in &rows {
        let j = s.get(&r.id).unwrap().unwrap();
        assert_eq!(j.status, r.status);
        assert_eq!(j.node.as_deref(), Some("n1"));
        assert_eq!(
            (j.started_ms, j.finished_ms),
            (r.started_ms, Some(r.finished_ms))
        );
        assert_eq!((&j.result, &j.error), (&r.result, &r.error));
    }
    assert_eq!(s.raster("m03").unwrap(), Some(raster.clone()));
    assert_eq!(s.raster("m04").unwrap(), None);
    assert_eq!(s.raster("nope").unwrap(), None);
    // Committing a raster again replaces it.
    let mut again = rows[3].clone();
    let mut other = raster;
    other.cost[0] = 42.0;
    again.raster = Some(other.clone());
    s.finish_many(&[again]).unwrap();
    assert_eq!(s.raster("m03").unwrap(), Some(other));
}

fn unfinished_and_reset(s: &dyn JobStore) {
    for (id, t) in [("u3", 30), ("u1", 10), ("u2", 20), ("u4", 40)] {
        s.insert(&job(id, "alice", t), None).unwrap();
    }
    s.insert(&job("v1", "bob", 15), None).unwrap();
    s.finish_many(&[done("u2", "succeeded", 21, 22)]).unwrap();
    assert_eq!(ids(&s.unfinished().unwrap()), ["u1", "v1", "u3", "u4"]);
    // A queued job stays queued when reset.
    s.finish_reset("u1").unwrap();
    let u1 = s.get("u1").unwrap().unwrap();
    assert_eq!((u1.status.as_str(), u1.started_ms), ("queued", None));
    // A finished one is not put back.
    s.finish_reset("u2").unwrap();
    assert_eq!(s.get("u2").unwrap().unwrap().status, "succeeded");
}

fn purge_and_count(s: &dyn JobStore) {
    for i in 0..10 {
        s.insert(&job(&format!("p{i}"), "alice", i), None).unwrap();
    }
    let mut rows: Vec<Final> = (0..6)
        .map(|i| done(&format!("p{i}"), "succeeded", 100, 1_000 + i))
        .collect();
    rows[1].raster = Some(StoredRaster {
        rows: 1,
        cols: 1,
        cost: vec![3.0],
        from: vec![254],
    });
    rows[5].status = "failed";
    s.finish_many(&rows).unwrap();
    let counts: BTreeMap<String, i64> = s.count_by_status().unwrap().into_iter().collect();
    assert_eq!(
        counts,
        BTreeMap::from([
            ("failed".into(), 1),
            ("queued".into(), 4),
            ("succeeded".into(), 5)
        ])
    );
    // Finished before 1_003: p0, p1, p2; the unfinished ones stay whatever their age.
    assert_eq!(s.purge_finished_before(1_003).unwrap(), 3);
    assert_eq!(s.get("p1").unwrap(), None);
    assert_eq!(
        s.raster("p1").unwrap(),
        None,
        "the raster goes with its job"
    );
    assert!(s.get("p3").unwrap().is_some() && s.get("p9").unwrap().is_some());
    assert_eq!(s.purge_finished_before(1_003).unwrap(), 0);
    let total: i64 = s.count_by_status().unwrap().iter().map(|c| c.1).sum();
    assert_eq!(total, 7);
}

fn delete_unacknowledged(s: &dyn JobStore) {
    s.insert(&job("d1", "alice", 1), Some(("k", "h"))).unwrap();
    s.insert(&job("d2", "alice", 2), None).unwrap();
    s.delete("d1").unwrap();
    s.delete("never").unwrap();
    assert_eq!(s.get("d1").unwrap(), None);
    // Its idempotency key is free again.
    assert_eq!(s.find_idempotent("alice", "k").unwrap(), None);
    s.insert(&job("d3", "alice", 3), Some(("k", "h3"))).unwrap();
    assert_eq!(ids(&s.list("alice", None, None, 10).unwrap()), ["d2", "d3"]);
}

/// Owners see only their own rows: in lists, in idempotency look-ups, and in the
/// owner a row carries (what the service checks before showing a job).
fn ownership(s: &dyn JobStore) {
    s.insert(&job("o1", "alice", 1), Some(("same", "ha")))
        .unwrap();
    s.insert(&job("o2", "bob", 2), Some(("same", "hb")))
        .unwrap();
    assert_eq!(s.get("o1").unwrap().unwrap().owner, "alice");
    assert_eq!(s.get("o2").unwrap().unwrap().owner, "bob");
    assert_eq!(ids(&s.list("alice", None, None, 10).unwrap()), ["o1"]);
    assert_eq!(ids(&s.list("bob", None, None, 10).unwrap()), ["o2"]);
    assert_eq!(
        s.find_idempotent("alice", "same").unwrap().map(|x| x.0),
        Some("o1".into())
    );
    assert_eq!(
        s.find_idempotent("bob", "same").unwrap().map(|x| x.0),
        Some("o2".into())
    );
}

/// The store is shared by threads (planner threads, the committer, handlers).
fn concurrent_writers(s: Arc<dyn JobStore>) {
    let threads: Vec<_> = (0..8)
        .map(|t| {
            let s = s.clone();
            std::thread::spawn(move || {
                for i in 0..25 {
                    let id = format!("c{t}-{i:02}");
                    s.insert(&job(&id, &format!("owner{t}"), i), None).unwrap();
                    if i % 2 == 0 {
                        s.finish_many(&[done(&id, "succeeded", i, i + 1)]).unwrap();
                    }
                }
            })
        })
        .collect();
    for t in threads {
        t.join().unwrap();
    }
    let counts: BTreeMap<String, i64> = s.count_by_status().unwrap().into_iter().collect();
    assert_eq!(
        counts,
        BTreeMap::from([("queued".into(), 8 * 12), ("succeeded".into(), 8 * 13)])
    );
    assert_eq!(s.list("owner3", None, None, 100).unwrap().len(), 25);
}

// ---- the two stores ----

fn sqlite() -> (Arc<dyn JobStore>, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let s = SqliteStore::open(dir.path()).unwrap();
    (Arc::new(s), dir)
}

fn postgres() -> Option<(Arc<dyn JobStore>, TestDb)> {
    let db = TestDb::new(&admin_url()?);
    let s = PgStore::connect(&db.url).unwrap();
    Some((Arc::new(s), db))
}

macro_rules! conformance {
    ($($case:ident),* $(,)?) => {
        mod sqlite_store {
            $(
                #[test]
                fn $case() {
                    let (s, _dir) = super::sqlite();
                    super::$case(&*s);
                }
            )*
        }
        mod postgres_store {
            $(
                #[test]
                fn $case() {
                    if let Some((s, _db)) = super::postgres() {
                        super::$case(&*s);
                    }
                }
            )*
        }
    };
}

conformance!(
    insert_and_get,
    list_pages_in_order,
    idempotency_keys_per_owner,
    finish_one,
    finish_many_with_rasters,
    unfinished_and_reset,
    purge_and_count,
    delete_unacknowledged,
    ownership,
);

#[test]
fn sqlite_concurrent_writers() {
    let (s, _dir) = sqlite();
    concurrent_writers(s);
}

#[test]
fn postgres_concurrent_writers() {
    if let Some((s, _db)) = postgres() {
        concurrent_writers(s);
    }
}

/// Jobs outlive the store: a second store over the same database (a restart, or
/// another replica) reads what the first wrote.
#[test]
fn postgres_rows_are_shared_by_stores_on_one_database() {
    let Some(url) = admin_url() else { return };
    let db = TestDb::new(&url);
    let a = PgStore::connect(&db.url).unwrap();
    a.insert(&job("s1", "alice", 1), None).unwrap();
    let b = PgStore::connect(&db.url).unwrap();
    assert_eq!(b.get("s1").unwrap(), Some(job("s1", "alice", 1)));
    b.finish_many(&[done("s1", "succeeded", 2, 3)]).unwrap();
    drop(b);
    assert_eq!(a.get("s1").unwrap().unwrap().status, "succeeded");
}

/// Replicas starting at once: the advisory lock lets one apply the migrations;
/// the others find the schema current, and nothing is applied twice.
#[test]
fn postgres_migrations_apply_once_under_the_lock() {
    let Some(url) = admin_url() else { return };
    let db = TestDb::new(&url);
    let applied: Vec<Vec<i64>> = std::thread::scope(|sc| {
        let hs: Vec<_> = (0..4)
            .map(|_| sc.spawn(|| PgStore::migrate_url(&db.url).unwrap()))
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let mut all: Vec<i64> = applied.iter().flatten().copied().collect();
    all.sort_unstable();
    let expected: Vec<i64> = rover_planner::jobs::store::MIGRATIONS
        .iter()
        .map(|m| m.version)
        .collect();
    assert_eq!(
        all, expected,
        "each version applied exactly once: {applied:?}"
    );
    assert_eq!(PgStore::migrate_url(&db.url).unwrap(), Vec::<i64>::new());
    // The store opens on the migrated schema and works.
    let s = PgStore::connect(&db.url).unwrap();
    s.insert(&job("m1", "alice", 1), None).unwrap();
    assert!(s.get("m1").unwrap().is_some());
}

// ---- the shared queue (PostgreSQL only: SQLite's queue is in memory) ----

fn pg_queue() -> Option<(Arc<PgStore>, TestDb)> {
    let db = TestDb::new(&admin_url()?);
    let s = PgStore::connect(&db.url).unwrap();
    Some((Arc::new(s), db))
}

fn claim_id(q: &PgStore, node: &str) -> Option<String> {
    q.claim(node, 1, 60_000).unwrap().map(|c| c.job.id)
}

#[test]
fn postgres_claims_by_priority_then_owner_turns_then_age() {
    let Some((q, _db)) = pg_queue() else { return };
    for (id, owner, t, prio) in [
        ("a1", "alice", 1, 1),
        ("a2", "alice", 2, 1),
        ("a3", "alice", 3, 1),
        ("b1", "bob", 4, 1),
        ("c1", "carol", 5, 2),
        ("l1", "bob", 0, 0),
    ] {
        let mut j = job(id, owner, t);
        j.priority = prio;
        q.insert(&j, None).unwrap();
    }
    let order: Vec<String> = std::iter::from_fn(|| claim_id(&q, "n1")).collect();
    // High first; then alice's oldest, bob's turn before alice's second, and the
    // low-priority job last although it is the oldest.
    assert_eq!(order, ["c1", "a1", "b1", "a2", "a3", "l1"]);
    let row = q.get("a1").unwrap().unwrap();
    assert_eq!(
        (row.status.as_str(), row.node.as_deref()),
        ("running", Some("n1"))
    );
    assert_eq!(row.started_ms, Some(1));
}

#[test]
fn postgres_concurrent_claimers_take_each_job_once() {
    let Some((q, _db)) = pg_queue() else { return };
    for i in 0..60 {
        q.insert(&job(&format!("j{i:02}"), &format!("o{}", i % 4), i), None)
            .unwrap();
    }
    let got: Vec<Vec<String>> = std::thread::scope(|sc| {
        let hs: Vec<_> = (0..6)
            .map(|t| {
                let q = &q;
                sc.spawn(move || {
                    std::iter::from_fn(|| claim_id(q, &format!("n{t}"))).collect::<Vec<_>>()
                })
            })
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let mut all: Vec<String> = got.iter().flatten().cloned().collect();
    all.sort();
    let expected: Vec<String> = (0..60).map(|i| format!("j{i:02}")).collect();
    assert_eq!(all, expected, "every job claimed exactly once");
    assert!(got.iter().filter(|g| !g.is_empty()).count() >= 2);
}

#[test]
fn postgres_an_expired_lease_is_taken_over_and_its_old_holder_cannot_finish() {
    let Some((q, _db)) = pg_queue() else { return };
    q.insert(&job("x", "alice", 1), None).unwrap();
    let first = q.claim("n1", 10, 300).unwrap().unwrap();
    assert_eq!(q.claim("n2", 11, 300).unwrap(), None, "held: not claimable");
    // n1 renews while it runs: still held after twice the lease.
    for _ in 0..6 {
        std::thread::sleep(std::time::Duration::from_millis(100));
        let held = q
            .renew(&[("x".into(), first.lease.clone(), 7)], 300)
            .unwrap();
        assert_eq!(held.len(), 1);
        assert!(!held[0].cancel_requested);
    }
    assert_eq!(q.claim("n2", 12, 300).unwrap(), None);
    assert_eq!(q.get("x").unwrap().unwrap().progress, Some(7));
    // n1 stops renewing (it died, or was cut off): n2 takes the job over.
    std::thread::sleep(std::time::Duration::from_millis(450));
    let second = q.claim("n2", 20, 60_000).unwrap().unwrap();
    assert_eq!(second.job.id, "x");
    assert_ne!(second.lease, first.lease);
    assert_eq!(q.get("x").unwrap().unwrap().node.as_deref(), Some("n2"));
    // The old holder learns it lost the lease, and its result is not written.
    assert!(
        q.renew(&[("x".into(), first.lease.clone(), 9)], 300)
            .unwrap()
            .is_empty()
    );
    let mut stale = done("x", "succeeded", 10, 30);
    stale.result = Some("{\"from\":\"n1\"}".into());
    stale.lease = Some(first.lease);
    q.finish_many(&[stale]).unwrap();
    let row = q.get("x").unwrap().unwrap();
    assert_eq!((row.status.as_str(), row.result), ("running", None));
    let mut fresh = done("x", "succeeded", 20, 40);
    fresh.node = Some("n2".into());
    fresh.lease = Some(second.lease);
    q.finish_many(&[fresh.clone()]).unwrap();
    let row = q.get("x").unwrap().unwrap();
    assert_eq!(row.status, "succeeded");
    assert_eq!(row.result, fresh.result);
    assert_eq!(row.node.as_deref(), Some("n2"));
    // A finished job is claimed by nobody.
    assert_eq!(q.claim("n3", 50, 300).unwrap(), None);
}

#[test]
fn postgres_cancel_queued_and_running() {
    let Some((q, _db)) = pg_queue() else { return };
    q.insert(&job("q", "alice", 1), None).unwrap();
    q.insert(&job("r", "alice", 2), None).unwrap();
    assert!(q.cancel_queued("q", 5, "{}").unwrap());
    assert_eq!(q.get("q").unwrap().unwrap().status, "cancelled");
    assert!(!q.cancel_queued("q", 6, "{}").unwrap(), "not twice");
    assert!(!q.request_cancel("q").unwrap(), "not running");
    let c = q.claim("n1", 3, 60_000).unwrap().unwrap();
    assert_eq!(c.job.id, "r");
    assert!(!q.cancel_queued("r", 7, "{}").unwrap(), "it runs");
    assert!(q.request_cancel("r").unwrap());
    let held = q.renew(&[("r".into(), c.lease, 0)], 60_000).unwrap();
    assert!(
        held[0].cancel_requested,
        "the runner hears it with its lease"
    );
    assert!(q.get("r").unwrap().unwrap().cancel_requested);
}

#[test]
fn postgres_notices_reach_listeners() {
    let Some((q, db)) = pg_queue() else { return };
    // The listener on another store, as on another replica.
    let other = PgStore::connect(&db.url).unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    other
        .listen(Box::new(move |n| {
            let _ = tx.send(n);
        }))
        .unwrap();
    let next = || rx.recv_timeout(std::time::Duration::from_secs(5)).unwrap();
    q.insert(&job("n", "alice", 1), None).unwrap();
    assert_eq!(next(), Notice::Queued);
    let c = q.claim("n1", 2, 60_000).unwrap().unwrap();
    let t0 = std::time::Instant::now();
    assert!(q.request_cancel(&c.job.id).unwrap());
    assert_eq!(next(), Notice::Cancel("n".into()));
    assert!(t0.elapsed() < std::time::Duration::from_millis(200));
    q.publish_progress(&[("n".into(), 1234), ("m".into(), 5)])
        .unwrap();
    assert_eq!(next(), Notice::Progress("n".into(), 1234));
    assert_eq!(next(), Notice::Progress("m".into(), 5));
    assert_eq!(q.queued().unwrap(), 0);
    q.insert(&job("n2", "alice", 3), None).unwrap();
    assert_eq!(q.queued().unwrap(), 1);
}
