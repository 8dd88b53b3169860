#!/usr/bin/env bash
# compose.yaml's topology without Docker, on one machine: a fresh database on the
# PostgreSQL server at $PGURL_BASE, two replicas of the release binary, and nginx
# (deploy/nginx.conf with the replicas' addresses put in) on $LB_PORT. Runs until
# Ctrl-C, then stops everything and drops the database.
#
#   cargo build --release --bin rover-planner
#   deploy/local.sh            # then http://127.0.0.1:8090/
#
# Needs nginx on PATH (Debian: apt-get install nginx-light) and psql.
set -euo pipefail
cd "$(dirname "$0")/.."
base=${PGURL_BASE:-postgres://postgres@127.0.0.1:5432}
lb_port=${LB_PORT:-8090}
bin=${BIN:-target/release/rover-planner}
db=rp_local_$$
work=$(mktemp -d)
pids=()
cleanup() {
  kill "${pids[@]}" 2>/dev/null || true
  kill "$(cat "$work/nginx.pid" 2>/dev/null)" 2>/dev/null || true
  wait 2>/dev/null || true
  psql -q "$base/postgres" -c "DROP DATABASE IF EXISTS $db" >/dev/null 2>&1 || true
  rm -rf "$work"
}
trap cleanup EXIT INT TERM
psql -q "$base/postgres" -c "CREATE DATABASE $db" >/dev/null
url="$base/$db"
"$bin" migrate --database-url "$url"
for r in a:18181 b:18182; do
  name=${r%%:*}; port=${r##*:}
  "$bin" serve --addr "127.0.0.1:$port" --data-dir "$work/data-$name" \
    --database-url "$url" --node-name "planner-$name" ${SERVE_ARGS:-} \
    >"$work/planner-$name.log" 2>&1 &
  pids+=($!)
  echo "planner-$name: pid $! on 127.0.0.1:$port (log $work/planner-$name.log)"
done
for port in 18181 18182; do
  for _ in $(seq 100); do curl -sf "http://127.0.0.1:$port/readyz" >/dev/null && break; sleep 0.1; done
done
sed -e "s#planner-a:8080#127.0.0.1:18181#; s#planner-b:8080#127.0.0.1:18182#" \
    -e "s#listen 8080;#listen 127.0.0.1:$lb_port;#" \
    -e "s#pid /tmp/nginx.pid;#pid $work/nginx.pid;#" \
    -e "s#/tmp/nginx-#$work/nginx-#g" deploy/nginx.conf >"$work/nginx.conf"
nginx -p "$work" -c "$work/nginx.conf" -g "daemon off;" 2>"$work/nginx.log" &
pids+=($!)
echo "load balancer: http://127.0.0.1:$lb_port/ (database $url)"
if [ $# -gt 0 ]; then
  sleep 0.5
  LB="http://127.0.0.1:$lb_port" PIDS="${pids[*]}" "$@"
else
  wait
fi
