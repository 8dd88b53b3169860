//! The PostgreSQL store as the queue replicas share: claims with
//! `FOR UPDATE SKIP LOCKED`, leases, and `LISTEN/NOTIFY` for wake-ups,
//! cancellation and progress (channels `rp_jobs`, `rp_cancel`, `rp_progress`).

use super::postgres::{COLS, PgStore, pool_error, row};
use super::rows::{Claimed, Held, Notice, NoticeHandler, SharedQueue, StoreResult};
use futures_util::StreamExt;
use std::sync::Arc;
use std::time::Duration;
use tokio_postgres::{AsyncMessage, NoTls};

/// One statement, so a claim is one round trip: the next row (queued, or
/// running on a lease that ran out) by priority, the owner served longest ago,
/// then age, locked and skipped by concurrent claimers; the owner's turn moved to
/// the back; the row marked running on this node under a fresh lease. The lease
/// is timed by the database's clock, so replicas' clocks need not agree.
fn claim_sql() -> String {
    format!(
        "WITH next AS (
            SELECT j.id, j.owner FROM jobs j
            LEFT JOIN owner_turns t ON t.owner = j.owner
            WHERE j.status = 'queued' OR (j.status = 'running' AND j.lease_until < now())
            ORDER BY j.priority DESC, t.served NULLS FIRST, j.created_ms, j.id
            LIMIT 1
            FOR UPDATE OF j SKIP LOCKED
        ), turn AS (
            INSERT INTO owner_turns (owner, served)
            SELECT owner, nextval('owner_turn_seq') FROM next
            ON CONFLICT (owner) DO UPDATE SET served = EXCLUDED.served
        )
        UPDATE jobs SET status = 'running', started_ms = $1, node = $2, lease_token = $3,
            lease_until = now() + $4 * interval '1 millisecond', progress = 0
        FROM next WHERE jobs.id = next.id
        RETURNING {}",
        COLS.split(", ")
            .map(|c| format!("jobs.{c}"))
            .collect::<Vec<_>>()
            .join(", ")
    )
}

impl SharedQueue for PgStore {
    fn claim(&self, node: &str, started_ms: i64, lease_ms: i64) -> StoreResult<Option<Claimed>> {
        let node = node.to_string();
        let lease = uuid::Uuid::new_v4().to_string();
        self.with(move |c| async move {
            let st = c.prepare_cached(&claim_sql()).await?;
            let got = c
                .query_opt(&st, &[&started_ms, &node, &lease, &(lease_ms as f64)])
                .await?;
            got.map(|r| {
                Ok(Claimed {
                    job: row(&r)?,
                    lease,
                })
            })
            .transpose()
        })
    }

    fn renew(&self, leases: &[(String, String, i64)], lease_ms: i64) -> StoreResult<Vec<Held>> {
        if leases.is_empty() {
            return Ok(Vec::new());
        }
        let ids: Vec<String> = leases.iter().map(|l| l.0.clone()).collect();
        let tokens: Vec<String> = leases.iter().map(|l| l.1.clone()).collect();
        let progress: Vec<i64> = leases.iter().map(|l| l.2).collect();
        self.with(move |c| async move {
            let st = c
                .prepare_cached(
                    "UPDATE jobs SET lease_until = now() + $4 * interval '1 millisecond', progress = v.p
                     FROM unnest($1::text[], $2::text[], $3::bigint[]) AS v(id, tok, p)
                     WHERE jobs.id = v.id AND jobs.lease_token = v.tok AND jobs.status = 'running'
                     RETURNING jobs.lease_token, jobs.cancel_requested",
                )
                .await?;
            let rows = c
                .query(&st, &[&ids, &tokens, &progress, &(lease_ms as f64)])
                .await?;
            Ok(rows
                .iter()
                .map(|r| Held {
                    lease: r.get(0),
                    cancel_requested: r.get(1),
                })
                .collect())
        })
    }

    fn cancel_queued(&self, id: &str, finished_ms: i64, error: &str) -> StoreResult<bool> {
        let (id, error) = (id.to_string(), error.to_string());
        self.with(move |c| async move {
            let n = c
                .execute(
                    "UPDATE jobs SET status = 'cancelled', finished_ms = $2, error = $3
                     WHERE id = $1 AND status = 'queued'",
                    &[&id, &finished_ms, &error],
                )
                .await?;
            Ok(n == 1)
        })
    }

