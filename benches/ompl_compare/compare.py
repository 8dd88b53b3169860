#!/usr/bin/env python3
"""rover-planner `rrt-star` against OMPL's RRT* on one validity map (issue 5).

Both planners see the same terrain: the `fractal` generator at 1024 x 1024, cell
0.5 m, seed 7 (the `grid_planners` bench's terrain), slope limit 30 deg, start and
goal the traversable cells nearest the two corners along the diagonal (as in
`benches/grid_planners.rs`). The map OMPL uses is exported from our own code: a
throw-away `rover-planner serve` stores the generator terrain and hands back its
`height` and `slope` layers (`GET /v1/terrains/{id}/layers/{layer}`, f32).

OMPL's checkers re-implement `src/plan/sampling/validity.rs`:

- a point is valid iff it lies on the grid and every cell carrying bilinear weight at
  it is traversable (height present, slope defined and <= 30 deg);
- a motion is valid iff both ends are valid, the chord passes the exact cell check
  (cut where it crosses grid lines between cell centres, one point per piece, as
  `Field::cells_ok`), and the height limit holds: heights sampled at <= cell/4, each
  sample against the farthest one at most `step` further on, |dz| <= 1.5 m (our
  `max_height_step_m` default over a window of `step_size_m`).

So OMPL checks motions exactly, not at a resolution; the cell test is exact and the
height test samples at our spacing. OMPL optimises 2-D path length
(`PathLengthOptimizationObjective`), range = our `step_size_m`; everything else is
OMPL's RRTstar default (goal bias 0.05, rewire factor 1.1, k-nearest, delayed
collision checking). Each OMPL run is its own process, since OMPL's seed can be set
only before its first random number.

    python3 benches/ompl_compare/compare.py --amplitude 1.2 --step 5 --simplify --match-iterations 1
    python3 benches/ompl_compare/compare.py --step 5   # the bench's own terrain: no path
    python3 benches/ompl_compare/compare.py --help     # budgets, seeds, step, ...

(`RESULTS.md` has the figures: on the default-amplitude fractal neither planner
finds a path within 5 s, so the head-to-head uses `amplitude_m` 1.2.)

Ours runs as a user would: `target/release/rover-planner plan --request FILE` with
`planner.algorithm: "rrt-star"`, `seed` 1..10, `time_limit_ms` 1000 / 5000,
`step_size_m` = the same step, every other field at its default (smoothing on),
unless `--ours` names user-settable overrides (JSON merged into `planner`).
"""

import argparse
import datetime
import json
import math
import os
import platform
import re
import socket
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
MAX_SLOPE_DEG = 30.0
SAMPLES_PER_CELL = 4.0
SNAP = 1e-9
# The window of our `max_height_step_m` when the step is derived (the thesis's step).
DEFAULT_WINDOW_M = 1.0


def terrain_spec(n, seed, amplitude=None):
    spec = {"generator": "fractal", "rows": n, "cols": n, "cell_size": 0.5, "seed": seed}
    if amplitude is not None:
        spec["amplitude_m"] = amplitude
    return spec


# ----------------------------------------------------------------------------------
# Export the map from our code.


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def http(method, url, body=None, ctype="application/json"):
    req = urllib.request.Request(url, data=body, method=method)
    if body is not None:
        req.add_header("content-type", ctype)
    with urllib.request.urlopen(req, timeout=120) as r:
        return r.status, dict(r.headers), r.read()


