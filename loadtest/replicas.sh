#!/usr/bin/env bash
# One and then two replicas of the release binary on one PostgreSQL database (this
# machine's, trust auth), driven round-robin by the load generator at each rate of
# RATES (jobs/s) for DUR s, a fresh database per run; prints each loadtest report,
# the jobs per node and status, the stored bytes, and at the end one summary row
# per run. Needs `cargo build --release --bin rover-planner --example loadtest`.
#
#   RATES="200 400 600" REPLICAS="1 2" DUR=10 POLL_MS=0 QUEUE=64 loadtest/replicas.sh
# (QUEUE is each replica's --queue-capacity, the server's default 64 unless set)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=target/release/rover-planner
lg=target/release/examples/loadtest
rates=${RATES:-${RATE:-200}}; dur=${DUR:-10}; poll=${POLL_MS:-5}
summary=()
run() { # $1 = number of replicas, $2 = rate
  db=rp_load_$1_$$
  psql -q -h 127.0.0.1 -U postgres -d test -c "CREATE DATABASE $db" >/dev/null
  url="postgres://postgres@127.0.0.1:5432/$db"
  $bin migrate --database-url "$url" >/dev/null
  pids=(); urls=()
  for k in $(seq 1 "$1"); do
    port=$((18080 + k)); d=$(mktemp -d)
    $bin serve --addr 127.0.0.1:$port --data-dir "$d" --database-url "$url" --node-name r$k \
      --queue-capacity "${QUEUE:-64}" --log-format json >/dev/null 2>&1 &
    pids+=($!); urls+=("http://127.0.0.1:$port")
  done
  for u in "${urls[@]}"; do for _ in $(seq 100); do curl -sf "$u/readyz" >/dev/null && break; sleep 0.1; done; done
  echo "== $1 replica(s), rate $2/s for $dur s"
  out=$($lg --url "$(IFS=,; echo "${urls[*]}")" --rate "$2" --duration-s "$dur" --poll-ms "$poll" 2>&1 || echo "loadtest exit $?")
  echo "$out"
  nodes=$(psql -h 127.0.0.1 -U postgres -d "$db" -Atc "select string_agg(node || ' ' || n, ', ' order by node) from (select node, count(*) n from jobs group by 1) t")
  psql -h 127.0.0.1 -U postgres -d "$db" -Atc "select node, status, count(*) from jobs group by 1,2 order by 1,2"
  # Results are compact (result_z, migration 4); `result` holds text only in rows
  # written before it. pg_column_size counts what is on disk (after TOAST).
  psql -h 127.0.0.1 -U postgres -d "$db" -Atc "select 'result bytes per job', round(avg(octet_length(result_z))), 'on disk', round(avg(pg_column_size(result_z))), 'text rows', count(result), 'request', round(avg(octet_length(request))) from jobs"
  psql -h 127.0.0.1 -U postgres -d "$db" -Atc "select 'jobs relation bytes per row', pg_total_relation_size('jobs') / greatest(count(*), 1) from jobs"
  psql -h 127.0.0.1 -U postgres -d "$db" -Atc "select 'database bytes', pg_database_size(current_database())"
  kill "${pids[@]}"; wait 2>/dev/null || true
  psql -q -h 127.0.0.1 -U postgres -d test -c "DROP DATABASE $db" >/dev/null
  acc=$(grep -o '^accepted [0-9]*' <<<"$out" | cut -d' ' -f2)
  rej=$(grep -o '| 429 [0-9]*' <<<"$out" | cut -d' ' -f3)
  done_=$(grep -o '^completed [0-9]*' <<<"$out" | cut -d' ' -f2)
  lost=$(grep -o 'lost [0-9]*' <<<"$out" | cut -d' ' -f2)
  sus=$(grep -o '= [0-9]* jobs/s$' <<<"$out" | tail -1 | cut -d' ' -f2)
  sub=$(grep '^submit latency' <<<"$out" | awk '{print $5 " / " $9}')
  s2d=$(grep '^submit-to-done' <<<"$out" | awk '{print $4 " / " $8}')
  summary+=("| $1 | $2 | $acc | $rej | $done_ | $lost | $sus | $sub | $s2d | $nodes |")
}
for r in ${REPLICAS:-1 2}; do for rate in $rates; do run "$r" "$rate"; done; done
echo
echo "| replicas | offered jobs/s | accepted | 429 | completed | lost | sustained jobs/s | submit p50 / p99 ms | submit-to-done p50 / p99 ms | ran on |"
echo "|---|---|---|---|---|---|---|---|---|---|"
printf '%s\n' "${summary[@]}"
