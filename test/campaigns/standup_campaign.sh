#!/usr/bin/env bash
# Stand-up campaign: the stand-up through the real processes in lockstep over a grid of start CoM offsets,
# simulated-robot mass/CoM errors, ground friction, sensor noise and switch modes (not part of CI: about
# 15 s of wall time per 6 s run). Grid format and outputs: test/campaigns/README.md.
#
#   test/campaigns/standup_campaign.sh [-j JOBS] [--domain BASE] [--build BUILD_DIR] GRID_FILE [OUT_DIR]
#
# JOBS runs in parallel (default 2, or $TORO_CAMPAIGN_JOBS), job slot s on DDS domain BASE + s (default
# 160, or $TORO_CAMPAIGN_DOMAIN); BUILD_DIR default build/release (or $TORO_BUILD_DIR); OUT_DIR default
# runs/<UTC time>_standup_campaign. Per run: OUT_DIR/runs/<NNN_name>/ (the launcher's run folder, with the
# planner config copy when the switch mode is set, launcher_exit, summary.json and plots/ from toro_report
# and deploy/report/standup_report.py). Then OUT_DIR/campaign.csv and OUT_DIR/success_map.png.
# Exit code: 0 when every run was launched and reported (whether it stood up or not is in the CSV), 1 when
# a run could not be launched or reported, 2 on bad input.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
py=/usr/bin/python3  # Debian's, with numpy and matplotlib (the PATH python3 may be another)
helper="$repo/test/campaigns/standup_campaign.py"
njobs="${TORO_CAMPAIGN_JOBS:-2}"
domain_base="${TORO_CAMPAIGN_DOMAIN:-160}"
build="${TORO_BUILD_DIR:-$repo/build/release}"

usage() { sed -n '5p' "$0" | sed 's/^# *//' >&2; exit 2; }
args=()
while (( $# )); do
  case "$1" in
    -j) njobs="${2:-}"; shift 2 || usage ;;
    --domain) domain_base="${2:-}"; shift 2 || usage ;;
    --build) build="${2:-}"; shift 2 || usage ;;
    -h|--help) usage ;;
    -*) echo "standup_campaign: unknown option $1" >&2; usage ;;
    *) args+=("$1"); shift ;;
  esac
