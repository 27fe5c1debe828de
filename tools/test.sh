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
# The whole suite again under AddressSanitizer + UndefinedBehaviorSanitizer: any report fails
# the test that triggered it (the e2e tests run the asan legikd/legik of build/asan).
cmake --preset asan >/dev/null
cmake --build --preset asan
# libstdc++'s std::regex recurses per character: -O0 + ASan frames overflow the default 8 MiB
# stack on the report test's large HTML, so the sanitizer stage runs with an unlimited stack.
ulimit -s unlimited
LEGIK_E2E_REPLAY_SPEED=2 ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:check_initialization_order=1:strict_init_order=1" \
UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1" \
  ctest --preset asan -j "$(nproc)" "$@"
