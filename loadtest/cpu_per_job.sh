#!/usr/bin/env bash
# CPU per job of the server and of the generator, over one load run.
#
#   cargo build --release --bin rover-planner --example loadtest
#   loadtest/cpu_per_job.sh RATE DURATION_S
#
# Starts a server on 127.0.0.1:18080 with a fresh data dir, offers RATE jobs/s for
# DURATION_S seconds (`--poll-ms 0`: every job is fetched once after the window),
# then prints the generator's report and both processes' CPU time (user + system)
# divided by the jobs completed. The server's comes from /proc/<pid>/stat, the
# generator's from /usr/bin/time.
set -euo pipefail
rate=${1:?rate}
duration=${2:?duration in seconds}
cd "$(git rev-parse --show-toplevel)"
data=$(mktemp -d)
target/release/rover-planner serve --addr 127.0.0.1:18080 --data-dir "$data" \
  --queue-capacity 4096 >"$data/server.log" 2>&1 &
server=$!
trap 'kill $server 2>/dev/null || true; rm -rf "$data"' EXIT
sleep 1.5
ticks() { awk '{print $14 + $15}' "/proc/$server/stat"; }
t0=$(ticks)
out=$(/usr/bin/time -f "gen_cpu_s %U %S" target/release/examples/loadtest \
  --url http://127.0.0.1:18080 --rate "$rate" --duration-s "$duration" --poll-ms 0 2>&1)
t1=$(ticks)
hz=$(getconf CLK_TCK)
echo "$out" | grep -v gen_cpu
n=$(echo "$out" | grep -oP 'completed \K[0-9]+')
echo "$out" | grep gen_cpu | awk -v n="$n" '{printf "generator CPU %.3f ms/job\n", ($2 + $3) * 1000 / n}'
awk -v a="$t0" -v b="$t1" -v hz="$hz" -v n="$n" \
  'BEGIN {printf "server CPU %.3f ms/job (%.2f s for %d jobs)\n", (b - a) / hz * 1000 / n, (b - a) / hz, n}'
