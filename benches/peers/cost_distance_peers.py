"""Times two Python peers of full-raster cost-distance on the problem
`examples/reach_timing.rs` writes (same terrain, same source cell), best of N:

(a) scikit-image's `MCP_Geometric(costs).find_costs([source])` on the per-cell
    cost surface `cell_costs.f64` (the natural MCP formulation: a move costs the
    mean of its two cells' costs times its length in cells, 1 or sqrt(2), so it
    is approximate by construction: no per-move slope or normal term, and
    diagonals may cut blocked corners);
(b) scipy's `csgraph.dijkstra` from the source over an 8-connected directed graph
    whose edges carry our exact `reference-v1` move costs (`edges.f64`), with the
    graph's construction (CSR from the edge blocks) timed separately.

    python3 benches/peers/cost_distance_peers.py DIR [RUNS]

Prints one JSON object. scipy's distances are compared with ours (`ours.f64`): the
same cells must be reached and the largest relative difference must be <= 1e-6
(an independent check that our raster is exact), else the script exits 1.
MCP's costs are compared too, for information only (they are a different model).
"""

import json
import sys
import time

import numpy as np
import scipy
import skimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from skimage.graph import MCP_Geometric


def best_of(runs, f):
    best, out = float("inf"), None
    for _ in range(runs):
        t0 = time.perf_counter()
        out = f()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main() -> None:
    d = sys.argv[1]
    runs = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    meta = json.load(open(f"{d}/meta.json"))
    rows, cols = meta["rows"], meta["cols"]
    n = rows * cols
    sr, sc = meta["source"]
    src = sr * cols + sc
    ours = np.fromfile(f"{d}/ours.f64", dtype="<f8")

    # (a) MCP_Geometric on the per-cell surface.
    costs = np.fromfile(f"{d}/cell_costs.f64", dtype="<f8").reshape(rows, cols)

    def mcp():
        m = MCP_Geometric(costs, fully_connected=True)
        cum, _ = m.find_costs([(sr, sc)])
        return cum

    mcp_s, cum = best_of(runs, mcp)
    cum = cum.ravel()

    # (b) scipy: the graph from our exact edge costs, then Dijkstra.
    edges = np.fromfile(f"{d}/edges.f64", dtype="<f8").reshape(8, n)
    moves = meta["moves"]
    idx = np.arange(n, dtype=np.int64)

    def build():
        heads, tails, weights = [], [], []
        for m, (dr, dc) in enumerate(moves):
            w = edges[m]
            ok = np.isfinite(w)
            i = idx[ok]
            heads.append(i)
            tails.append(i + dr * cols + dc)
            weights.append(w[ok])
        i, j, w = np.concatenate(heads), np.concatenate(tails), np.concatenate(weights)
        return csr_matrix((w, (i, j)), shape=(n, n))

    build_s, graph = best_of(runs, build)
    dijkstra_s, dist = best_of(runs, lambda: dijkstra(graph, directed=True, indices=src))

    reached_ours, reached_scipy = np.isfinite(ours), np.isfinite(dist)
    same_cells = bool(np.array_equal(reached_ours, reached_scipy))
    both = reached_ours & reached_scipy
    rel = np.abs(dist[both] - ours[both]) / np.maximum(np.abs(ours[both]), 1.0)
    max_rel = float(rel.max()) if rel.size else 0.0
    mcp_both = np.isfinite(cum) & reached_ours
    mcp_rel = np.abs(cum[mcp_both] - ours[mcp_both]) / np.maximum(ours[mcp_both], 1.0)
    out = {
        "rows": rows,
        "cols": cols,
        "source": [sr, sc],
        "runs": runs,
        "skimage": skimage.__version__,
        "scipy": scipy.__version__,
        "numpy": np.__version__,
        "mcp_find_costs_s": round(mcp_s, 6),
        "scipy_graph_build_s": round(build_s, 6),
        "scipy_dijkstra_s": round(dijkstra_s, 6),
        "scipy_edges": int(graph.nnz),
        "reached_ours": int(reached_ours.sum()),
        "reached_scipy": int(reached_scipy.sum()),
        "reached_mcp": int(np.isfinite(cum).sum()),
        "scipy_vs_ours_max_rel_diff": max_rel,
        "mcp_vs_ours_median_rel_diff": float(np.median(mcp_rel)) if mcp_rel.size else None,
        "exact_match": same_cells and max_rel <= 1e-6,
    }
    print(json.dumps(out))
    if not out["exact_match"]:
        sys.exit(1)


if __name__ == "__main__":
    main()
