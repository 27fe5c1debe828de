#!/bin/sh
# Wall time of `legik inspect --json` on one file: N runs, prints mean and max in ms.
#   tests/bench/inspect_walltime.sh build/release/tools/legik FILE [N]
set -eu
legik=$1
file=$2
runs=${3:-20}
"$legik" inspect "$file" --json >/dev/null  # warm the page cache
i=0
total=0
max=0
while [ "$i" -lt "$runs" ]; do
  start=$(date +%s%N)
  "$legik" inspect "$file" --json >/dev/null
  end=$(date +%s%N)
  ms=$(( (end - start) / 1000000 ))
  total=$((total + ms))
  [ "$ms" -gt "$max" ] && max=$ms
  i=$((i + 1))
done
echo "legik inspect --json $(basename "$file"): mean $((total / runs)) ms, max $max ms over $runs runs"
