#!/usr/bin/env bash
# Submit a large job and cancel it; prints the job's status after the cancel.
# Usage: BASE=... ./cancel.sh
set -euo pipefail
BASE="${BASE:-http://127.0.0.1:8080}"
loc=$(curl -fsS -D - -o /dev/null "$BASE/v1/jobs" ${AUTH:+-H "Authorization: $AUTH"} \
  -H 'Content-Type: application/json' \
  -d '{"terrain": {"generator": "plane", "rows": 1500, "cols": 1500},
       "planner": {"algorithm": "dijkstra"}}' | tr -d '\r' | sed -n 's/^[Ll]ocation: //p')
curl -fsS -X DELETE ${AUTH:+-H "Authorization: $AUTH"} "$BASE$loc" |
  grep -o '"status":"[a-z]*"' | head -n1
