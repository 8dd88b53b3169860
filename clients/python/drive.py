"""Drives a live rover-planner with the Python client generated from
openapi/openapi.json (clients/python/run.sh): upload a GeoTIFF, plan with every
algorithm, poll, read the typed results, download GeoJSON, CSV, PNG and SVG, run a
benchmark, cancel, list, and read a 422's problem. Every call goes through the generated client and
its models; nothing here reads or writes raw JSON.

Usage: python3 drive.py BASE_URL API_KEY GEOTIFF
"""

import sys
import time

from rover_planner_client import AuthenticatedClient
from rover_planner_client.api.jobs import (
    cancel_job,
    create_benchmark,
    create_job,
    get_job,
    job_result_csv,
    job_result_geojson,
    job_result_png,
    job_result_svg,
    list_jobs,
    plan_sync,
)
from rover_planner_client.api.terrains import create_terrain, get_terrain
from rover_planner_client.models import (
    Algorithm,
    BenchmarkRequest,
    BenchmarkResult,
    BenchPlanner,
    FileFormat,
    FractalGenerator,
    FractalGeneratorGenerator,
    GeoJsonFeatureCollection,
    JobRequest,
    JobResult,
    JobStatus,
    JobView,
    Location,
    PlannerSpec,
    Problem,
    ReachabilityResult,
    Task,
    TerrainInfo,
    TerrainRef,
)
from rover_planner_client.types import File, Unset

FINAL = {JobStatus.SUCCEEDED, JobStatus.FAILED, JobStatus.CANCELLED}


def check(cond, what):
    if not cond:
        raise SystemExit(f"FAILED: {what}")
    print(f"ok: {what}")


def wait(client, job_id, timeout_s=60.0):
    """Polls the job until it is final."""
    t0 = time.monotonic()
    while True:
        view = get_job.sync(id=job_id, client=client)
        assert isinstance(view, JobView), view
        if view.status in FINAL:
            return view
        if time.monotonic() - t0 > timeout_s:
            raise SystemExit(f"FAILED: job {job_id} still {view.status} after {timeout_s} s")
        time.sleep(0.05)


def upload(client, path):
    with open(path, "rb") as f:
        tif = f.read()
    res = create_terrain.sync_detailed(
        client=client,
        body=File(payload=tif, file_name="lidar_dem.tif", mime_type="image/tiff"),
        format_=FileFormat.GEOTIFF,
    )
    check(res.status_code in (200, 201), f"GeoTIFF upload answered {res.status_code}")
    info = res.parsed
    assert isinstance(info, TerrainInfo), res.content
    check((info.rows, info.cols) == (400, 400), f"the lidar DEM is 400 x 400 ({info.rows} x {info.cols})")
    again = get_terrain.sync(id=info.id, client=client)
    check(isinstance(again, TerrainInfo) and again.id == info.id, "the terrain reads back by id")
    return info.id


