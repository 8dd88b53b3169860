#!/usr/bin/env bash
# Submit the thesis scenario as a job; prints the job's Location (e.g. /v1/jobs/<id>).
# Usage: BASE=http://127.0.0.1:8080 ./plan.sh   (add -H "Authorization: Bearer KEY" via $AUTH)
set -euo pipefail
BASE="${BASE:-http://127.0.0.1:8080}"
curl -fsS -D - -o /dev/null "$BASE/v1/jobs" ${AUTH:+-H "Authorization: $AUTH"} \
  -H 'Content-Type: application/json' \
  -d '{"terrain": {"generator": "thesis", "rows": 60, "cols": 60},
       "start": {"row": 0, "col": 0}, "goal": {"row": 59, "col": 59},
       "constraints": {"max_slope_deg": 30}}' |
  tr -d '\r' | sed -n 's/^[Ll]ocation: //p'
