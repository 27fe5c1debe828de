#!/usr/bin/env bash
# Quick start 1: install what is missing, build, and run the main job on the bundled sample trial:
# `legik solve` with the pose prior, writing the solved C3D, the CSVs, summary.json and a report.
set -euo pipefail
cd "$(dirname "$0")/.."
# Let ccache reuse objects across checkouts of this tree (CI builds a fresh clone elsewhere).
export CCACHE_BASEDIR="$PWD" CCACHE_NOHASHDIR=1
tools/setup.sh
cmake --preset dev >/dev/null
cmake --build --preset dev
sample=build/dev/sample/synthetic_walk.c3d
out=build/dev/demo
mkdir -p "$out"
echo
echo "== legik solve $sample (thesis model, prior variant, fabrik)"
build/dev/tools/legik solve "$sample" "$out/synthetic_walk_solved.c3d" --variant prior \
  --algorithm fabrik --results "$out/result" --report "$out/report.html"
echo
echo "solved C3D: $out/synthetic_walk_solved.c3d"
echo "CSV + JSON: $out/result/{distances,delta,summary}.csv, $out/result/summary.json"
echo "report:     $out/report.html"
