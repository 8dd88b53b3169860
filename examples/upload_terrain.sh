#!/usr/bin/env bash
# Upload a small height grid (a DEM as JSON), print its stats, save its map as terrain.png.
# Usage: BASE=... OUT_DIR=/tmp ./upload_terrain.sh
set -euo pipefail
BASE="${BASE:-http://127.0.0.1:8080}"
OUT_DIR="${OUT_DIR:-.}"
# A 4 x 5 grid, row 0 = south, 2 m cells, heights in metres.
body=$(curl -fsS "$BASE/v1/terrains" ${AUTH:+-H "Authorization: $AUTH"} \
  -H 'Content-Type: application/json' \
  -d '{"rows": 4, "cols": 5, "cell_size": 2.0,
       "heights": [0,0,1,1,2, 0,1,1,2,2, 1,1,2,2,3, 1,2,2,3,3]}')
printf '%s\n' "$body"
id=$(printf '%s' "$body" | grep -o '"id":"[^"]*"' | head -n1 | cut -d'"' -f4)
curl -fsS ${AUTH:+-H "Authorization: $AUTH"} -o "$OUT_DIR/terrain.png" \
  "$BASE/v1/terrains/$id/render.png?max_slope_deg=20"
echo "wrote $OUT_DIR/terrain.png"