done
(( ${#args[@]} >= 1 && ${#args[@]} <= 2 )) || usage
grid="${args[0]}"
out="${args[1]:-$repo/runs/$(date -u +%Y%m%dT%H%M%SZ)_standup_campaign}"
if ! [[ "$njobs" =~ ^[0-9]+$ ]] || (( njobs < 1 || njobs > 16 )); then
  echo "standup_campaign: -j $njobs: expected 1..16" >&2; exit 2
fi
if ! [[ "$domain_base" =~ ^[0-9]+$ ]] || (( domain_base + njobs - 1 > 232 )); then
  echo "standup_campaign: --domain $domain_base: BASE + JOBS - 1 must be a DDS domain <= 232" >&2; exit 2
fi
[[ -f "$grid" ]] || { echo "standup_campaign: grid file $grid not found" >&2; exit 2; }
bin="$build/bin"
for exe in toro_launch toro_report sim_bridge state_estimator dcm_planner cam_optimizer wbc; do
  [[ -x "$bin/$exe" ]] || { echo "standup_campaign: $bin/$exe missing (build first)" >&2; exit 2; }
done
[[ -x "$py" ]] || { echo "standup_campaign: $py missing (deploy/install_deps.sh)" >&2; exit 2; }

mkdir -p "$out/runs"
out="$(cd "$out" && pwd)"
cp "$grid" "$out/"
n=$("$py" "$helper" plan "$grid" "$out/plan.tsv") || exit 2
echo "standup_campaign: $n runs, $njobs in parallel (domains $domain_base..$((domain_base + njobs - 1))), out $out"

# run_one DOMAIN INDEX NAME SCENARIO START_COM_DX MASS_SCALE COM_OFFSET FRICTION SENSOR_NOISE SWITCH_MODE TICKS
run_one() {
  local domain="$1" index="$2" name="$3" scenario="$4" dx="$5" mass="$6" com="$7" mu="$8" noise="$9"
  local mode="${10}" ticks="${11}" run="$out/runs/$3" planner_args=() status=0
  rm -rf "$run"
  mkdir -p "$run"
  if [[ "$mode" != config ]]; then
    local src="$repo/services/dcm_planner/config/$scenario.yaml"
    "$py" "$helper" planner-config "$src" "$mode" "$run/dcm_planner_$mode.yaml" > "$run/campaign.log" 2>&1 ||
      { echo 2 > "$run/launcher_exit"; echo "[$index] $name: planner config: $(cat "$run/campaign.log")"; return 0; }
    planner_args=(--set "planner_config=$run/dcm_planner_$mode.yaml")
  fi
  "$bin/toro_launch" --profile "$repo/deploy/profiles/toro.yaml" --bin-dir "$bin" --run-dir "$run" \
    --domain "$domain" --mode lockstep --ticks "$ticks" --scenario "$scenario" --set standup_start=config \
    --set "start_com_dx=$dx" --set "mass_scale=$mass" --set "com_offset=$com" --set "friction=$mu" \
    --set "sensor_noise=$noise" "${planner_args[@]}" > /dev/null 2>> "$run/campaign.log" || status=$?
  echo "$status" > "$run/launcher_exit"
  "$bin/toro_report" "$run" >> "$run/campaign.log" 2>&1 || echo "toro_report failed" >> "$run/campaign.log"
  "$py" "$repo/deploy/report/standup_report.py" "$run" --verdict >> "$run/campaign.log" 2>&1 || true
  local verdict
  verdict=$(grep '^VERDICT' "$run/campaign.log" | tail -1 || true)
  echo "[$index] $name: launcher exit $status; ${verdict:-no verdict (see $run/campaign.log)}"
}

# A fixed pool of job slots, each with its own DDS domain, so two runs at once never share a domain.
declare -a slot_pid=()
# shellcheck disable=SC2317  # invoked by the trap
cleanup() {
  trap - INT TERM
  # Stop the launchers of the runs in progress (each stops its processes in order); by pid, from the
  # pid files the launcher writes into its run folder.
  local f
  for f in "$out"/runs/*/pids/toro_launch.pid; do
    if [[ -f "$f" ]]; then kill -INT "$(cat "$f")" 2> /dev/null || true; fi
  done
  wait || true
  echo "standup_campaign: interrupted" >&2
  exit 130
}
trap cleanup INT TERM
slot=0
take_free_slot() {  # sets slot to a slot whose run has ended, waiting for one if needed
  local s running
  while true; do
    running=" $(jobs -rp | tr '\n' ' ') "
    for ((s = 0; s < njobs; ++s)); do
      if [[ -z "${slot_pid[$s]:-}" || "$running" != *" ${slot_pid[$s]} "* ]]; then
        slot=$s
        return
      fi
    done
    wait -n 2> /dev/null || true
  done
}
started=$(date +%s)
while IFS=$'\t' read -r index name scenario dx mass com mu noise mode ticks; do
  [[ "$index" == index ]] && continue  # header
  take_free_slot
  run_one "$((domain_base + slot))" "$index" "$name" "$scenario" "$dx" "$mass" "$com" "$mu" "$noise" "$mode" \
    "$ticks" < /dev/null &
  slot_pid[slot]=$!
done < "$out/plan.tsv"
wait
trap - INT TERM
echo "standup_campaign: $n runs in $(( $(date +%s) - started )) s"

"$py" "$helper" collect "$out"
status=0
while IFS=$'\t' read -r index name _; do
  [[ "$index" == index ]] && continue
  [[ "$(cat "$out/runs/$name/launcher_exit" 2> /dev/null)" == 0 && -f "$out/runs/$name/summary.json" ]] ||
    { echo "standup_campaign: run $name was not launched or reported cleanly" >&2; status=1; }
done < "$out/plan.tsv"
exit "$status"
