//! What owners see of their jobs: a job's view (from memory while it is queued or
//! running, from the store after), waiting for one, and listing them.

use super::state::{Active, Service};
use crate::field::FieldError;
use crate::jobs::job::{JobPage, JobProgress, JobStatus, JobView, Priority};
use crate::jobs::problem::Problem;
use crate::jobs::store::rows::StoredJob;
use serde_json::value::RawValue;
use std::time::{Duration, UNIX_EPOCH};
use uuid::Uuid;

/// How often [`Service::wait`] reads a job that runs on another replica.
const REMOTE_POLL: Duration = Duration::from_millis(25);

fn rfc3339(ms: i64) -> String {
    let t = UNIX_EPOCH + Duration::from_millis(ms.max(0) as u64);
    humantime::format_rfc3339_millis(t).to_string()
}

impl Service {
    fn view_of_row(&self, row: StoredJob, with_result: bool) -> JobView {
        let status = JobStatus::parse(&row.status).unwrap_or(JobStatus::Failed);
        // A job running on another replica: its progress as last heard from it
        // (`LISTEN`), else as it last wrote it with its lease.
        let remote = (status == JobStatus::Running)
            .then(|| {
                let r = self.inner.replica.as_ref()?;
                let id = Uuid::parse_str(&row.id).ok()?;
                r.remote_progress.lock().get(&id).map(|p| p.0)
            })
            .flatten()
            .or_else(|| row.progress.map(|p| p.max(0) as u64));
        let result = if with_result {
            row.result.and_then(|r| RawValue::from_string(r).ok())
        } else {
            None
        };
        let error = row
            .error
            .and_then(|e| serde_json::from_str::<Problem>(&e).ok());
        // Only `stats.expanded` is wanted: a typed skim skips the rest of the result
        // without building a tree of it (this runs on every poll of a finished job).
        #[derive(serde::Deserialize)]
        struct Expanded {
            expanded: u64,
        }
        #[derive(serde::Deserialize)]
        struct Skim {
            stats: Option<Expanded>,
        }
        let expanded = result
            .as_ref()
            .and_then(|r| serde_json::from_str::<Skim>(r.get()).ok())
            .and_then(|v| v.stats)
            .map_or(0, |s| s.expanded);
        let expanded = if status.is_final() {
            expanded
        } else {
            remote.unwrap_or(0)
        };
        JobView {
            id: row.id,
            status,
            priority: Priority::from_level(row.priority),
            algorithm: row.algorithm,
            created_at: rfc3339(row.created_ms),
            started_at: row.started_ms.map(rfc3339),
            finished_at: row.finished_ms.map(rfc3339),
            deadline_at: row.deadline_ms.map(rfc3339),
            progress: JobProgress { expanded },
            terrain_id: row.terrain_id,
            result,
            error,
            cancel_requested: row.cancel_requested && !status.is_final(),
            node: row.node,
        }
    }

    fn view_of_active(&self, id: &Uuid, a: &Active) -> JobView {
        JobView {
            id: id.to_string(),
            status: a.status,
            priority: a.priority,
            algorithm: a.algorithm.clone(),
            created_at: rfc3339(a.created_ms),
            started_at: a.started_ms.map(rfc3339),
            finished_at: None,
            deadline_at: a.deadline_ms.map(rfc3339),
            progress: JobProgress {
                expanded: a.budget.progress.get(),
            },
            terrain_id: a.job.terrain().id.clone(),
            result: None,
            error: None,
            cancel_requested: a.budget.cancel.is_cancelled(),
            node: (a.status == JobStatus::Running).then(|| self.inner.config.node_name.clone()),
        }
    }

    /// A job as its owner sees it; another owner's job does not exist for them.
    pub fn get(&self, owner: &str, id: &Uuid) -> Option<JobView> {
        if let Some(a) = self.inner.active.lock().get(id) {
            return (a.owner == owner).then(|| self.view_of_active(id, a));
        }
        let row = self.inner.store.get(&id.to_string());
        let row = self
            .inner
            .metrics
            .store_errors
            .check("read", row)
            .flatten()?;
        (row.owner == owner).then(|| self.view_of_row(row, true))
    }

    /// Waits until a job is finished or `wait` passes; returns its view either way.
    pub async fn wait(&self, owner: &str, id: &Uuid, wait: Duration) -> Option<JobView> {
        let end = tokio::time::Instant::now() + wait;
        loop {
            let done = self.inner.active.lock().get(id).map(|a| a.done.clone());
            if let Some(done) = done {
                let notified = done.notified();
                tokio::pin!(notified);
                notified.as_mut().enable();
                // Re-check after registering, so a finish in between is not missed.
                if self.inner.active.lock().contains_key(id) {
                    let _ = tokio::time::timeout_at(end, notified).await;
                }
                return self.get(owner, id);
            }
            let view = self.get(owner, id)?;
            let now = tokio::time::Instant::now();
            // Over a shared store a job not held here may run on another replica:
            // read it again until it is done.
            if self.inner.replica.is_none() || view.status.is_final() || now >= end {
                return Some(view);
            }
            tokio::time::sleep(REMOTE_POLL.min(end - now)).await;
        }
    }

    /// An owner's jobs, oldest first, optionally by status; `page_token` continues.
    pub fn list(
        &self,
        owner: &str,
        status: Option<JobStatus>,
        limit: usize,
        page_token: Option<&str>,
    ) -> Result<JobPage, Problem> {
        let after = match page_token {
            None => None,
            Some(t) => {
                let (ms, id) = t
                    .split_once('_')
                    .and_then(|(ms, id)| Some((ms.parse::<i64>().ok()?, id.to_string())))
                    .ok_or_else(|| {
                        Problem::invalid(vec![FieldError::new(
                            "page_token",
                            "not a token this server issued",
                        )])
                    })?;
                Some((ms, id))
            }
        };
        let rows = self
            .inner
            .store
            .list(owner, status.map(JobStatus::as_str), after, limit + 1)
            .map_err(|e| Problem::internal(format!("cannot list jobs: {e}")))?;
        let more = rows.len() > limit;
        let rows: Vec<StoredJob> = rows.into_iter().take(limit).collect();
        let next_page_token = more.then(|| {
            let last = rows.last().expect("a full page has a last row");
            format!("{}_{}", last.created_ms, last.id)
        });
        let active = self.inner.active.lock();
        let jobs = rows
            .into_iter()
            .map(|row| {
                match Uuid::parse_str(&row.id)
                    .ok()
                    .and_then(|id| active.get(&id).map(|a| (id, a)))
                {
                    Some((id, a)) => self.view_of_active(&id, a),
                    None => self.view_of_row(row, false),
                }
            })
            .collect();
        Ok(JobPage {
            jobs,
            next_page_token,
        })
    }
}