    fn request_cancel(&self, id: &str) -> StoreResult<bool> {
        let id = id.to_string();
        self.with(move |c| async move {
            let n = c
                .execute(
                    "WITH u AS (
                        UPDATE jobs SET cancel_requested = true
                        WHERE id = $1 AND status = 'running' RETURNING id
                     ) SELECT pg_notify('rp_cancel', id) FROM u",
                    &[&id],
                )
                .await?;
            Ok(n == 1)
        })
    }

    fn publish_progress(&self, progress: &[(String, u64)]) -> StoreResult<()> {
        if progress.is_empty() {
            return Ok(());
        }
        let payloads: Vec<String> = progress.iter().map(|(id, n)| format!("{id} {n}")).collect();
        self.with(move |c| async move {
            c.execute(
                "SELECT pg_notify('rp_progress', p) FROM unnest($1::text[]) AS p",
                &[&payloads],
            )
            .await?;
            Ok(())
        })
    }

    fn queued(&self) -> StoreResult<i64> {
        self.with(move |c| async move {
            let st = c
                .prepare_cached("SELECT COUNT(*) FROM jobs WHERE status = 'queued'")
                .await?;
            Ok(c.query_one(&st, &[]).await?.get(0))
        })
    }

    fn listen(&self, handler: NoticeHandler) -> StoreResult<()> {
        let url = self.url.clone();
        let handler: Arc<NoticeHandler> = Arc::new(handler);
        let (ready, first) = std::sync::mpsc::sync_channel(1);
        self.rt().spawn(async move {
            let mut ready = Some(ready);
            loop {
                let listened = listen_once(&url, &handler, &mut ready).await;
                if let Some(tx) = ready.take() {
                    // The first connection failed: the caller hears why.
                    let _ = tx.send(listened.map_err(|e| e.to_string()));
                    return;
                }
                tracing::warn!(error = ?listened.err(), "the notice connection was lost; reconnecting");
                tokio::time::sleep(Duration::from_millis(500)).await;
            }
        });
        first
            .recv()
            .map_err(|_| pool_error("the store's runtime stopped"))?
            .map_err(pool_error)
    }
}

/// Listens on one connection until it fails. `ready` is answered (and emptied)
/// once `LISTEN` has taken effect, so no notice sent after `listen` returns is
/// missed; after a reconnect the handler hears [`Notice::Reconnected`].
async fn listen_once(
    url: &str,
    handler: &Arc<NoticeHandler>,
    ready: &mut Option<std::sync::mpsc::SyncSender<Result<(), String>>>,
) -> Result<(), tokio_postgres::Error> {
    let (client, mut conn) = tokio_postgres::connect(url, NoTls).await?;
    let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel();
    // The connection delivers notices only while polled; a task of its own polls it.
    let driver = tokio::spawn(async move {
        let mut messages = futures_util::stream::poll_fn(move |cx| conn.poll_message(cx));
        while let Some(m) = messages.next().await {
            match m {
                Ok(AsyncMessage::Notification(n)) => {
                    let _ = tx.send((n.channel().to_string(), n.payload().to_string()));
                }
                Ok(_) => {}
                Err(e) => return Err(e),
            }
        }
        Ok(())
    });
    client
        .batch_execute("LISTEN rp_jobs; LISTEN rp_cancel; LISTEN rp_progress")
        .await?;
    match ready.take() {
        Some(tx) => {
            let _ = tx.send(Ok(()));
        }
        None => handler(Notice::Reconnected),
    }
    while let Some((channel, payload)) = rx.recv().await {
        let notice = match channel.as_str() {
            "rp_jobs" => Notice::Queued,
            "rp_cancel" => Notice::Cancel(payload),
            "rp_progress" => {
                let Some((id, n)) = payload.split_once(' ') else {
                    continue;
                };
                let Ok(n) = n.parse() else { continue };
                Notice::Progress(id.to_string(), n)
            }
            _ => continue,
        };
        handler(notice);
    }
    drop(client);
    match driver.await {
        Ok(r) => r,
        Err(_) => Ok(()),
    }
}
