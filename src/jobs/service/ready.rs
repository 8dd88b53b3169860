//! A job ready to run, whatever its task: a [`SingleJob`] or a benchmark of
//! many; and [`run_once`], which runs one without a server (the `plan` command)
//! through the same steps as the service.

use super::benchmark::BenchmarkJob;
use super::config::ServiceConfig;
use super::run::{Finished, SingleJob};
use crate::field::FieldError;
use crate::jobs::job::JobOutput;
use crate::jobs::problem::Problem;
use crate::jobs::request::JobRequest;
use crate::jobs::tasks::Task;
use crate::plan::Budget;
use crate::plan::zones::UserLayers;
use crate::terrain::{Terrain, TerrainError};
use std::sync::Arc;
use std::time::Instant;

/// A job ready to run: its terrain resolved and its request validated. Both
/// kinds are boxed: they differ in size by a kilobyte and more.
pub(super) enum ReadyJob {
    /// Every task but `benchmark`.
    Single(Box<SingleJob>),
    /// Many path jobs in one.
    Benchmark(Box<BenchmarkJob>),
}

impl ReadyJob {
    /// Validates a request against its terrain (see [`SingleJob::new`]; a
    /// benchmark, each of its entries).
    pub(super) fn new(
        terrain: Arc<Terrain>,
        layers: &UserLayers,
        req: &JobRequest,
        config: &ServiceConfig,
    ) -> Result<Self, Problem> {
        if req.task == Task::Benchmark {
            let b = BenchmarkJob::new(terrain, layers, req, config)?;
            return Ok(ReadyJob::Benchmark(Box::new(b)));
        }
        let j = SingleJob::new(terrain, layers, req, config)?;
        Ok(ReadyJob::Single(Box::new(j)))
    }

    /// The terrain the job runs on.
    pub(super) fn terrain(&self) -> &Arc<Terrain> {
        match self {
            ReadyJob::Single(j) => &j.terrain,
            ReadyJob::Benchmark(b) => b.terrain(),
        }
    }

    /// Runs the job under `budget`, stopping at `deadline` (see [`SingleJob::run`]).
    pub(super) fn run(
        &self,
        budget: &Budget,
        deadline: Option<Instant>,
    ) -> Result<Finished, Problem> {
        match self {
            ReadyJob::Single(j) => j.run(budget, deadline),
            ReadyJob::Benchmark(b) => b.run(budget, deadline),
        }
    }
}

/// Runs one request to completion without a server (`rover-planner plan`). Stored
/// terrains are not reachable from here, nor is a reachability job's raster.
pub fn run_once(req: &JobRequest, config: &ServiceConfig) -> Result<JobOutput, Problem> {
    run_once_with(req, config, &Budget::default())
}

/// [`run_once`] under a caller's budget: its progress counter shows how far the
/// search is, and its cancel token stops it.
pub fn run_once_with(
    req: &JobRequest,
    config: &ServiceConfig,
    budget: &Budget,
) -> Result<JobOutput, Problem> {
    let grid = req.terrain.build(config.max_cells).map_err(|e| match e {
        TerrainError::Stored(id) => Problem::invalid(vec![FieldError::new(
            "terrain.id",
            format!("stored terrain {id} needs a running server; give the terrain inline"),
        )]),
        e => e.into(),
    })?;
    ReadyJob::new(
        Arc::new(Terrain::new(grid)),
        UserLayers::none(),
        req,
        config,
    )?
    .run(budget, None)
    .map(|f| f.output)
}
