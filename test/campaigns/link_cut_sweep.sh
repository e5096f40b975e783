#!/usr/bin/env bash
# How the two-host stack comes back from a cut of the robot link, by the cut's length: for each length
# (ms) it runs TwoHostsTest.CuttingTheLinkPutsTheBridgeInSafeMode REPEAT times with the link down that long
# and then up for BACK_MS, and prints per run whether the controllers' commands came back and when.
#   test/campaigns/link_cut_sweep.sh [BUILD_DIR] [REPEAT] [BACK_MS] [CUT_MS ...]
# Defaults: build/release, 4 runs, 6000 ms, cuts 1000 1500 1900 2100 3000 5000. Needs root (netns); ~20 s
# per run. A run whose commands never came back shows as "never" (the test fails then: exit 1 at the end).
set -uo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${1:-$repo/build/release}"; repeat="${2:-4}"; back="${3:-6000}"; shift $(($# < 3 ? $# : 3))
cuts=("$@"); [ ${#cuts[@]} -gt 0 ] || cuts=(1000 1500 1900 2100 3000 5000)
test_bin="$build/bin/integration_two_hosts_test"
[ -x "$test_bin" ] || { echo "link_cut_sweep: no $test_bin (build the target integration_two_hosts_test)" >&2; exit 2; }
never=0
for cut in "${cuts[@]}"; do
  for ((i = 1; i <= repeat; ++i)); do
    fastdds shm clean > /dev/null 2>&1 || true
    line=$(TORO_LINK_CUT_MS="$cut" TORO_LINK_BACK_MS="$back" "$test_bin" \
      --gtest_filter='TwoHostsTest.CuttingTheLinkPutsTheBridgeInSafeMode' 2>&1 | grep '\[two hosts\] link cut')
    if [[ "$line" =~ ([0-9]+)\ with\ the\ controllers.*the\ first\ (-?[0-9]+)\ ms ]] && [ "${BASH_REMATCH[1]}" -gt 0 ]; then
      echo "cut $cut ms, run $i: commands back ${BASH_REMATCH[2]} ms after the trip (${BASH_REMATCH[1]} ticks)"
    else
      echo "cut $cut ms, run $i: never back within $back ms${line:+ ($line)}"; never=$((never + 1))
    fi
  done
done
echo "link_cut_sweep: $never run(s) where the commands never came back"
[ "$never" -eq 0 ]
