#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) and runs each for SECONDS (default 20),
# seeded from ../shared/data. Exits non-zero on the first finding. Usage: tools/fuzz.sh [SECONDS]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-${LEGIK_FUZZ_SECONDS:-20}}"
data="${LEGIK_TEST_DATA:-../shared/data}"
build=build/fuzz

cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
      -DLEGIK_BUILD_FUZZERS=ON -DLEGIK_BUILD_TESTS=OFF >/dev/null
cmake --build "$build" --target fuzz_natnet_parser fuzz_c3d_reader fuzz_trc_reader

seed_dir() {  # seed_dir NAME PATTERN...: a fresh corpus folder with copies of the shared files
  local dir="$build/corpus/$1"; shift
  rm -rf "$dir" && mkdir -p "$dir"
  if [[ -d "$data" ]]; then
    find "$data" -type f \( "$@" \) -size -200k -exec cp {} "$dir/" \; 2>/dev/null || true
  elif [[ "${LEGIK_REQUIRE_TEST_DATA:-0}" == "1" ]]; then
    echo "fuzz: shared data not found at $data and LEGIK_REQUIRE_TEST_DATA=1" >&2
    exit 1
  fi
  echo "$dir"
}

run() {  # run TARGET CORPUS MAX_LEN
  echo "== $1 for ${seconds}s"
  "$build/tests/fuzz/$1" -max_total_time="$seconds" -max_len="$3" -print_final_stats=1 \
      -rss_limit_mb=2048 -timeout=10 -artifact_prefix="$build/$1-" "$2" 2>&1 |
    grep -E '^(#[0-9]+.*DONE|stat::number_of_executed_units|stat::average_exec_per_sec|==[0-9]+==ERROR|SUMMARY)' || true
  return "${PIPESTATUS[0]}"
}

run fuzz_natnet_parser "$(seed_dir natnet -name '*.bin')" 65536
run fuzz_c3d_reader "$(seed_dir c3d -iname "*.c3d")" 262144
run fuzz_trc_reader "$(seed_dir trc -name '*.trc')" 65536
echo "fuzz: no findings"
