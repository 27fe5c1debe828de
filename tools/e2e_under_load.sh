#!/usr/bin/env bash
# The end-to-end tests (CTest label e2e: legikd, NatNet, recording, WebSocket faults, dashboard)
# with HOGS busy processes beside them, PASSES times in a row; fails at the first failing pass.
# Proof that the suite holds on a busy machine. Every hog is ended when the script exits, and
# bounded by its own timeout should the script be killed.
# Usage: tools/e2e_under_load.sh [--passes N] [--hogs N] [--preset dev|asan]   (defaults 3, 2, dev)
set -euo pipefail
cd "$(dirname "$0")/.."
passes=3
hogs=2
preset=dev
while (($#)); do
  case "$1" in
    --passes) passes="${2:-}"; shift 2 ;;
    --hogs) hogs="${2:-}"; shift 2 ;;
    --preset) preset="${2:-}"; shift 2 ;;
    *) echo "e2e_under_load: unknown argument '$1' (expected --passes N, --hogs N, --preset NAME)" >&2; exit 2 ;;
  esac
done
for n in "$passes" "$hogs"; do
  [[ "$n" =~ ^[0-9]+$ ]] || { echo "e2e_under_load: '$n' is not a count" >&2; exit 2; }
done
[[ -d "build/$preset" ]] || { echo "e2e_under_load: build/$preset not built (cmake --build --preset $preset)" >&2; exit 2; }

pids=()
stop_hogs() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
trap stop_hogs EXIT
for _ in $(seq 1 "$hogs"); do
  timeout 7200 sh -c 'while :; do :; done' &
  pids+=($!)
done
echo "e2e_under_load: $hogs busy processes started (${pids[*]})"

asan_env=()
if [[ "$preset" == asan ]]; then
  ulimit -s unlimited
  asan_env=(env "ASAN_OPTIONS=detect_leaks=1:halt_on_error=1" "UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1")
fi
for pass in $(seq 1 "$passes"); do
  t0=$(date +%s)
  echo "== e2e_under_load: pass $pass of $passes (load $(cut -d' ' -f1-3 /proc/loadavg))"
  if ! "${asan_env[@]}" ctest --preset "$preset" -L e2e -j "$(nproc)" --output-on-failure; then
    echo "e2e_under_load: pass $pass FAILED after $(($(date +%s) - t0)) s"
    exit 1
  fi
  echo "e2e_under_load: pass $pass passed in $(($(date +%s) - t0)) s (load $(cut -d' ' -f1-3 /proc/loadavg))"
done
echo "e2e_under_load: $passes of $passes passes green with $hogs busy processes"
