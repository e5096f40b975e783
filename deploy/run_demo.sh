#!/usr/bin/env bash
# The main job: installs, builds and runs the stack once through the deploy launcher, leaving a run folder
# (logs of every process, health reports, launch.json, recording/*.csv, summary.json, plots/) under runs/,
# and ends with a one-line verdict.
# The demo is the wall stand-up (Zambella et al. §IV-B1): leaning on a wall with both hands, the stand-up
# commanded at 0.1 s, push, 3D-DCM switch, rise, 6 s in all, lockstep in Bullet. TORO_DEMO picks another:
#   TORO_DEMO=wall | chair | hardware_like   the stand-ups (default wall)
#   TORO_DEMO=stand                          standing 10 s, pushed on the pelvis by 100 N for 0.1 s at 2, 4,
#                                            6, 8 s in +x, -x, +y, -y (TORO_DEMO_PUSH overrides, "none")
#   deploy/run_demo.sh [extra toro_launch flags, e.g. --mode realtime --ticks 20000]
# TORO_DEMO_BRIDGE=can runs the demo on the CAN path instead: hw_bridge on the robot's five CAN FD buses
# (user-space buses here) and the drive emulator playing the drives and sensors on the same Bullet world;
# realtime (hardware cannot be stepped), no pushes (the emulator has none), and with the supervision
# relaxed for a machine that cannot run all of it in real time
# (hw_bridge/canopen/config/toro_buses_emulated.yaml, a 200 ms DDS deadline, a 100-tick watchdog).
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${TORO_BUILD_DIR:-$repo/build/release}"
"$repo/deploy/install_deps.sh"
cmake -S "$repo" -B "$build" -DCMAKE_BUILD_TYPE=Release -DTORO_BUILD_TESTS=OFF -DTORO_BUILD_BENCHMARKS=OFF
cmake --build "$build" -j "$(nproc)"
demo="${TORO_DEMO:-wall}"
case "$demo" in
  wall|chair|hardware_like) ticks_default=6000 ;;
  stand) ticks_default=10000 ;;
  *) echo "run_demo: TORO_DEMO='$demo' is not one of wall, chair, hardware_like, stand" >&2; exit 2 ;;
esac
run_dir="${TORO_RUN_DIR:-$repo/runs/$(date -u +%Y%m%dT%H%M%SZ)_demo_$demo}"
status=0
bridge_args=(--scenario "$demo")
if [[ "$demo" == stand ]]; then
  bridge_args+=(--set "push=${TORO_DEMO_PUSH:-2:100,0,0:0.1;4:-100,0,0:0.1;6:0,100,0:0.1;8:0,-100,0:0.1}")
fi
if [[ "${TORO_DEMO_BRIDGE:-sim}" == can ]]; then
  mkdir -p "$run_dir"
  qos="$run_dir/qos_relaxed.xml"  # the shipped profiles with the 10 ms realtime deadlines at 200 ms
  sed 's#<deadline><period><sec>0</sec><nanosec>10000000</nanosec></period></deadline>#<deadline><period><sec>0</sec><nanosec>200000000</nanosec></period></deadline>#g' \
    "$repo/deploy/qos/toro_qos.xml" > "$qos"
  bridge_args=(--scenario "$demo" --bridge can --mode realtime
               --set "bus_file=$repo/hw_bridge/canopen/config/toro_buses_emulated.yaml"
               --set realtime_max_lag=100 --set "qos_file=$qos")
fi
"$build/bin/toro_launch" --profile "$repo/deploy/profiles/toro.yaml" --bin-dir "$build/bin" \
  --run-dir "$run_dir" --ticks "${TORO_DEMO_TICKS:-$ticks_default}" "${bridge_args[@]}" "$@" || status=$?
# The report is written even when the run failed: what was recorded is never thrown away.
"$build/bin/toro_report" "$run_dir" || true
echo "run folder: $run_dir (launcher exit $status)"
if [[ "$demo" == stand ]]; then
  if grep -q '"fell": false' "$run_dir/summary.json" 2>/dev/null && [[ $status -eq 0 ]]; then
    echo "VERDICT: STOOD — standing demo, the robot did not fall (summary.json)"
  else
    echo "VERDICT: FAILED — standing demo (launcher exit $status, see $run_dir/summary.json)"; status=1
  fi
else
  # The stand-up block of summary.json and the figures (plots/fig*.png); the last line is the verdict.
  /usr/bin/python3 "$repo/deploy/report/standup_report.py" "$run_dir" --verdict || status=1
fi
exit "$status"
