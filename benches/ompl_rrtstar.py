#!/usr/bin/env python3
"""OMPL's RRT* on the same validity map as `benches/sampling_quality.rs` (issue 5).

NOT YET RUN: this session had no network beyond crates.io, so `pip install ompl`
(OMPL 2.x Python bindings from PyPI) could not be done and the script is untested.

    SQ_EXPORT=/tmp/validity.txt cargo bench --bench sampling_quality
    pip install ompl
    python3 benches/ompl_rrtstar.py /tmp/validity.txt --range 20 --budgets 1,5 --seeds 10

The map file is `rows cols cell_size` on the first line, then one line of 0/1 per grid
row (row 0 = south, 1 = traversable at 30 deg). Validity is the planner's rule: a point
is valid iff every cell carrying bilinear weight at it is traversable. Motions are
checked at a quarter cell (OMPL's discrete motion validator). The objective is path
length, so compare with `median length` in the Rust output.
"""

import argparse
import math
import statistics
import sys

from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou


def load(path):
    with open(path) as f:
        rows, cols, cell = f.readline().split()
        rows, cols, cell = int(rows), int(cols), float(cell)
        ok = [line.strip() for line in f if line.strip()]
    assert len(ok) == rows and all(len(r) == cols for r in ok)
    return rows, cols, cell, [[ch == "1" for ch in r] for r in ok]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("map")
    ap.add_argument("--range", type=float, default=20.0, help="RRT* range, metres")
    ap.add_argument("--budgets", default="1,5", help="seconds, comma separated")
    ap.add_argument("--seeds", type=int, default=10)
    args = ap.parse_args()
    rows, cols, cell, ok = load(args.map)
    xmax, ymax = (cols - 1) * cell, (rows - 1) * cell

    def valid(state):
        x, y = state[0] / cell, state[1] / cell
        if not (0.0 <= x <= cols - 1 and 0.0 <= y <= rows - 1):
            return False
        c0, r0 = min(int(math.floor(x)), cols - 2), min(int(math.floor(y)), rows - 2)
        tc, tr = x - c0, y - r0
        for dr, wr in ((0, 1 - tr), (1, tr)):
            for dc, wc in ((0, 1 - tc), (1, tc)):
                if wr * wc > 0 and not ok[r0 + dr][c0 + dc]:
                    return False
        return True

    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(0, 0.0)
    bounds.setHigh(0, xmax)
    bounds.setLow(1, 0.0)
    bounds.setHigh(1, ymax)
    space.setBounds(bounds)
    for budget in [float(b) for b in args.budgets.split(",")]:
        lengths = []
        for seed in range(args.seeds):
            ou.RNG.setSeed(seed + 1)  # OMPL rejects seed 0
            ss = og.SimpleSetup(space)
            ss.setStateValidityChecker(ob.StateValidityCheckerFn(valid))
            si = ss.getSpaceInformation()
            si.setStateValidityCheckingResolution(0.25 * cell / max(xmax, ymax))
            start, goal = ob.State(space), ob.State(space)
            start[0], start[1] = 0.0, 0.0
            goal[0], goal[1] = xmax, ymax
            ss.setStartAndGoalStates(start, goal, cell)
            ss.getProblemDefinition().setOptimizationObjective(
                ob.PathLengthOptimizationObjective(si)
            )
            planner = og.RRTstar(si)
            planner.setRange(args.range)
            ss.setPlanner(planner)
            if ss.solve(budget) and ss.haveExactSolutionPath():
                lengths.append(ss.getSolutionPath().length())
        if lengths:
            print(
                f"OMPL RRT* {budget:g} s, {args.seeds} seeds: median length "
                f"{statistics.median(lengths):.2f} m, solved {len(lengths)}"
            )
        else:
            print(f"OMPL RRT* {budget:g} s: no solution", file=sys.stderr)


if __name__ == "__main__":
    main()
