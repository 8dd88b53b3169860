#!/usr/bin/env bash
# Generates the Python client from the committed openapi/openapi.json (the
# generator must print no warning) and drives a live debug server with it
# (drive.py). Needs ./target/debug/rover-planner (cargo build) and the real DEMs
# in ../shared/data/real.
set -euo pipefail
cd "$(dirname "$0")/../.."
python3 -m pip install --quiet --disable-pip-version-check -r clients/python/requirements.txt
gen=clients/python/generated
rm -rf "$gen"
mkdir -p "$gen"
log="$gen/generate.log"
scripts=$(python3 -c 'import sysconfig; print(sysconfig.get_path("scripts"))')
"$scripts/openapi-python-client" generate --path openapi/openapi.json \
  --config clients/python/config.yaml --meta none --output-path "$gen/rover_planner_client" >"$log" 2>&1 \
  || { cat "$log"; echo "openapi-python-client failed"; exit 1; }
if grep -qiE "warning|unable|error" "$log"; then
  cat "$log"
  echo "openapi-python-client warned on openapi/openapi.json"
  exit 1
fi
echo "openapi-python-client: generated with no warnings"

dir=$(mktemp -d)
# With a key, as an operations team runs it: the client sends it on every call.
key="drive-$(date +%s%N)"
echo "ground-station:$key" >"$dir/keys"
./target/debug/rover-planner serve --addr 127.0.0.1:0 --data-dir "$dir/data" --api-keys-file "$dir/keys" \
  >"$dir/stdout" 2>"$dir/stderr" &
pid=$!
trap 'kill $pid 2>/dev/null || true; rm -rf "$dir"' EXIT
for _ in $(seq 1 100); do grep -q '^listening on ' "$dir/stdout" && break; sleep 0.1; done
base=$(sed -n 's/^listening on //p' "$dir/stdout" | head -n1)
[ -n "$base" ] || { echo "server did not start"; cat "$dir/stderr"; exit 1; }
PYTHONPATH="$gen" python3 clients/python/drive.py "$base" "$key" ../shared/data/real/lidar_dem.tif
