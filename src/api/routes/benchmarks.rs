//! `POST /v1/benchmarks`: a benchmark job. The body is a job request with
//! `task: benchmark` implied; it is stored with the task written in, so the job
//! is read, recovered, cancelled and served exactly as any other
//! (`GET /v1/jobs/{id}`, `.../result?format=json|csv|png|svg`).

use super::jobs::{submit_bytes, with_location};
use super::{read_body, require_json};
use crate::api::auth::Owner;
use crate::api::error::{ApiError, ApiResult};
use crate::api::state::AppState;
use crate::field::FieldError;
use crate::jobs::Problem;
use crate::jobs::benchmark::{BenchPlanner, BenchmarkResult, RunBudget, Seeds};
use crate::jobs::job::{JobView, Priority};
use crate::plan::{Constraints, CostSpec, Location};
use crate::render;
use crate::terrain::TerrainSpec;
use axum::body::Body;
use axum::extract::{Extension, State};
use axum::http::{HeaderMap, StatusCode};
use axum::response::Response;
use utoipa::ToSchema;

/// A benchmark (`POST /v1/benchmarks`): the same as a `POST /v1/jobs` body with
/// `task: benchmark`, which may be left out here. Every entry of `planners` runs
/// once per seed, each run equal to the path job with that entry as its `planner`
/// and that seed.
#[derive(ToSchema)]
#[schema(example = json!({"terrain": {"generator": "thesis"},
    "start": {"x": 2.0, "y": 2.0}, "goal": {"x": 48.0, "y": 48.0},
    "planners": [{"algorithm": "astar"},
                 {"algorithm": "rrt-star", "label": "rrt-star 2k", "max_iterations": 2000}],
    "seeds": 5}))]
#[allow(dead_code)] // documents the body `JobRequest::from_json` decodes
pub struct BenchmarkRequest {
    /// The ground: a stored terrain `{"id"}`, an inline grid, or a generator.
    terrain: TerrainSpec,
    /// Start cell or point (default: cell (0, 0)).
    start: Option<Location>,
    /// Goal cell or point (default: the last cell).
    goal: Option<Location>,
    /// Cells or points to pass through, in order.
    via: Option<Vec<Location>>,
    /// The planner settings to compare (at least one), each as a path job's
    /// `planner` less `seed`, with an optional unique `label`.
    planners: Vec<BenchPlanner>,
    /// A list of seeds, or a count `n` for the seeds `0..n`; planners x seeds is
    /// at most the server's `--max-benchmark-runs` (1,000 by default).
    seeds: Seeds,
    /// Each run's `max_iterations` and `time_limit_ms` where its entry gives none.
    budget: Option<RunBudget>,
    /// Vehicle limits, shared by every run.
    constraints: Option<Constraints>,
    /// Move cost model, shared by every run (so costs compare).
    cost: Option<CostSpec>,
    /// Waypoints of each run's table (default 30).
    waypoints: Option<usize>,
    /// Drive each run's path with the rover simulation: `true` or a settings object.
    #[schema(value_type = Option<crate::rover::settings::SimulateField>)]
    simulate: Option<serde_json::Value>,
    /// Queue priority (default `normal`).
    priority: Option<Priority>,
    /// The whole benchmark must be finished this many milliseconds after it was
    /// accepted.
    deadline_ms: Option<u64>,
    /// `benchmark`, if given.
    task: Option<String>,
}

/// The body with `task: benchmark` written in: 400 unless a JSON object, 422 when
/// it names another task.
fn as_benchmark(body: &[u8]) -> ApiResult<axum::body::Bytes> {
    let mut v: serde_json::Value =
        crate::field::from_slice(body).map_err(|f| ApiError(Problem::malformed(f)))?;
    let Some(obj) = v.as_object_mut() else {
        return Err(ApiError(Problem::invalid(vec![FieldError::new(
            "",
            "the benchmark must be a JSON object",
        )])));
    };
    match obj.get("task") {
        None => {
            obj.insert("task".into(), "benchmark".into());
        }
        Some(serde_json::Value::String(t)) if t == "benchmark" => {}
        Some(other) => {
            return Err(ApiError(Problem::invalid(vec![FieldError::new(
                "task",
                format!(
                    "POST /v1/benchmarks runs `benchmark` jobs (got {other}); leave `task` out"
                ),
            )])));
        }
    }
    Ok(serde_json::to_vec(&v).expect("values serialize").into())
}

