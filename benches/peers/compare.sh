#!/usr/bin/env bash
# Times pyastar2d and our A* as a request gets it by default (two-sided at this
# size; octile and Euclidean) on one generated terrain, interleaved, so both see
# the same state of a noisy machine.
#
#   python3 -m venv /tmp/pyenv && /tmp/pyenv/bin/pip install pyastar2d numpy
#   PYTHON=/tmp/pyenv/bin/python benches/peers/compare.sh [ROUNDS] [TERRAIN_JSON]
#
# Each line: the clock, then the best of 5 of each planner.
set -euo pipefail
cd "$(dirname "$0")/../.."
rounds=${1:-4}
terrain=${2:-'{"generator":"fractal","rows":2048,"cols":2048,"cell_size":0.5,"seed":7}'}
python=${PYTHON:-python3}
cargo build --release --quiet --example plan_timing --example peer_weights
weights=$(mktemp)
trap 'rm -f "$weights"' EXIT
problem=$(target/release/examples/peer_weights "$terrain" "$weights")
# Our default search with heuristic $1: the best of 5, in seconds.
ours() {
  RUNS=5 target/release/examples/plan_timing "$terrain" astar "$1" 2>/dev/null |
    grep -o 'plan_s [0-9.]*' | cut -d' ' -f2
}
for _ in $(seq "$rounds"); do
  peer=$("$python" benches/peers/pyastar2d_peer.py "$weights" $problem 5 | cut -d' ' -f2)
  echo "$(date -u +%T) ours octile $(ours octile) s, euclidean $(ours euclidean) s, pyastar2d $peer s"
done