def plan_every_algorithm(client, terrain_id):
    """One job per algorithm; returns the finished path jobs' ids."""
    start, goal = Location(row=60, col=60), Location(row=140, col=150)
    done = {}
    for alg in Algorithm:
        planner = PlannerSpec(algorithm=alg, seed=7)
        if alg in (Algorithm.RRT, Algorithm.RRT_STAR, Algorithm.INFORMED_RRT_STAR, Algorithm.THETA_RRT):
            planner.max_iterations = 20000
        if alg == Algorithm.RRT:
            # The thesis's RRT turns at most 40 degrees per 1 m step: too tight to
            # find this 120 m traverse within the budget.
            planner.max_turn_deg = 180.0
        req = JobRequest(
            terrain=TerrainRef(id=terrain_id),
            start=start,
            goal=goal,
            planner=planner,
            simulate=alg == Algorithm.ASTAR,
        )
        res = create_job.sync_detailed(client=client, body=req)
        check(res.status_code == 202, f"{alg.value}: job accepted ({res.status_code})")
        accepted = res.parsed
        assert isinstance(accepted, JobView), res.content
        view = wait(client, accepted.id)
        why = "" if view.status == JobStatus.SUCCEEDED else f": {view.error}"
        check(view.status == JobStatus.SUCCEEDED, f"{alg.value}: succeeded{why}")
        result = view.result
        assert isinstance(result, JobResult), type(result)
        check(len(result.waypoints) == 30, f"{alg.value}: 30 waypoints")
        check(result.path.length_m > 0 and result.path.cost > 0, f"{alg.value}: a path of positive length and cost")
        check(result.stats.algorithm == alg, f"{alg.value}: the result names its algorithm")
        grid = alg in (Algorithm.ASTAR, Algorithm.DIJKSTRA, Algorithm.THESIS_ASTAR)
        check(
            isinstance(result.path.cells, list) == grid and isinstance(result.stats.connectivity, int) == grid,
            f"{alg.value}: grid cells and connectivity {'present' if grid else 'absent'}",
        )
        if alg == Algorithm.ASTAR:
            sim = result.simulation
            check(sim is not None and sim.metrics.distance_m > 0, "astar: the rover drove the path")
            check(isinstance(sim.verdict.feasible, bool), f"astar: a simulation verdict (feasible: {sim.verdict.feasible})")
        done[alg] = accepted.id
    return done


def budget(client, terrain_id):
    """A sampling planner out of iterations says so, not that no path exists."""
    req = JobRequest(
        terrain=TerrainRef(id=terrain_id),
        start=Location(row=60, col=60),
        goal=Location(row=140, col=150),
        planner=PlannerSpec(algorithm=Algorithm.RRT, seed=1, max_iterations=20),
    )
    view = plan_sync.sync(client=client, body=req)
    assert isinstance(view, JobView), view
    err = view.error
    check(view.status == JobStatus.FAILED and isinstance(err, Problem), "an rrt with 20 iterations fails")
    check(err.type_.endswith("budget-exhausted"), f"its problem type is budget-exhausted ({err.type_})")


def downloads(client, job_id):
    gj = job_result_geojson.sync_detailed(id=job_id, client=client)
    check(gj.status_code == 200 and isinstance(gj.parsed, GeoJsonFeatureCollection), "GeoJSON downloads as a FeatureCollection")
    check(gj.parsed.type_ == "FeatureCollection" and len(gj.parsed.features) >= 2, "the GeoJSON has the path's features")
    csv = job_result_csv.sync_detailed(id=job_id, client=client)
    check(csv.status_code == 200 and isinstance(csv.parsed, str), "CSV downloads as text")
    check(len(csv.parsed.strip().splitlines()) == 31, "the CSV has a header and 30 rows")
    png = job_result_png.sync_detailed(id=job_id, client=client)
    check(png.status_code == 200 and isinstance(png.parsed, File), "PNG downloads as a file")
    check(png.parsed.payload.read(8) == b"\x89PNG\r\n\x1a\n", "the PNG starts with the PNG signature")
    svg = job_result_svg.sync_detailed(id=job_id, client=client)
    check(svg.status_code == 200 and isinstance(svg.parsed, str), "SVG downloads as text")
    check("<svg" in svg.parsed[:400], "the SVG is an SVG document")


