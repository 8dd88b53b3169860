#!/usr/bin/env bash
# Fetch a finished job's result as GeoJSON, CSV and a PNG map into $OUT_DIR (default .).
# Usage: BASE=... OUT_DIR=/tmp ./geojson_png.sh /v1/jobs/<id>
set -euo pipefail
BASE="${BASE:-http://127.0.0.1:8080}"
JOB="${1:?usage: geojson_png.sh /v1/jobs/<id>}"
OUT_DIR="${OUT_DIR:-.}"
for f in geojson csv png; do
  curl -fsS ${AUTH:+-H "Authorization: $AUTH"} -o "$OUT_DIR/result.$f" "$BASE$JOB/result?format=$f"
  echo "wrote $OUT_DIR/result.$f"
done
