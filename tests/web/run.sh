#!/usr/bin/env bash
# CTest entry of the dashboard browser test: checks node, chromium and playwright-core, then runs
# dashboard.test.mjs. A missing prerequisite skips (exit 77) with the reason, or fails when
# LEGIK_REQUIRE_BROWSER=1 (CI). Usage: run.sh LEGIKD SCRATCH_DIR [LEGIK]
# (with the legik CLI, the test also replays two shared trials combined as two subjects)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
chromium="${LEGIK_CHROMIUM:-/usr/bin/chromium}"

missing() {
  if [[ "${LEGIK_REQUIRE_BROWSER:-0}" == "1" ]]; then
    echo "FAIL: $1 and LEGIK_REQUIRE_BROWSER=1" >&2
    exit 1
  fi
  echo "SKIP: $1"
  exit 77
}

command -v node >/dev/null || missing "node not found (tools/setup.sh --test installs nodejs)"
[[ -x "$chromium" ]] || missing "$chromium not found (tools/setup.sh --test installs chromium, or set LEGIK_CHROMIUM)"
[[ -f "$here/node_modules/playwright-core/package.json" ]] ||
  missing "playwright-core not installed in tests/web (tools/setup.sh --test runs npm ci there)"

mkdir -p "$2"
exec node "$here/dashboard.test.mjs" "$@"
