#!/usr/bin/env bash
# Installs the dependencies (Debian packages), builds everything and runs every test with ctest.
#   deploy/run_tests.sh            build dir: build/ci (override with TORO_BUILD_DIR)
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${TORO_BUILD_DIR:-$repo/build/ci}"
jobs="${TORO_JOBS:-$(nproc)}"

"$repo/deploy/install_deps.sh"
# A crashed Fast DDS process leaves shared-memory segments behind; clear the stale ones first.
if command -v fastdds >/dev/null 2>&1; then fastdds shm clean >/dev/null 2>&1 || true; fi

cmake -S "$repo" -B "$build" -DCMAKE_BUILD_TYPE=Release -DTORO_BUILD_TESTS=ON -DTORO_BUILD_BENCHMARKS=ON \
  -DTORO_SKIP_DIRS=""
cmake --build "$build" -j "$jobs"
# The naming convention (README Contributing), clang-tidy over the project's sources.
bash "$repo/deploy/check_naming.sh" "$build" "$jobs"
cd "$build"
# Unit tests in parallel; the multi-process tests are marked RUN_SERIAL and run alone. A failed test is
# run once more: the multi-process CAN tests still have a rare start-up stall on 2-core machines (see
# hw_bridge/README.md); a test that is really broken fails both times.
ctest --output-on-failure --timeout 600 -j "$jobs" --repeat until-pass:2
# The libFuzzer target of CAN / CANopen frame decoding (hw_bridge/canopen/fuzz), bounded: its own clang
# build of the two CAN libraries, then TORO_FUZZ_SECONDS (60) over a copy of the seed corpus. A crash,
# leak or sanitizer report fails the run (libFuzzer exits non-zero and writes the input that did it).
TORO_FUZZ_BUILD_DIR="$build-fuzz" bash "$repo/hw_bridge/canopen/run_fuzz.sh" "${TORO_FUZZ_SECONDS:-60}" -verbosity=0
