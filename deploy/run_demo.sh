#!/usr/bin/env bash
# The main job: installs, builds and runs the stack once through the deploy launcher, leaving a run folder
# (logs of every process, health reports, launch.json, recording/*.csv, summary.json, plots/) under runs/.
# Until the stand-up issue replaces it, the demo is standing and being pushed: the robot stands in Bullet
# under the whole controller chain for 10 s and takes four 0.1 s pushes on the pelvis (100 N +x at 2 s,
# -x at 4 s, +y at 6 s, -y at 8 s; TORO_DEMO_PUSH overrides, "none" for no push).
#   deploy/run_demo.sh [extra toro_launch flags, e.g. --mode realtime --ticks 20000]
# TORO_DEMO_BRIDGE=can runs the same standing demo on the CAN path instead: hw_bridge on the robot's
# five CAN FD buses (user-space buses here) and the drive emulator playing the drives and sensors on
# the same Bullet world; realtime (hardware cannot be stepped), no pushes (the emulator has none), and
# with the supervision relaxed for a machine that cannot run all of it in real time
# (hw_bridge/canopen/config/toro_buses_emulated.yaml, a 200 ms DDS deadline, a 100-tick watchdog).
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${TORO_BUILD_DIR:-$repo/build/release}"
"$repo/deploy/install_deps.sh"
cmake -S "$repo" -B "$build" -DCMAKE_BUILD_TYPE=Release -DTORO_BUILD_TESTS=OFF -DTORO_BUILD_BENCHMARKS=OFF
cmake --build "$build" -j "$(nproc)"
run_dir="${TORO_RUN_DIR:-$repo/runs/$(date -u +%Y%m%dT%H%M%SZ)_demo}"
status=0
bridge_args=(--set "push=${TORO_DEMO_PUSH:-2:100,0,0:0.1;4:-100,0,0:0.1;6:0,100,0:0.1;8:0,-100,0:0.1}")
if [[ "${TORO_DEMO_BRIDGE:-sim}" == can ]]; then
  mkdir -p "$run_dir"
  qos="$run_dir/qos_relaxed.xml"  # the shipped profiles with the 10 ms realtime deadlines at 200 ms
  sed 's#<deadline><period><sec>0</sec><nanosec>10000000</nanosec></period></deadline>#<deadline><period><sec>0</sec><nanosec>200000000</nanosec></period></deadline>#g' \
    "$repo/deploy/qos/toro_qos.xml" > "$qos"
  bridge_args=(--bridge can --mode realtime --set "bus_file=$repo/hw_bridge/canopen/config/toro_buses_emulated.yaml"
               --set realtime_max_lag=100 --set "qos_file=$qos")
fi
"$build/bin/toro_launch" --profile "$repo/deploy/profiles/toro.yaml" --bin-dir "$build/bin" \
  --run-dir "$run_dir" --ticks "${TORO_DEMO_TICKS:-10000}" "${bridge_args[@]}" "$@" || status=$?
# The report is written even when the run failed: what was recorded is never thrown away.
"$build/bin/toro_report" "$run_dir" || true
echo "run folder: $run_dir (launcher exit $status)"
exit "$status"
