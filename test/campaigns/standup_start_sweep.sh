#!/usr/bin/env bash
# How a stand-up depends on when it is commanded in its hold: for each start time (s of sim time) runs the
# scenario's lockstep stand-up test (StandUpLockstep.WallLeanWithBothHands by default; every check of the
# integration test, on the simulator's ground truth) with the stand-up commanded then, and prints the test's figures (sole slip
# and where, time to upright and still) and whether it passed.
#   [TORO_SWEEP_SCENARIO=wall|chair|hardware_like] test/campaigns/standup_start_sweep.sh [BUILD_DIR] [START_S ...]
# Default: the wall, build/release, 12 start times from 0.3 to 3.6 s. ~15-30 s per run. Exit 1 if any run
# failed.
set -uo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${1:-$repo/build/release}"; shift $(($# < 1 ? $# : 1))
starts=("$@"); [ ${#starts[@]} -gt 0 ] || starts=(0.3 0.6 0.9 1.2 1.5 1.8 2.1 2.401 2.434 2.7 3.0 3.6)
test_bin="$build/bin/integration_standup_test"
scenario="${TORO_SWEEP_SCENARIO:-wall}"
case "$scenario" in
  wall) test_name=StandUpLockstep.WallLeanWithBothHands ;;
  chair) test_name=StandUpLockstep.ChairWithHandsOnTheArmrests ;;
  hardware_like) test_name=StandUpLockstep.HardwareLikeWithFiftyNewtonHands ;;
  *) echo "standup_start_sweep: TORO_SWEEP_SCENARIO '$scenario' is not wall, chair or hardware_like" >&2; exit 2 ;;
esac
[ -x "$test_bin" ] || { echo "standup_start_sweep: no $test_bin (build integration_standup_test)" >&2; exit 2; }
failed=0
for t in "${starts[@]}"; do
  fastdds shm clean > /dev/null 2>&1 || true
  out=$(TORO_STANDUP_START_S="$t" "$test_bin" --gtest_filter="$test_name" 2>&1)
  rc=$?
  line=$(grep -m1 "^$scenario lockstep:" <<< "$out")
  slip=$(grep -oE 'sole slip [0-9.]+ mm \(at [0-9.]+ s\)' <<< "$line")
  upright=$(grep -oE 'upright and still from [0-9.-]+ s \([0-9.-]+ s after the command\)' <<< "$line")
  if [ "$rc" -eq 0 ]; then verdict=passed; else verdict=FAILED; failed=$((failed + 1)); fi
  echo "start $t s: $verdict; ${slip:-no figures}; ${upright:-never upright and still}"
done
echo "standup_start_sweep: $failed of ${#starts[@]} failed"
[ "$failed" -eq 0 ]