/// Queue a benchmark: several planner settings on one problem, each over a list
/// of seeds.
///
/// The answer is a job (202, as from `POST /v1/jobs`): poll `Location`, stream
/// its events, cancel it with `DELETE`. Its result has `runs` (one record per
/// planner and seed) and `summary` (one per planner: success rate, and the
/// spread of cost, length, energy, time and planning time over the successful
/// runs); `result?format=csv` is the records as CSV, `format=png` or `svg` box
/// plots of cost and planning time per planner. A bad entry is a 422 naming it
/// (`planners[2].algorithm`); more runs than `--max-benchmark-runs` a 422
/// `benchmark-too-large`. See docs/benchmarks.md.
#[utoipa::path(post, path = "/v1/benchmarks", tag = "jobs",
    request_body(content = BenchmarkRequest, content_type = "application/json"),
    params(("Idempotency-Key" = Option<String>, Header, description = "Makes retries safe: the same key and body give the same job")),
    responses(
        (status = 202, description = "Accepted; poll the `Location`", body = JobView,
            headers(("Location" = String, description = "/v1/jobs/{id}"))),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "Missing or wrong API key", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "Unknown terrain id", body = Problem, content_type = "application/problem+json"),
        (status = 408, description = "Body too slow", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "Same Idempotency-Key still in progress", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body too large, or a run needs more memory than a job may", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid request, or too many runs (`benchmark-too-large`)", body = Problem, content_type = "application/problem+json"),
        (status = 429, description = "Queue full; see `Retry-After`", body = Problem, content_type = "application/problem+json",
            headers(("Retry-After" = u64, description = "seconds"))),
        (status = 503, description = "Draining", body = Problem, content_type = "application/problem+json")),
    security(("bearer" = [])))]
pub async fn create_benchmark(
    State(state): State<AppState>,
    Extension(owner): Extension<Owner>,
    headers: HeaderMap,
    body: Body,
) -> ApiResult<Response> {
    let body = read_body(&state, body).await?;
    require_json(&headers)?;
    let body = as_benchmark(&body)?;
    let s = submit_bytes(&state, &owner, &headers, body).await?;
    Ok(with_location(StatusCode::ACCEPTED, s.view, s.replayed))
}

/// A benchmark result's other forms.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Form {
    /// The records, one row each.
    Csv,
    /// The box plots.
    Png,
    Svg,
}

/// A stored benchmark result as CSV, PNG or SVG, with its media type.
pub fn form(raw: &str, f: Form) -> Result<(Vec<u8>, &'static str), Problem> {
    let r: BenchmarkResult = serde_json::from_str(raw)
        .map_err(|e| Problem::internal(format!("stored result unreadable: {e}")))?;
    Ok(bytes(&r, f))
}

/// A benchmark result as CSV, PNG or SVG (also `rover-planner plan --format`).
pub fn bytes(r: &BenchmarkResult, f: Form) -> (Vec<u8>, &'static str) {
    match f {
        Form::Csv => (r.csv().into_bytes(), "text/csv; charset=utf-8"),
        Form::Png => (render::boxplot::boxplot_png(&figure(r)), "image/png"),
        Form::Svg => (
            render::boxplot::boxplot_svg(&figure(r)).into_bytes(),
            "image/svg+xml",
        ),
    }
}

/// The box plots of a benchmark result: cost and planning time per entry.
pub fn figure(r: &BenchmarkResult) -> render::boxplot::BoxPlot {
    let seeds = r.summary.first().map_or(0, |s| s.runs);
    let groups = r
        .summary
        .iter()
        .map(|s| {
            let ok = || r.runs.iter().filter(|x| x.label == s.label && x.succeeded);
            render::boxplot::BoxGroup {
                label: s.label.clone(),
                runs: s.runs,
                cost: ok().filter_map(|x| x.cost).collect(),
                plan_ms: ok().filter_map(|x| x.plan_ms).collect(),
                cost_spread: s.cost,
                plan_spread: s.plan_ms,
            }
        })
        .collect();
    let model = serde_json::to_value(r.cost_model)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default();
    render::boxplot::BoxPlot {
        title: format!("Benchmark: {} planners x {seeds} seeds", r.summary.len()),
        cost_axis: format!("Path cost, {model} ({})", r.cost_unit),
        groups,
    }
}
