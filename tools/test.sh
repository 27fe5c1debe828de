#!/usr/bin/env bash
# Quick start 2: install what is missing, build, and run the whole test suite. Prints the wall
# time of each stage at the end (also when a stage fails), then one closing line with the test
# counts of both CTest stages.
set -euo pipefail
cd "$(dirname "$0")/.."
# Let ccache reuse objects across checkouts of this tree (CI builds a fresh clone elsewhere).
export CCACHE_BASEDIR="$PWD" CCACHE_NOHASHDIR=1

stage_names=()
stage_seconds=()
current=""
started=0
logs="$(mktemp -d)"
run_start=$(date +%s)

begin() {  # begin NAME: starts timing a stage
  current="$1"
  started=$(date +%s)
  echo "== legik test: $current"
}

end() {
  stage_names+=("$current")
  stage_seconds+=($(($(date +%s) - started)))
  current=""
}

counts() {  # counts LOG: "passed failed" from a CTest summary line, or "0 0"
  local line total failed
  line="$(grep -E '^[0-9]+% tests passed, [0-9]+ tests? failed out of [0-9]+' "$1" | tail -1 || true)"
  if [[ -z "$line" ]]; then echo "0 0"; return; fi
  failed="$(sed -E 's/.* ([0-9]+) tests? failed out of.*/\1/' <<<"$line")"
  total="$(sed -E 's/.* out of ([0-9]+).*/\1/' <<<"$line")"
  echo "$((total - failed)) $failed"
}

summary() {
  local rc=$?
  if [[ -n "$current" ]]; then end; stage_names[-1]+=" (failed)"; fi
  echo
  echo "== legik test: wall time per stage"
  for i in "${!stage_names[@]}"; do
    printf '   %-24s %5d s\n' "${stage_names[$i]}" "${stage_seconds[$i]}"
  done
  printf '   %-24s %5d s\n' "total" $(($(date +%s) - run_start))
  local passed=0 failed=0 p f
  for log in "$logs"/ctest-*.log; do
    [[ -f "$log" ]] || continue
    read -r p f < <(counts "$log")
    passed=$((passed + p))
    failed=$((failed + f))
  done
  rm -rf "$logs"
  if ((rc != 0 && failed == 0)); then failed=1; fi  # a stage other than CTest failed
  echo "legik: $passed passed, $failed failed"
  exit "$rc"
}
trap summary EXIT

begin "setup"
tools/setup.sh --test
end

begin "build (dev)"
cmake --preset dev >/dev/null
cmake --build --preset dev
end

# A bounded libFuzzer run of every target, one after the other (LEGIK_FUZZ_SECONDS each, default 60).
begin "fuzz"
tools/fuzz.sh
end

begin "ctest (dev)"
ctest --preset dev -j "$(nproc)" "$@" 2>&1 | tee "$logs/ctest-dev.log"
end

# The whole suite again under AddressSanitizer + UndefinedBehaviorSanitizer: any report fails
# the test that triggered it (the e2e tests run the asan legikd/legik of build/asan).
begin "build (asan)"
cmake --preset asan >/dev/null
cmake --build --preset asan
end

# libstdc++'s std::regex recurses per character: -O0 + ASan frames overflow the default 8 MiB
# stack on the report test's large HTML, so the sanitizer stage runs with an unlimited stack.
begin "ctest (asan)"
ulimit -s unlimited
ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:check_initialization_order=1:strict_init_order=1" \
UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1" \
  ctest --preset asan -j "$(nproc)" "$@" 2>&1 | tee "$logs/ctest-asan.log"
end
