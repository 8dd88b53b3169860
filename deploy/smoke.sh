#!/usr/bin/env bash
# Through the load balancer only, as a client of compose.yaml's topology sees it:
# jobs submitted to $LB run on both replicas; a job is followed over SSE and
# cancelled through the balancer; then one replica is killed (SIGKILL, the first
# of $PIDS) while jobs run, and every accepted job still ends succeeded, once.
#
#   deploy/local.sh deploy/smoke.sh        (sets LB and PIDS)
set -euo pipefail
: "${LB:?the load balancer URL}" "${PIDS:?the replicas pids, first one is killed}"
fail() { echo "smoke: FAIL: $*" >&2; exit 1; }
submit() { curl -sf -X POST "$LB/v1/jobs" -H 'content-type: application/json' -d "$1" | jq -r .id; }
small() { echo "{\"terrain\":{\"generator\":\"plane\",\"rows\":300,\"cols\":300},\"start\":[$(( $1 % 7 )),0],\"goal\":[290,$(( 250 - $1 % 11 ))],\"planner\":{\"algorithm\":\"dijkstra\"}}"; }
wait_final() { # $@ = ids; prints "node status" per id once all are final
  for id in "$@"; do
    for _ in $(seq 600); do
      v=$(curl -sf "$LB/v1/jobs/$id") || { sleep 0.1; continue; }
      case $(jq -r .status <<<"$v") in succeeded|failed|cancelled) break ;; esac
      sleep 0.1
    done
    jq -r '"\(.node) \(.status)"' <<<"$v"
  done
}

# 1. Round-robin: jobs through one address run on both replicas.
ids=(); for i in $(seq 1 40); do ids+=("$(submit "$(small "$i")")"); done
out=$(wait_final "${ids[@]}")
[ "$(grep -c ' succeeded$' <<<"$out")" = 40 ] || fail "not all 40 succeeded: $out"
nodes=$(cut -d' ' -f1 <<<"$out" | sort -u | tr '\n' ' ')
[ "$(wc -w <<<"$nodes")" = 2 ] || fail "jobs ran on $nodes only"
echo "smoke: 40 jobs through the balancer succeeded, on nodes: $nodes"

# 2. SSE through the balancer, then a cancel through it.
long='{"terrain":{"generator":"plane","rows":2000,"cols":2000},"planner":{"algorithm":"dijkstra","bidirectional":false}}'
id=$(submit "$long")
# The stream must carry progress (an event with expanded > 0) while it runs.
seen=$(timeout 30 curl -sN "$LB/v1/jobs/$id/events" | grep -m1 -o '"expanded":[1-9][0-9]*' || true)
[ -n "$seen" ] || fail "no progress over SSE through the balancer within 30 s"
ran_on=$(curl -sf "$LB/v1/jobs/$id" | jq -r .node)
t0=$(date +%s%N)
curl -sf -X DELETE "$LB/v1/jobs/$id" >/dev/null
status=$(wait_final "$id" | cut -d' ' -f2)
[ "$status" = cancelled ] || fail "the long job ended $status, not cancelled"
echo "smoke: SSE showed progress ($seen, running on $ran_on) and it was cancelled through the balancer ($(( ($(date +%s%N) - t0) / 1000000 )) ms to final)"

# 3. Kill one replica while 60 jobs are in flight: none lost, none failed.
ids=(); for i in $(seq 1 60); do ids+=("$(submit "$(small "$i")")"); done
victim=${PIDS%% *}
kill -9 "$victim"
echo "smoke: killed replica pid $victim with jobs in flight"
for i in $(seq 61 80); do ids+=("$(submit "$(small "$i")")"); done
out=$(wait_final "${ids[@]}")
ok=$(grep -c ' succeeded$' <<<"$out" || true)
[ "$ok" = 80 ] || fail "$ok of 80 succeeded after the kill: $(sort <<<"$out" | uniq -c)"
echo "smoke: all 80 jobs succeeded across the kill; by node: $(cut -d' ' -f1 <<<"$out" | sort | uniq -c | tr -s ' \n' ' ')"
