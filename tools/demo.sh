#!/usr/bin/env bash
# Quick start 1: install what is missing, build, and run the main job on the bundled sample trial.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh
cmake --preset dev >/dev/null
cmake --build --preset dev
sample=build/dev/sample/synthetic_walk.c3d
echo
echo "== legik inspect $sample"
build/dev/tools/legik inspect "$sample"
