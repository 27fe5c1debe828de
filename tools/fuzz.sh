#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) and runs each for SECONDS (default 60),
# one after the other, seeded from ../shared/data, config/examples and tests/fuzz/seeds. Exits
# non-zero on the first finding (the input is kept as build/fuzz/<target>-crash-*).
# Usage: tools/fuzz.sh [SECONDS] [TARGET...]   (default: every target)
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-${LEGIK_FUZZ_SECONDS:-60}}"
shift $(($# > 0 ? 1 : 0))
all=(fuzz_natnet_parser fuzz_c3d_reader fuzz_trc_reader fuzz_config fuzz_client_messages)
if (($#)); then targets=("$@"); else targets=("${all[@]}"); fi
data="${LEGIK_TEST_DATA:-../shared/data}"
build=build/fuzz
if ! [[ "$seconds" =~ ^[0-9]+$ ]] || ((seconds < 1)); then
  echo "fuzz: SECONDS must be a positive integer, got '$seconds'" >&2
  exit 2
fi
if [[ ! -d "$data" && "${LEGIK_REQUIRE_TEST_DATA:-0}" == "1" ]]; then
  echo "fuzz: shared data not found at $data and LEGIK_REQUIRE_TEST_DATA=1" >&2
  exit 1
fi

for t in "${targets[@]}"; do
  [[ " ${all[*]} " == *" $t "* ]] || { echo "fuzz: unknown target $t (expected one of: ${all[*]})" >&2; exit 2; }
done

cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
      -DLEGIK_BUILD_FUZZERS=ON -DLEGIK_BUILD_TESTS=OFF >/dev/null
cmake --build "$build" --target "${targets[@]}"

corpus() {  # corpus NAME: a fresh corpus folder
  local dir="$build/corpus/$1"
  rm -rf "$dir" && mkdir -p "$dir"
  echo "$dir"
}

shared_files() {  # shared_files DIR PATTERN...: copies of the shared files matching the find test
  local dir="$1"; shift
  [[ -d "$data" ]] && find "$data" -type f \( "$@" \) -size -200k -exec cp {} "$dir/" \; 2>/dev/null
  return 0
}

shared_heads() {  # shared_heads DIR NAME LINES: the first LINES lines of each shared text file NAME
  local dir="$1" f  # (the TRC files are all over 200 KiB; their heads are valid, shorter TRC files)
  [[ -d "$data" ]] || return 0
  while IFS= read -r -d '' f; do
    head -n "$3" "$f" >"$dir/$(basename "$f").head"
  done < <(find "$data" -type f -name "$2" -print0)
}

# Real marker labels from the shared reference listings, as chain configs and subscribe requests.
label_seeds() {  # label_seeds DIR config|subscribe
  [[ -d "$data" ]] || return 0
  find "$data" -name reference.jsonl -exec cat {} + | python3 -c '
import json, os, sys
out, kind = sys.argv[1], sys.argv[2]
for n, line in enumerate(sys.stdin):
    labels = json.loads(line).get("labels") or []
    if n >= 40 or len(labels) < 8:
        continue
    if kind == "config":
        msg = {"model": "thesis", "chains": {"left": {"joints": labels[0:4]},
                                             "right": {"joints": labels[4:8]}}}
    else:
        msg = {"op": "subscribe", "joints": labels[0:8], "chains": ["left"], "rate_hz": 60}
    with open(os.path.join(out, f"labels-{n}.json"), "w") as f:
        json.dump(msg, f)
' "$1" "$2"
}

seed() {  # seed TARGET: prints the corpus folder of TARGET, filled with its seeds
  local dir
  case "$1" in
    fuzz_natnet_parser) dir=$(corpus natnet); shared_files "$dir" -name '*.bin' ;;
    fuzz_c3d_reader) dir=$(corpus c3d); shared_files "$dir" -iname '*.c3d' ;;
    fuzz_trc_reader) dir=$(corpus trc); shared_files "$dir" -name '*.trc'; shared_heads "$dir" '*.trc' 12 ;;
    fuzz_config)
      dir=$(corpus config)
      cp config/examples/*.json "$dir/"
      label_seeds "$dir" config ;;
    fuzz_client_messages)
      dir=$(corpus client_messages)
      cp tests/fuzz/seeds/client_messages/* "$dir/"
      label_seeds "$dir" subscribe ;;
  esac
  echo "$dir"
}

options() {  # options TARGET: max_len and dictionary
  case "$1" in
    fuzz_c3d_reader) echo "-max_len=262144" ;;
    fuzz_config) echo "-max_len=16384 -dict=tests/fuzz/config.dict" ;;
    fuzz_client_messages) echo "-max_len=4096 -dict=tests/fuzz/client_messages.dict" ;;
    *) echo "-max_len=65536" ;;
  esac
}

run() {  # run TARGET
  local dir
  dir=$(seed "$1")
  echo "== $1 for ${seconds}s ($(find "$dir" -type f | wc -l) seeds)"
  # shellcheck disable=SC2046
  "$build/tests/fuzz/$1" -max_total_time="$seconds" $(options "$1") -print_final_stats=1 \
      -rss_limit_mb=2048 -timeout=10 -artifact_prefix="$build/$1-" "$dir" 2>&1 |
    grep -E '^(#[0-9]+.*DONE|stat::number_of_executed_units|stat::average_exec_per_sec|==[0-9]+==ERROR|SUMMARY)' || true
  return "${PIPESTATUS[0]}"
}

for t in "${targets[@]}"; do run "$t"; done
echo "fuzz: no findings"