def benchmark(client, terrain_id):
    """Two planners over three seeds: the records and summary typed, the CSV and figure."""
    req = BenchmarkRequest(
        terrain=TerrainRef(id=terrain_id),
        start=Location(row=60, col=60),
        goal=Location(row=140, col=150),
        planners=[
            BenchPlanner(algorithm=Algorithm.ASTAR),
            BenchPlanner(algorithm=Algorithm.RRT_STAR, label="rrt-star 20k", max_iterations=20000),
        ],
        seeds=3,
    )
    res = create_benchmark.sync_detailed(client=client, body=req)
    check(res.status_code == 202 and isinstance(res.parsed, JobView), f"a benchmark is accepted ({res.status_code})")
    view = wait(client, res.parsed.id, timeout_s=120.0)
    check(view.status == JobStatus.SUCCEEDED and isinstance(view.result, BenchmarkResult), "the benchmark reads back typed")
    r = view.result
    check(len(r.runs) == 6 and [s.label for s in r.summary] == ["astar", "rrt-star 20k"], "a record per run, a summary per planner")
    check(r.runs[0].cost == r.runs[1].cost == r.runs[2].cost, "astar: the same path for every seed")
    check(r.summary[0].success_rate == 1.0 and r.summary[0].median_cost == r.runs[0].cost, "astar's summary")
    csv = job_result_csv.sync_detailed(id=view.id, client=client)
    check(csv.status_code == 200 and len(csv.parsed.strip().splitlines()) == 7, "the benchmark's CSV has a header and 6 rows")
    png = job_result_png.sync_detailed(id=view.id, client=client)
    check(png.status_code == 200 and png.parsed.payload.read(8) == b"\x89PNG\r\n\x1a\n", "the benchmark's box plots download as PNG")
    return view.id


def cancel(client):
    big = JobRequest(
        terrain=FractalGenerator(generator=FractalGeneratorGenerator.FRACTAL, rows=1500, cols=1500, cell_size=0.5, seed=3),
        start=Location(row=750, col=750),
        task=Task.REACHABILITY,
    )
    res = create_job.sync_detailed(client=client, body=big)
    check(res.status_code == 202, "a long reachability job is accepted")
    job_id = res.parsed.id
    view = cancel_job.sync(id=job_id, client=client)
    assert isinstance(view, JobView), view
    check(view.status == JobStatus.CANCELLED or view.cancel_requested is True, f"the cancel shows at once ({view.status.value}, cancel_requested {view.cancel_requested})")
    check(wait(client, job_id).status == JobStatus.CANCELLED, "the job ends cancelled")
    return job_id


def reachability(client, terrain_id):
    req = JobRequest(
        terrain=TerrainRef(id=terrain_id),
        start=Location(row=60, col=60),
        task=Task.REACHABILITY,
        max_cost=40.0,
        isochrones=[10.0, 20.0],
    )
    view = plan_sync.sync(client=client, body=req)
    assert isinstance(view, JobView), view
    check(view.status == JobStatus.SUCCEEDED and isinstance(view.result, ReachabilityResult), "a reachability job reads back typed")
    r = view.result.reachability
    check(r.reached_cells > 0 and len(r.isochrones) == 2, f"it reached {r.reached_cells} cells, with 2 isochrones")


def problem(client, terrain_id):
    bad = JobRequest(terrain=TerrainRef(id=terrain_id), start=Location(row=5000, col=0), goal=Location(row=1, col=1))
    res = create_job.sync_detailed(client=client, body=bad)
    check(res.status_code == 422 and isinstance(res.parsed, Problem), f"an out-of-range start answers 422 ({res.status_code})")
    p = res.parsed
    check(p.status == 422 and p.type_.endswith("invalid-request"), f"the problem's type ({p.type_})")
    check(any(e.field.startswith("start") for e in p.errors), f"the problem names the field ({[e.field for e in p.errors]})")


def main():
    base, key, tif = sys.argv[1], sys.argv[2], sys.argv[3]
    client = AuthenticatedClient(base_url=base, token=key, raise_on_unexpected_status=True, timeout=60.0)
    terrain_id = upload(client, tif)
    done = plan_every_algorithm(client, terrain_id)
    downloads(client, done[Algorithm.ASTAR])
    reachability(client, terrain_id)
    budget(client, terrain_id)
    bench = benchmark(client, terrain_id)
    cancelled = cancel(client)
    page = list_jobs.sync(client=client, page_size=100)
    listed = {j.id for j in page.jobs}
    check(set(done.values()) <= listed and {cancelled, bench} <= listed, f"the list holds all {len(done) + 2} jobs")
    check(all(isinstance(j.result, Unset) for j in page.jobs), "the list omits results")
    problem(client, terrain_id)
    print("python client: every step passed")


if __name__ == "__main__":
    main()
