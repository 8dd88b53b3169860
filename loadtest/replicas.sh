#!/usr/bin/env bash
# One and then two replicas of the release binary on one PostgreSQL database (this
# machine's, trust auth), driven round-robin by the load generator at RATE jobs/s
# for DUR s; prints the loadtest report, the jobs per node and status, and the
# stored bytes. Needs `cargo build --release --bin rover-planner --example loadtest`.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=target/release/rover-planner
lg=target/release/examples/loadtest
rate=${RATE:-200}; dur=${DUR:-10}
run() { # $1 = number of replicas
  db=rp_load_$1_$$
  psql -q -h 127.0.0.1 -U postgres -d test -c "CREATE DATABASE $db" >/dev/null
  url="postgres://postgres@127.0.0.1:5432/$db"
  $bin migrate --database-url "$url" >/dev/null
  pids=(); urls=()
  for k in $(seq 1 "$1"); do
    port=$((18080 + k)); d=$(mktemp -d)
    $bin serve --addr 127.0.0.1:$port --data-dir "$d" --database-url "$url" --node-name r$k --log-format json >/dev/null 2>&1 &
    pids+=($!); urls+=("http://127.0.0.1:$port")
  done
  for u in "${urls[@]}"; do for _ in $(seq 100); do curl -sf "$u/readyz" >/dev/null && break; sleep 0.1; done; done
  echo "== $1 replica(s), rate $rate/s for $dur s"
  $lg --url "$(IFS=,; echo "${urls[*]}")" --rate "$rate" --duration-s "$dur" || echo "loadtest exit $?"
  psql -h 127.0.0.1 -U postgres -d "$db" -Atc "select node, status, count(*) from jobs group by 1,2 order by 1,2"
  # Results are compact (result_z, migration 4); `result` holds text only in rows
  # written before it. pg_column_size counts what is on disk (after TOAST).
  psql -h 127.0.0.1 -U postgres -d "$db" -Atc "select 'result bytes per job', round(avg(octet_length(result_z))), 'on disk', round(avg(pg_column_size(result_z))), 'text rows', count(result), 'request', round(avg(octet_length(request))) from jobs"
  psql -h 127.0.0.1 -U postgres -d "$db" -Atc "select 'jobs relation bytes per row', pg_total_relation_size('jobs') / greatest(count(*), 1) from jobs"
  psql -h 127.0.0.1 -U postgres -d "$db" -Atc "select 'database bytes', pg_database_size(current_database())"
  kill "${pids[@]}"; wait 2>/dev/null || true
  psql -q -h 127.0.0.1 -U postgres -d test -c "DROP DATABASE $db" >/dev/null
}
run 1
run 2
