//! A finished job's result as its owner may read it, and what a reachability job
//! keeps beside its result: the raster, and the path to any of its cells, made
//! from the stored predecessors with no new search.

use super::state::Service;
use crate::field::FieldError;
use crate::jobs::cost_distance::{ReachabilityResult, StoredRaster};
use crate::jobs::job::{JobResult, JobStatus, JobView};
use crate::jobs::problem::Problem;
use crate::jobs::request::JobRequest;
use crate::jobs::tasks::Task;
use crate::plan::Location;
use crate::plan::grid::reach::path_in;
use crate::plan::grid::reach_path::{RasterSearch, path_output};
use crate::plan::grid::setup::Connectivity;
use crate::plan::objective::PathCosts;
use crate::plan::prepare::location_cell;
use crate::rover::SimulationSettings;
use serde_json::value::RawValue;
use uuid::Uuid;

impl Service {
    /// A succeeded job's view and result; a 404 for another owner's or no job, a
    /// 409 while it runs (`not-finished`) or when it has none (`no-result`).
    pub fn succeeded(&self, owner: &str, id: &Uuid) -> Result<(JobView, Box<RawValue>), Problem> {
        let view = self
            .get(owner, id)
            .ok_or_else(|| Problem::not_found("job", &id.to_string()))?;
        match (view.status, view.result.clone()) {
            (JobStatus::Succeeded, Some(raw)) => Ok((view, raw)),
            (JobStatus::Queued | JobStatus::Running, _) => {
                let mut p = Problem::new(
                    "not-finished",
                    "The job has not finished",
                    409,
                    format!(
                        "job {id} is {}; poll GET /v1/jobs/{id}",
                        view.status.as_str()
                    ),
                );
                p.retry_after_s = Some(1);
                Err(p)
            }
            (status, _) => Err(Problem::new(
                "no-result",
                "The job has no result",
                409,
                format!("job {id} is {}; see its error", status.as_str()),
            )),
        }
    }

    /// The request job `id` was made from, as stored (its zones and limits draw
    /// its figures).
    pub fn stored_request(&self, id: &str) -> Result<JobRequest, Problem> {
        let row = self
            .inner
            .store
            .get(id)
            .map_err(|e| Problem::internal(format!("the job cannot be read: {e}")))?
            .ok_or_else(|| Problem::not_found("job", id))?;
        JobRequest::from_json(row.request.as_bytes())
            .map_err(|_| Problem::internal("the stored request no longer decodes"))
    }

    /// A succeeded reachability job's result and raster; 409 `no-raster` for
    /// another task's job.
    pub fn job_raster(
        &self,
        owner: &str,
        id: &Uuid,
    ) -> Result<(JobView, ReachabilityResult, StoredRaster), Problem> {
        let (view, raw) = self.succeeded(owner, id)?;
        let (result, raster) = self.raster_of(&view, &raw)?;
        Ok((view, result, raster))
    }

    /// The result and raster of a succeeded job already read ([`Service::succeeded`]);
    /// 409 `no-raster` for another task's job.
    pub fn raster_of(
        &self,
        view: &JobView,
        raw: &RawValue,
    ) -> Result<(ReachabilityResult, StoredRaster), Problem> {
        let id = &view.id;
        let no_raster = || {
            Problem::new(
                "no-raster",
                "The job has no cost raster",
                409,
                format!("job {id} is not a `task: reachability` job; only those keep a raster"),
            )
        };
        let result: ReachabilityResult =
            serde_json::from_str(raw.get()).map_err(|_| no_raster())?;
        let raster = self
            .inner
            .store
            .raster(id)
            .map_err(|e| Problem::internal(format!("the raster cannot be read: {e}")))?
            .ok_or_else(no_raster)?;
        Ok((result, raster))
    }

    /// The optimal path from the sources of reachability job `id` to `to`, as a
    /// path job's result (simulated when `simulate` is given).
    pub fn raster_path(
        &self,
        owner: &str,
        id: &Uuid,
        to: &Location,
        field: &str,
        simulate: Option<SimulationSettings>,
    ) -> Result<JobResult, Problem> {
        let (_, result, raster) = self.job_raster(owner, id)?;
        let row = self
            .inner
            .store
            .get(&id.to_string())
            .map_err(|e| Problem::internal(format!("the job cannot be read: {e}")))?
            .ok_or_else(|| Problem::not_found("job", &id.to_string()))?;
        let req = JobRequest::from_json(row.request.as_bytes())
            .map_err(|_| Problem::internal("the stored request no longer decodes"))?;
        debug_assert_eq!(req.task, Task::Reachability);
        let terrain = self.resolve(owner, &req.terrain)?;
        let cell = location_cell(&terrain, to, field).map_err(|e| Problem::invalid(vec![e]))?;
        let cost = raster.cost[cell.0 * raster.cols + cell.1];
        let cells = path_in(raster.rows, raster.cols, &raster.from, cell)
            .filter(|_| cost.is_finite())
            .ok_or_else(|| {
                let detail = format!(
                    "cell ({}, {}) was not reached from the sources{}",
                    cell.0,
                    cell.1,
                    result
                        .reachability
                        .max_cost
                        .map_or(String::new(), |m| format!(" within max_cost {m}"))
                );
                Problem {
                    errors: vec![FieldError::new(field, detail.clone())],
                    ..Problem::new("no-path", "No path exists", 422, detail)
                }
            })?;
        let plan_req = req.plan_request();
        let search = RasterSearch {
            algorithm: result.stats.algorithm,
            connectivity: if result.stats.connectivity == Some(4) {
                Connectivity::Four
            } else {
                Connectivity::Eight
            },
            costs: PathCosts {
                params: plan_req.cost_parameters.clone(),
                max_slope_deg: plan_req.constraints.max_slope_deg,
            },
        };
        let plan = path_output(&terrain, &search, &cells, cost, req.waypoints);
        let simulation = match simulate {
            Some(s) if cells.len() >= 2 => Some(
                crate::rover::simulate(&terrain, &plan.path.points, &s)
                    .map_err(|e| Problem::invalid(vec![e.within("simulate")]))?,
            ),
            Some(_) => {
                return Err(Problem::invalid(vec![FieldError::new(
                    "simulate",
                    "the cell is a source: there is no path to drive",
                )]));
            }
            None => None,
        };
        Ok(JobResult {
            plan,
            simulation,
            crs: terrain.grid.crs().cloned(),
            tour: None,
        })
    }
}
