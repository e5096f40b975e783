#!/usr/bin/env bash
# Build the libFuzzer target can_frame_fuzz with clang (-fsanitize=fuzzer,address) in its own build
# dir and run it for a bounded time over a copy of the seed corpus.
#   hw_bridge/canopen/run_fuzz.sh [seconds=60] [extra libFuzzer flags...]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
secs="${1:-60}"
shift || true
build="${TORO_FUZZ_BUILD_DIR:-$repo/build-fuzz}"
cmake -S "$repo" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DTORO_BUILD_FUZZERS=ON -DTORO_BUILD_TESTS=OFF -DTORO_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$build" --target can_frame_fuzz -j2
work="$build/can_frame_fuzz_corpus"
mkdir -p "$work"
cp -n "$here"/fuzz/corpus/* "$work"/ 2>/dev/null || true
exec "$build/bin/can_frame_fuzz" "$work" -max_total_time="$secs" -max_len=4096 -print_final_stats=1 "$@"
