#!/usr/bin/env bash
# Generates TypeScript types from the committed openapi/openapi.json with
# openapi-typescript (pinned in package-lock.json) and type-checks example.ts
# against them with `tsc --noEmit`. Needs node and npm (the npm registry).
set -euo pipefail
cd "$(dirname "$0")"
npm ci --no-audit --no-fund --loglevel=error
rm -rf generated
# `--default-non-nullable false`: a field with a default stays optional, as it is
# in a request (openapi-typescript otherwise types it as always present).
npx openapi-typescript ../../openapi/openapi.json --default-non-nullable false -o generated/schema.d.ts
npx tsc --noEmit -p .
echo "openapi-typescript: types generated; example.ts type-checks"