def export_map(binary, spec, out_npz):
    """Heights and slopes of `spec` from a throw-away server, saved to `out_npz`."""
    port = free_port()
    data_dir = tempfile.mkdtemp(prefix="ompl-compare-")
    base = f"http://127.0.0.1:{port}"
    srv = subprocess.Popen(
        [binary, "serve", "--addr", f"127.0.0.1:{port}", "--data-dir", data_dir, "--workers", "1"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        for _ in range(300):
            try:
                if http("GET", base + "/readyz")[0] == 200:
                    break
            except OSError:
                time.sleep(0.1)
        else:
            raise SystemExit("the server did not become ready")
        _, _, body = http("POST", base + "/v1/terrains", json.dumps(spec).encode())
        tid = json.loads(body)["id"]
        layers = {}
        for name in ("height", "slope"):
            _, hdr, raw = http("GET", f"{base}/v1/terrains/{tid}/layers/{name}")
            hdr = {k.lower(): v for k, v in hdr.items()}
            rows, cols = int(hdr["x-terrain-rows"]), int(hdr["x-terrain-cols"])
            layers[name] = np.frombuffer(raw, dtype="<f4").reshape(rows, cols).astype(np.float64)
            geo = (float(hdr["x-terrain-cell-size"]), float(hdr["x-terrain-x0"]), float(hdr["x-terrain-y0"]))
    finally:
        srv.terminate()
        srv.wait(timeout=30)
    np.savez(out_npz, height=layers["height"], slope=layers["slope"], geo=np.array(geo), tid=np.array(tid))
    return out_npz


def load_map(npz):
    d = np.load(npz)
    z, slope = d["height"], d["slope"]
    cell, x0, y0 = (float(v) for v in d["geo"])
    # Our rule (`plan::cost::cell_verdict`): height present, slope defined, <= limit.
    ok = ~np.isnan(z) & ~np.isnan(slope) & (slope <= MAX_SLOPE_DEG)
    return z, slope, ok, cell, x0, y0, str(d["tid"])


def endpoints(ok):
    """`benches/grid_planners.rs::endpoints`: traversable diagonal cells nearest the corners."""
    n = min(ok.shape)
    s = next(i for i in range(n) if ok[i, i])
    g = next(i for i in reversed(range(n)) if ok[i, i])
    return s, g


# ----------------------------------------------------------------------------------
# OMPL side (one run per process).



def _axis_steps(cell, p0, d):
    """Amanatides-Woo set-up along one axis: the step (+1, -1 or 0), the chord
    parameter at the first grid line crossed, and the parameter per cell."""
    if d > 0:
        return 1, (cell + 1 - p0) / d, 1.0 / d
    if d < 0:
        return -1, (p0 - cell) / -d, -1.0 / d
    return 0, float("inf"), float("inf")

class Map:
    """The validity rule of `src/plan/sampling/validity.rs` on an exported grid."""

    def __init__(self, z, ok, cell, x0, y0, step, max_height_step):
        self.rows, self.cols = ok.shape
        self.s, self.x0, self.y0 = cell, x0, y0
        # Padded by one row and column: weights there are always zero.
        bad = np.ones((self.rows + 1, self.cols + 1), dtype=bool)
        bad[: self.rows, : self.cols] = ~ok
        bad[self.rows, :] = False
        bad[:, self.cols] = False
        self.bad = bad
        self.bad_flat = bad.ravel().tolist()
        self.stride = self.cols + 1
        zp = np.zeros((self.rows + 1, self.cols + 1))
        zp[: self.rows, : self.cols] = np.nan_to_num(z)
        self.z = zp
        self.window = step
        self.max_height_step = max_height_step
        self.spacing = cell / SAMPLES_PER_CELL
        # Per square between four cell centres (row-major, cols - 1 wide): whether all
        # four cells are traversable, and the range of their heights (a bilinear height
        # inside the square lies in it). For the fast path of `motion_ok`.
        sq_ok = ok[:-1, :-1] & ok[1:, :-1] & ok[:-1, 1:] & ok[1:, 1:]
        zc = np.nan_to_num(z)
        corners = np.stack([zc[:-1, :-1], zc[1:, :-1], zc[:-1, 1:], zc[1:, 1:]])
        self.sq_ok = sq_ok.ravel().tolist()
        self.sq_lo = corners.min(axis=0).ravel().tolist()
        self.sq_hi = corners.max(axis=0).ravel().tolist()
        self.sq_stride = self.cols - 1

    @staticmethod
    def _axis(v, n):
        """`Field::axis`: (lower cell, weight of the upper) or None off the grid."""
        mx = n - 1
        if not (-SNAP <= v <= mx + SNAP):
            return None
        v = min(max(v, 0.0), float(mx))
        i = int(v)
        t = v - i
        if t < SNAP:
            t = 0.0
        elif t > 1.0 - SNAP:
            i += 1
            t = 0.0
        if i > n - 2:
            return n - 2, 1.0
        return i, t

    def point_ok(self, x, y):
        a = self._axis((y - self.y0) / self.s, self.rows)
        b = self._axis((x - self.x0) / self.s, self.cols)
        if a is None or b is None:
            return False
        (r0, tr), (c0, tc) = a, b
        bf, st = self.bad_flat, self.stride
        for dr, wr in ((0, 1.0 - tr), (1, tr)):
            if wr == 0.0:
                continue
            for dc, wc in ((0, 1.0 - tc), (1, tc)):
                if wc != 0.0 and bf[(r0 + dr) * st + c0 + dc]:
                    return False
        return True

    def _axes_vec(self, v, n):
        v = np.clip(v, 0.0, n - 1.0)
        i = v.astype(np.int64)
        t = v - i
        lo = t < SNAP
        hi = t > 1.0 - SNAP
        t = np.where(lo | hi, 0.0, t)
        i = i + hi
        last = i > n - 2
        return np.where(last, n - 2, i), np.where(last, 1.0, t)

    def points_clear(self, u, v):
        """Vectorised `Field::cells_clear` at cell coordinates (u = col, v = row)."""
        r0, tr = self._axes_vec(v, self.rows)
        c0, tc = self._axes_vec(u, self.cols)
        b = self.bad
        bad = (b[r0, c0] & (tr < 1.0) & (tc < 1.0)) | (b[r0, c0 + 1] & (tc > 0.0) & (tr < 1.0))
        bad |= (b[r0 + 1, c0] & (tr > 0.0) & (tc < 1.0)) | (b[r0 + 1, c0 + 1] & (tr > 0.0) & (tc > 0.0))
        return not bad.any()

    def motion_ok(self, ax, ay, bx, by):
        if not (self.point_ok(ax, ay) and self.point_ok(bx, by)):
            return False
        fast = self._walk(ax, ay, bx, by)
        if fast is not None:
            return fast
        return self._motion_ok_exact(ax, ay, bx, by)

    def _walk(self, ax, ay, bx, by):
        """Fast path: Amanatides-Woo through the open squares the chord crosses (the
        same pieces as `Field::cells_ok` when no end lies on a grid line). True/False
        when that decides; None to fall back to the exact vectorised check (an end on a
        grid line, or a height range over the limit that needs the sampled test)."""
        u0, v0 = (ax - self.x0) / self.s, (ay - self.y0) / self.s
        u1, v1 = (bx - self.x0) / self.s, (by - self.y0) / self.s
        c, r = int(u0), int(v0)
        c1, r1 = int(u1), int(v1)
        if c == u0 or r == v0 or c1 == u1 or r1 == v1:
            return None
        sc, tmu, tdu = _axis_steps(c, u0, u1 - u0)
        sr, tmv, tdv = _axis_steps(r, v0, v1 - v0)
        ok, lo_, hi_, st = self.sq_ok, self.sq_lo, self.sq_hi, self.sq_stride
        i = r * st + c
        if not ok[i]:
            return False
        lo, hi = lo_[i], hi_[i]
        n = abs(c1 - c) + abs(r1 - r)
        while n > 0:
            if tmu < tmv:
                c += sc
                tmu += tdu
                n -= 1
            elif tmv < tmu:
                r += sr
                tmv += tdv
                n -= 1
            else:  # through a cell centre exactly: both lines at once
                c += sc
                r += sr
                tmu += tdu
                tmv += tdv
                n -= 2
            i = r * st + c
            if not ok[i]:
                return False
            if lo_[i] < lo:
                lo = lo_[i]
            if hi_[i] > hi:
                hi = hi_[i]
        if self.max_height_step is None or hi - lo <= self.max_height_step:
            return True
        return None

    def _motion_ok_exact(self, ax, ay, bx, by):
        u0, v0 = (ax - self.x0) / self.s, (ay - self.y0) / self.s
        u1, v1 = (bx - self.x0) / self.s, (by - self.y0) / self.s
        du, dv = u1 - u0, v1 - v0
        # Exact cell check: grid-line crossings, one point per piece (`cells_ok`).
        ts = [np.array([0.0, 1.0])]
        for p, d in ((u0, du), (v0, dv)):
            if d != 0.0:
                lo, hi = min(p, p + d), max(p, p + d)
                k = np.arange(math.floor(lo) + 1.0, hi, 1.0)
                if k.size:
                    ts.append((k - p) / d)
        t = np.sort(np.concatenate(ts))
        t = t[(t >= 0.0) & (t <= 1.0)]
        keep = t[1:] > t[:-1]
        m = 0.5 * (t[:-1][keep] + t[1:][keep])
        if not self.points_clear(u0 + m * du, v0 + m * dv):
            return False
        if self.max_height_step is None:
            return True
        # Height limit: samples at <= cell/4, |dz| to the farthest sample within the
        # window (`rise_ok`), on bilinear heights.
        length = math.hypot(bx - ax, by - ay)
        n = max(1, math.ceil(length / self.spacing))
        tt = np.arange(n + 1) / n
        uu = np.clip(u0 + tt * du, 0.0, self.cols - 1.0)
        vv = np.clip(v0 + tt * dv, 0.0, self.rows - 1.0)
        r0, tr = self._axes_vec(vv, self.rows)
        c0, tc = self._axes_vec(uu, self.cols)
        zz = self.z
        h = (
            zz[r0, c0] * (1 - tr) * (1 - tc)
            + zz[r0, c0 + 1] * (1 - tr) * tc
            + zz[r0 + 1, c0] * tr * (1 - tc)
            + zz[r0 + 1, c0 + 1] * tr * tc
        )
        along = tt * length
        tol = 1e-9 * max(self.window, 1.0)
        j = np.searchsorted(along, along + self.window + tol, side="right") - 1
        return bool(np.all(np.abs(h[j] - h) <= self.max_height_step))


def passages(ok, s, g):
    """Free squares (all four cells traversable), and whether start and goal stay
    connected (4-adjacent squares) once the free squares are eroded 0, 1, 2 times,
    i.e. through passages wider than 0, 2, 4 squares."""
    from collections import deque

    free = ok[:-1, :-1] & ok[1:, :-1] & ok[:-1, 1:] & ok[1:, 1:]
    out = [f"free squares {free.mean() * 100:.1f} %"]
    m = free.copy()
    for k in range(3):
        if k:
            e = m.copy()
            e[1:] &= m[:-1]
            e[:-1] &= m[1:]
            e[:, 1:] &= m[:, :-1]
            e[:, :-1] &= m[:, 1:]
            m = e
        pts = np.argwhere(m)
        if not len(pts):
            out.append(f"eroded {k}x: empty")
            break
        a = tuple(pts[np.argmin(np.abs(pts - s).sum(1))])
        b = tuple(pts[np.argmin(np.abs(pts - g).sum(1))])
        seen = np.zeros_like(m)
        seen[a] = True
        q, n = deque([a]), 0
        rows, cols = m.shape
        while q:
            r, c = q.popleft()
            n += 1
            for rr, cc in ((r + 1, c), (r - 1, c), (r, c + 1), (r, c - 1)):
                if 0 <= rr < rows and 0 <= cc < cols and m[rr, cc] and not seen[rr, cc]:
                    seen[rr, cc] = True
                    q.append((rr, cc))
        out.append(f"eroded {k}x: the start's region has {n} squares, reaches the goal's: {bool(seen[b])}")
    return "; ".join(out)


def ompl_worker(args):
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_WARN)
    ou.RNG.setSeed(args.seed)
    z, _, ok, cell, x0, y0, _ = load_map(args.map)
    # With `--step default` OMPL keeps its own range and the height limit's window is
    # ours when our step is derived (1 m): the same map for both.
    window = DEFAULT_WINDOW_M if args.step == "default" else float(args.step)
    mp = Map(z, ok, cell, x0, y0, window, None if args.no_height_step else args.max_height_step)
    s_i, g_i = endpoints(ok)
    rows, cols = ok.shape

    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(0, x0)
    bounds.setHigh(0, x0 + (cols - 1) * cell)
    bounds.setLow(1, y0)
    bounds.setHigh(1, y0 + (rows - 1) * cell)
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    si = ss.getSpaceInformation()

    class Validity(ob.StateValidityChecker):
        def isValid(self, s):
            return mp.point_ok(s[0], s[1])

    class Motion(ob.MotionValidator):
        def checkMotion(self, a, b):
            return mp.motion_ok(a[0], a[1], b[0], b[1])

    svc, mv = Validity(si), Motion(si)
    ss.setStateValidityChecker(svc)
    si.setMotionValidator(mv)
    start, goal = space.allocState(), space.allocState()
    start[0], start[1] = x0 + s_i * cell, y0 + s_i * cell
    goal[0], goal[1] = x0 + g_i * cell, y0 + g_i * cell
    ss.setStartAndGoalStates(start, goal)  # threshold: machine epsilon, the exact goal
    ss.getProblemDefinition().setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    planner = og.RRTstar(si)
    if args.ompl_range:
        planner.setRange(args.ompl_range)
    elif args.step != "default":
        planner.setRange(float(args.step))
    ss.setPlanner(planner)
    ss.setup()  # without setRange: 0.2 x the space's maximum extent (OMPL's default)
    t0 = time.perf_counter()
    if args.iterations:
        # Iteration-matched run: stop after as many iterations as ours drew, with a
        # generous time cap.
        target = args.iterations
        ptc = ob.plannerOrTerminationCondition(
            ob.PlannerTerminationCondition(lambda: planner.numIterations() >= target),
            ob.timedPlannerTerminationCondition(args.budget),
        )
        solved = ss.solve(ptc)
    else:
        solved = ss.solve(args.budget)
    wall = time.perf_counter() - t0
    out = {"seed": args.seed, "budget_s": args.budget, "wall_s": wall, "iterations": planner.numIterations(),
           "range_m": planner.getRange()}
    if solved and ss.haveExactSolutionPath():
        path = ss.getSolutionPath()
        pts = [(path.getState(i)[0], path.getState(i)[1]) for i in range(path.getStateCount())]
        # Independent re-check of every returned edge against the same map.
        out["valid"] = all(mp.motion_ok(*pts[i], *pts[i + 1]) for i in range(len(pts) - 1))
        out["length_m"] = sum(math.dist(pts[i], pts[i + 1]) for i in range(len(pts) - 1))
        out["end_gap_m"] = math.dist(pts[-1], (goal[0], goal[1]))
        out["vertices"] = len(pts)
        if args.simplify:
            # OMPL's own post-processing (PathSimplifier::simplifyMax: shortcuts,
            # vertex reduction, B-spline smoothing), on the same validators; outside
            # the budget, timed separately.
            t1 = time.perf_counter()
            ss.simplifySolution()
            out["simplify_s"] = time.perf_counter() - t1
            path = ss.getSolutionPath()
            pts = [(path.getState(i)[0], path.getState(i)[1]) for i in range(path.getStateCount())]
            out["simplified_valid"] = all(mp.motion_ok(*pts[i], *pts[i + 1]) for i in range(len(pts) - 1))
            out["simplified_length_m"] = sum(math.dist(pts[i], pts[i + 1]) for i in range(len(pts) - 1))
    print(json.dumps(out), flush=True)
    os._exit(0)  # skip nanobind's leak report at interpreter exit


# ----------------------------------------------------------------------------------
# Our side.


def plan(binary, request, workdir, allow_fail=False):
    """Runs `rover-planner plan`; (result, wall) or, with `allow_fail`, (problem, wall)
    when no path came out (exit 1 with deadline-exceeded, or 3 for no-path)."""
    path = os.path.join(workdir, "request.json")
    with open(path, "w") as f:
        json.dump(request, f)
    t0 = time.perf_counter()
    p = subprocess.run(
        [binary, "plan", "--request", path, "--progress", "never"], capture_output=True, text=True
    )
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        if allow_fail and p.returncode in (1, 3):
            prob = json.loads(p.stderr)
            if prob.get("type") in ("/problems/deadline-exceeded", "/problems/no-path"):
                return {"problem": prob}, wall
        raise SystemExit(f"plan failed ({p.returncode}): {p.stderr[:2000]}")
    return json.loads(p.stdout), wall


def base_request(spec, s, g):
    return {
        "terrain": spec,
        "start": {"row": s, "col": s},
        "goal": {"row": g, "col": g},
        "constraints": {"max_slope_deg": MAX_SLOPE_DEG},
    }


# ----------------------------------------------------------------------------------


def summary(xs):
    if not xs:
        return "-", "-", "-"
    return f"{statistics.median(xs):.2f}", f"{min(xs):.2f}", f"{max(xs):.2f}"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default=os.path.join(ROOT, "target/release/rover-planner"))
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--terrain-seed", type=int, default=7)
    ap.add_argument("--amplitude", type=float, default=None,
                    help="fractal amplitude_m (default: the generator's, 1.6 m)")
    ap.add_argument("--budgets", default="1,5", help="seconds, comma separated")
    ap.add_argument("--seeds", type=int, default=10, help="seeds 1..N for both planners")
    ap.add_argument("--step", default="1",
                    help="our step_size_m = OMPL's range, metres; `default`: each planner's own "
                         "default (ours derived from the extent, OMPL's 0.2 x the maximum extent), "
                         "the height limit over our default window of 1 m on both")
    ap.add_argument("--ompl-range", type=float, default=None,
                    help="OMPL's range, metres, whatever --step says (the maps keep --step's window)")
    ap.add_argument("--terrain", default=None,
                    help="the terrain as a JSON generator spec (overrides --size, --terrain-seed, --amplitude)")
    ap.add_argument("--max-height-step", type=float, default=1.5, help="our max_height_step_m default")
    ap.add_argument("--no-height-step", action="store_true", help="OMPL: skip the height limit")
    ap.add_argument("--ours", default="{}", help="JSON merged into our `planner` (user-settable fields)")
    ap.add_argument("--ours-cost", default="{}", help="JSON merged into our `cost` (e.g. normal_weight)")
    ap.add_argument("--ours-label", default=None)
    ap.add_argument("--only", choices=["ours", "ompl", "both"], default="both")
    ap.add_argument("--results", default=None, help="append the table to this Markdown file")
    ap.add_argument("--raw", default=None, help="write every run as JSON lines here")
    ap.add_argument("--diagnose", action="store_true",
                    help="print how wide the free space's passages between start and goal are")
    ap.add_argument("--map", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--seed", type=int, default=1, help=argparse.SUPPRESS)
    ap.add_argument("--budget", type=float, default=1.0, help=argparse.SUPPRESS)
    ap.add_argument("--iterations", type=int, default=0, help=argparse.SUPPRESS)
    ap.add_argument("--simplify", action="store_true",
                    help="also report OMPL's path after SimpleSetup::simplifySolution (outside the budget)")
    ap.add_argument("--match-iterations", default="",
                    help="budgets (s, comma separated) at which to also run OMPL for as many iterations "
                         "as our median (time cap 20x the budget): per-iteration quality without "
                         "the Python callbacks' overhead")
    args = ap.parse_args()
    if args.worker:
        return ompl_worker(args)

    spec = json.loads(args.terrain) if args.terrain else terrain_spec(args.size, args.terrain_seed, args.amplitude)
    work = tempfile.mkdtemp(prefix="ompl-compare-")
    npz = export_map(args.bin, spec, os.path.join(work, "map.npz"))
    z, slope, ok, cell, x0, y0, tid = load_map(npz)
    s, g = endpoints(ok)
    near_limit = int(np.sum(np.abs(slope - MAX_SLOPE_DEG) < 1e-4))
    terrain_line = (
        f"terrain {tid[:12]}: {ok.shape[0]} x {ok.shape[1]}, cell {cell} m, traversable "
        f"{ok.mean() * 100:.1f} %, start ({s},{s}) goal ({g},{g}), straight line "
        f"{math.dist((s, s), (g, g)) * cell:.2f} m, cells within 1e-4 deg of the limit: {near_limit}"
    )
    if args.diagnose:
        terrain_line += "; " + passages(ok, s, g)
    print(terrain_line, flush=True)
    raw = open(args.raw, "a") if args.raw else None

    def record(row):
        if raw:
            raw.write(json.dumps(row) + "\n")
            raw.flush()

    astar, _ = plan(args.bin, base_request(spec, s, g), work)
    grid_len, grid_cost = astar["path"]["length_m"], astar["path"]["cost"]
    # The grid path must be valid on OMPL's map too (same map, same rule).
    mp = Map(z, ok, cell, x0, y0, 1.0, None)
    cells = astar["path"]["cells"]
    grid_ok = all(
        mp.motion_ok(x0 + a[1] * cell, y0 + a[0] * cell, x0 + b[1] * cell, y0 + b[0] * cell)
        for a, b in zip(cells, cells[1:])
    )
    grid_line = f"grid A*: length {grid_len:.2f} m, cost {grid_cost:.2f}, every move valid on the OMPL map: {grid_ok}"
    print(grid_line, flush=True)
    record({"who": "astar", "length_m": grid_len, "cost": grid_cost, "valid_on_map": grid_ok})

    overrides = json.loads(args.ours)
    # Our returned edges, re-checked on OMPL's map with our step as the height window.
    ours_window = overrides.get("step_size_m", DEFAULT_WINDOW_M if args.step == "default" else float(args.step))
    mp_ours = Map(z, ok, cell, x0, y0, ours_window, overrides.get("max_height_step_m", args.max_height_step))
    cost_over = json.loads(args.ours_cost)
    label = args.ours_label or (
        "rover-planner rrt-star"
        + (f" planner {json.dumps(overrides)}" if overrides else "")
        + (f" cost {json.dumps(cost_over)}" if cost_over else "")
    )
    budgets = [float(b) for b in args.budgets.split(",")]
    rows = []

    def ompl_seed(budget, seed, acc, iterations=None, cap=None):
        cmd = [sys.executable, os.path.abspath(__file__), "--worker", "--map", npz,
               "--seed", str(seed), "--budget", str(cap or budget), "--step", str(args.step),
               "--max-height-step", str(args.max_height_step)]
        if args.ompl_range:
            cmd += ["--ompl-range", str(args.ompl_range)]
        if iterations:
            cmd += ["--iterations", str(iterations)]
        if args.simplify:
            cmd.append("--simplify")
        if args.no_height_step:
            cmd.append("--no-height-step")
        p = subprocess.run(cmd, capture_output=True, text=True)
        line = [ln for ln in p.stdout.splitlines() if ln.startswith("{")]
        if not line:
            raise SystemExit(f"OMPL worker failed: {p.stderr[-2000:]}")
        row = json.loads(line[-1])
        row.update(who="ompl", matched_iterations=iterations, load=os.getloadavg()[0])
        record(row)
        acc["its"].append(row["iterations"])
        acc["range"] = row.get("range_m")
        if "length_m" in row:
            acc["lens"].append(row["length_m"])
            acc["valid"] &= row["valid"] and row["end_gap_m"] < 1e-9
        if "simplified_length_m" in row:
            acc["simp"].append(row["simplified_length_m"])
            acc["valid"] &= row["simplified_valid"]
        print(f"  OMPL {budget:g} s{' matched ' + str(iterations) + ' it' if iterations else ''} "
              f"seed {seed}: {row.get('length_m', float('nan')):.2f} m, {row['iterations']} it, "
              f"{row['wall_s']:.2f} s, range {row.get('range_m', float('nan')):.2f} m", flush=True)

    def ompl_rows(budget, acc, iterations=None):
        name = "OMPL 2.0.1 RRTstar" + (f" (stopped at our median iterations, {iterations})" if iterations else "")
        if acc.get("range") is not None:
            name += f", range {acc['range']:.2f} m"
        rows.append((name + ("" if acc["valid"] else " (INVALID EDGE)"), budget, acc["lens"], acc["its"],
                     len(acc["lens"])))
        if acc["simp"]:
            rows.append((name + " + simplifySolution (after the budget)", budget, acc["simp"], acc["its"],
                         len(acc["simp"])))

    def ours_seed(budget, seed, acc):
        req = base_request(spec, s, g)
        req["planner"] = {
            "algorithm": "rrt-star",
            "seed": seed,
            "time_limit_ms": int(budget * 1000),
            **({} if args.step == "default" else {"step_size_m": float(args.step)}),
            **overrides,
        }
        if cost_over:
            req["cost"] = {"model": "reference-v1", **cost_over}
        out, wall = plan(args.bin, req, work, allow_fail=True)
        if "problem" in out:
            detail = out["problem"].get("detail", "")
            m = re.search(r"after (\d+) expansions|within (\d+) iterations", detail)
            n = int(next(x for x in m.groups() if x)) if m else 0
            row = {"who": "ours", "label": label, "budget_s": budget, "seed": seed,
                   "iterations": n, "wall_s": wall, "problem": detail, "load": os.getloadavg()[0]}
            record(row)
            acc["its"].append(n)
            print(f"  ours {budget:g} s seed {seed}: no path ({n} it)", flush=True)
            return
        smp = out["sampling"]
        vs = [(v[0], v[1]) for v in smp["vertices"]]
        # Re-checked with the window we used (reported since the step may be derived).
        window = smp.get("height_step_window_m", ours_window)
        mp_w = mp_ours if window == ours_window else Map(
            z, ok, cell, x0, y0, window, overrides.get("max_height_step_m", args.max_height_step))
        on_map = all(mp_w.motion_ok(*vs[i], *vs[i + 1]) for i in range(len(vs) - 1))
        acc["valid"] &= on_map
        row = {
            "who": "ours", "label": label, "budget_s": budget, "seed": seed,
            "length_m": out["path"]["length_m"], "cost": out["path"]["cost"],
            "raw_cost": smp["raw_cost"], "iterations": smp["iterations"],
            "tree_size": smp["tree_size"], "stop": smp["stop"],
            "step_size_m": smp.get("step_size_m"), "rewiring": smp.get("rewiring"),
            "extension": smp.get("extension"),
            "time_to_first_solution_ms": smp["time_to_first_solution_ms"],
            "rejections": smp["rejections"], "smoothing": smp["smoothing"],
            "wall_s": wall, "valid_on_map": on_map, "load": os.getloadavg()[0],
        }
        record(row)
        acc["lens"].append(row["length_m"])
        acc["its"].append(row["iterations"])
        acc["step"] = row["step_size_m"]
        print(f"  ours {budget:g} s seed {seed}: {row['length_m']:.2f} m, {row['iterations']} it, "
              f"step {row['step_size_m']} m", flush=True)

    def fresh():
        return {"lens": [], "its": [], "simp": [], "valid": True}

    for budget in budgets:
        # Ours and OMPL alternate seed by seed, so that both see the same load.
        ours, ompl = fresh(), fresh()
        for seed in range(1, args.seeds + 1):
            if args.only in ("ours", "both"):
                ours_seed(budget, seed, ours)
            if args.only in ("ompl", "both"):
                ompl_seed(budget, seed, ompl)
        if args.only in ("ours", "both"):
            name = label + (f", step {ours['step']:g} m" if ours.get("step") else "")
            rows.append((name + ("" if ours["valid"] else " (EDGE OFF THE OMPL MAP)"), budget, ours["lens"],
                         ours["its"], len(ours["lens"])))
        if args.only in ("ompl", "both"):
            ompl_rows(budget, ompl)
            matched = [float(b) for b in args.match_iterations.split(",") if b]
            if budget in matched and ours["its"]:
                target = int(statistics.median(ours["its"]))
                acc = fresh()
                for seed in range(1, args.seeds + 1):
                    ompl_seed(budget, seed, acc, iterations=target, cap=20 * budget)
                ompl_rows(budget, acc, iterations=target)

    head = (
        f"| planner | budget | solved | median length | min | max | vs grid A* | median iterations |\n"
        f"|---|---|---|---|---|---|---|---|\n"
    )
    lines = []
    for name, budget, lens, its, n in rows:
        med, lo, hi = summary(lens)
        vs = f"{(statistics.median(lens) / grid_len - 1) * 100:+.2f} %" if lens else "-"
        lines.append(
            f"| {name} | {budget:g} s | {n}/{args.seeds} | {med} m | {lo} m | {hi} m | {vs} | "
            f"{int(statistics.median(its)) if its else '-'} |"
        )
    table = head + "\n".join(lines) + f"\n| grid A* (8-connected, reference-v1) | - | - | {grid_len:.2f} m | | | | |\n"
    print()
    print(table)
    if args.results:
        with open(args.results, "a") as f:
            f.write(
                f"\n### {json.dumps(spec)}, step {args.step} m\n\n"
                f"{datetime.datetime.now().isoformat(timespec='minutes')}, {platform.node()}, "
                f"load average (1/5/15 min) before: {fmt_load(LOAD0)}, after: {fmt_load(os.getloadavg())}\n\n"
                f"    python3 {' '.join(sys.argv)}\n\n{terrain_line}; {grid_line}\n\n{table}"
            )


LOAD0 = os.getloadavg()


def fmt_load(la):
    return " ".join(f"{v:.2f}" for v in la)

if __name__ == "__main__":
    main()
