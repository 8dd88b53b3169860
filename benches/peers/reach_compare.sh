#!/usr/bin/env bash
# Full-raster cost-distance, ours against scikit-image's MCP_Geometric.find_costs and
# scipy's csgraph.dijkstra, back to back on the same problem (the `fractal` terrain,
# reference-v1, 30 deg, from the traversable cell nearest the centre), at each size.
#
#   python3 -m pip install --user scikit-image scipy numpy
#   PYTHON=python3 benches/peers/reach_compare.sh [RUNS] [SIZES...]
#
# `examples/reach_timing` times ours (best of RUNS) and writes the problem (heights'
# per-cell cost surface for MCP, our exact edge costs for scipy, our raster) to a
# temporary directory; `cost_distance_peers.py` times the peers on it (best of RUNS)
# and fails unless scipy's distances equal ours (<= 1e-6 relative, same cells
# reached). Prints one markdown table; the ratio is the faster peer's time (scipy's
# Dijkstra alone, or MCP, whichever is less) over ours.
set -euo pipefail
cd "$(dirname "$0")/../.."
runs=${1:-5}
shift || true
sizes=("$@")
[ ${#sizes[@]} -gt 0 ] || sizes=(1024 2048)
python=${PYTHON:-python3}
target=${CARGO_TARGET_DIR:-target}
cargo build --release --quiet --example reach_timing
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
echo "| terrain | ours cost_to_come (s) | MCP_Geometric.find_costs (s) | scipy graph build (s) | scipy dijkstra (s) | faster peer / ours | scipy = ours |"
echo "|---|---|---|---|---|---|---|"
for n in "${sizes[@]}"; do
  terrain="{\"generator\":\"fractal\",\"rows\":$n,\"cols\":$n,\"cell_size\":0.5,\"seed\":7}"
  ours=$(RUNS=$runs "$target/release/examples/reach_timing" "$terrain" "$dir/$n" | grep -o 'reach_s [0-9.]*' | cut -d' ' -f2)
  peers=$("$python" benches/peers/cost_distance_peers.py "$dir/$n" "$runs")
  rm -rf "${dir:?}/$n"
  "$python" - "$n" "$ours" "$peers" <<'PY'
import json, sys
n, ours, p = sys.argv[1], float(sys.argv[2]), json.loads(sys.argv[3])
mcp, build, dij = p["mcp_find_costs_s"], p["scipy_graph_build_s"], p["scipy_dijkstra_s"]
best = min(mcp, dij)
print(f"| fractal {n}^2 | {ours:.3f} | {mcp:.3f} | {build:.3f} | {dij:.3f} | {best / ours:.1f}x "
      f"| {p['exact_match']} (max rel diff {p['scipy_vs_ours_max_rel_diff']:.1e}) |")
PY
done
