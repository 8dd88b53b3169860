#!/usr/bin/env bash
# Poll a job until it is finished; prints its final status line and exits 0 on success.
# Usage: BASE=... ./poll.sh /v1/jobs/<id>
set -euo pipefail
BASE="${BASE:-http://127.0.0.1:8080}"
JOB="${1:?usage: poll.sh /v1/jobs/<id>}"
for _ in $(seq 1 600); do
  body=$(curl -fsS ${AUTH:+-H "Authorization: $AUTH"} "$BASE$JOB")
  status=$(printf '%s' "$body" | grep -o '"status":"[a-z]*"' | head -n1 | cut -d'"' -f4)
  case "$status" in
    queued|running) sleep 0.2 ;;
    succeeded) echo "status: $status"; exit 0 ;;
    *) echo "status: $status"; printf '%s\n' "$body" >&2; exit 1 ;;
  esac
done
echo "timed out waiting for $JOB" >&2
exit 1
