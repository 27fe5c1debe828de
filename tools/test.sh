#!/usr/bin/env bash
# Quick start 2: install what is missing, build, and run the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
# Let ccache reuse objects across checkouts of this tree (CI builds a fresh clone elsewhere).
export CCACHE_BASEDIR="$PWD" CCACHE_NOHASHDIR=1
tools/setup.sh --test
cmake --preset dev >/dev/null
cmake --build --preset dev
# A bounded libFuzzer run of every target, one after the other (LEGIK_FUZZ_SECONDS each, default 60).
tools/fuzz.sh
ctest --preset dev -j "$(nproc)" "$@"
