#!/usr/bin/env bash
# The main job: installs, builds and runs the stack once through the deploy launcher, leaving a run folder
# (logs of every process, health reports, launch.json, recording/*.csv, summary.json, plots/) under runs/.
# Until the stand-up issue replaces it, the demo is standing and being pushed: the robot stands in Bullet
# under the whole controller chain for 10 s and takes four 0.1 s pushes on the pelvis (100 N +x at 2 s,
# -x at 4 s, +y at 6 s, -y at 8 s; TORO_DEMO_PUSH overrides, "none" for no push).
#   deploy/run_demo.sh [extra toro_launch flags, e.g. --mode realtime --ticks 20000]
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${TORO_BUILD_DIR:-$repo/build/release}"
"$repo/deploy/install_deps.sh"
cmake -S "$repo" -B "$build" -DCMAKE_BUILD_TYPE=Release -DTORO_BUILD_TESTS=OFF -DTORO_BUILD_BENCHMARKS=OFF
cmake --build "$build" -j "$(nproc)"
run_dir="${TORO_RUN_DIR:-$repo/runs/$(date -u +%Y%m%dT%H%M%SZ)_demo}"
status=0
"$build/bin/toro_launch" --profile "$repo/deploy/profiles/toro.yaml" --bin-dir "$build/bin" \
  --run-dir "$run_dir" --ticks "${TORO_DEMO_TICKS:-10000}" \
  --set "push=${TORO_DEMO_PUSH:-2:100,0,0:0.1;4:-100,0,0:0.1;6:0,100,0:0.1;8:0,-100,0:0.1}" "$@" || status=$?
# The report is written even when the run failed: what was recorded is never thrown away.
"$build/bin/toro_report" "$run_dir" || true
echo "run folder: $run_dir (launcher exit $status)"
exit "$status"
