"""Times pyastar2d (C++ A* over per-cell weights) corner to corner on the weights
`examples/peer_weights.rs` writes, best of N runs.

    python benches/peers/pyastar2d_peer.py /tmp/w.f32 ROWS COLS SR SC GR GC [RUNS]

Prints the best time, the path's length in cells and its summed weights.
Run it interleaved with `plan_timing` (benches/peers/compare.sh) so both see the
same state of the machine.
"""

import sys
import time

import numpy as np
import pyastar2d


def main() -> None:
    path, rows, cols, sr, sc, gr, gc = sys.argv[1:8]
    runs = int(sys.argv[8]) if len(sys.argv) > 8 else 5
    rows, cols = int(rows), int(cols)
    weights = np.fromfile(path, dtype="<f4").reshape(rows, cols)
    start, goal = (int(sr), int(sc)), (int(gr), int(gc))
    best, found = float("inf"), None
    for _ in range(runs):
        t0 = time.perf_counter()
        found = pyastar2d.astar_path(weights, start, goal, allow_diagonal=True)
        best = min(best, time.perf_counter() - t0)
    if found is None:
        print(f"pyastar2d_s {best:.6f} no path")
        return
    cost = float(weights[found[1:, 0], found[1:, 1]].sum())
    print(f"pyastar2d_s {best:.6f} cells {len(found)} cost {cost:.3f}")


if __name__ == "__main__":
    main()
