#!/usr/bin/env bash
# The console's browser test: starts the debug server on a free port with a
# temporary data directory, runs console.mjs (playwright-core, pinned in
# package-lock.json) in headless chromium against it, once on an open server and
# once with an API key, and stops the server. The screenshot of the open run is
# ci-artefacts/console.png. Needs cargo, node/npm, /usr/bin/chromium (Debian's
# `chromium`) and ../shared/data/real/lidar_dem.tif.
# UPDATE_SCREENSHOT=1 also copies it to docs/img/console.png.
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$(pwd)
chromium_bin="${CHROMIUM:-/usr/bin/chromium}"
dem="$root/../shared/data/real/lidar_dem.tif"
[ -x "$chromium_bin" ] || { echo "no chromium at $chromium_bin (apt-get install chromium)"; exit 1; }
[ -f "$dem" ] || { echo "no $dem"; exit 1; }

cargo build --locked --quiet --bin rover-planner
bin="${CARGO_TARGET_DIR:-$root/target}/debug/rover-planner"
(cd tests/browser && npm ci --no-audit --no-fund --loglevel=error)

dir=$(mktemp -d)
pid=""
stop() {
  if [ -n "$pid" ]; then
    kill "$pid" 2>/dev/null || true
    wait "$pid" 2>/dev/null || true
  fi
  pid=""
}
trap 'stop; rm -rf "$dir"' EXIT

# Starts the server with extra flags "$@"; sets $base.
start() {
  : >"$dir/stdout"
  "$bin" serve --addr 127.0.0.1:0 --data-dir "$dir/data-$1" "${@:2}" >"$dir/stdout" 2>"$dir/stderr-$1" &
  pid=$!
  for _ in $(seq 1 100); do grep -q '^listening on ' "$dir/stdout" && break; sleep 0.1; done
  base=$(sed -n 's/^listening on //p' "$dir/stdout" | head -n1)
  [ -n "$base" ] || { echo "server did not start"; cat "$dir/stderr-$1"; exit 1; }
}

mkdir -p ci-artefacts
echo "-- open server"
start open
node tests/browser/console.mjs "$base" "$dem" --chromium "$chromium_bin" --shot ci-artefacts/console.png
stop

echo "-- server with an API key"
key="console-$(date +%s%N)"
echo "operator:$key" >"$dir/keys"
start keyed --api-keys-file "$dir/keys"
node tests/browser/console.mjs "$base" "$dem" --chromium "$chromium_bin" --key "$key" --shot ci-artefacts/console-key.png
stop

if [ "${UPDATE_SCREENSHOT:-}" = 1 ]; then
  mkdir -p docs/img
  cp ci-artefacts/console.png docs/img/console.png
  echo "docs/img/console.png updated"
fi
