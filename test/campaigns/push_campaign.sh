#!/usr/bin/env bash
# Largest 0.1 s pelvis push the standing robot survives, per direction (+x, -x, +y, -y), through the real
# processes in lockstep (not part of CI: about 20 runs of 5 s simulated time).
#
#   test/campaigns/push_campaign.sh [BUILD_DIR] [OUT_DIR]
#
# A run survives when toro_report says the robot did not fall, the bridge never entered safe mode, the
# soles never left the ground (the push recording's contact flags) and the CoM is back within 1 cm of its
# target at the end. Bisection between the last force survived and the first that was not, to 10 N, from
# [100, 800] N. Prints one line per direction and writes OUT_DIR/push_campaign.json.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${1:-$repo/build/dev}"
out="${2:-$repo/runs/$(date -u +%Y%m%dT%H%M%SZ)_push_campaign}"
mkdir -p "$out"
bin="$build/bin"
for exe in toro_launch toro_report sim_bridge wbc; do
  [[ -x "$bin/$exe" ]] || { echo "push_campaign: $bin/$exe missing (build first)" >&2; exit 2; }
done

# survives DIR_NAME FX FY -> exit 0 when the robot stayed up
survives() {
  local name="$1" fx="$2" fy="$3" run="$out/$1_$2_$3"
  rm -rf "$run"
  "$bin/toro_launch" --profile "$repo/deploy/profiles/toro.yaml" --bin-dir "$bin" --run-dir "$run" \
    --domain "${TORO_CAMPAIGN_DOMAIN:-150}" --ticks 5000 --scenario stand \
    --set "push=1:${fx},${fy},0:0.1" > "$run.launcher.log" 2>&1 || return 1
  "$bin/toro_report" "$run" > /dev/null 2>&1 || return 1
  local s="$run/summary.json"
  grep -q '"fell": false' "$s" || return 1
  grep -q '"safe_mode_ticks": 0,' "$s" || return 1
  # soles on the ground after landing, in every row (columns by header name)
  awk -F, 'NR==1 { for (i = 1; i <= NF; ++i) c[$i] = i; next }
           { both = ($c["r_sole_contact"] != 0 && $c["l_sole_contact"] != 0); if (both) landed = 1;
             if (landed && !both) lost = 1 }
           END { exit lost ? 1 : 0 }' "$run/recording/bridge.csv" || return 1
  local final
  final=$(sed -n 's/.*"com_error_final_m": \([-0-9.e+]*\).*/\1/p' "$s")
  [[ -n "$final" ]] && awk -v e="$final" 'BEGIN { exit (e < 0.01) ? 0 : 1 }'
}

echo "{" > "$out/push_campaign.json"
first=1
for dir in "+x 1 0" "-x -1 0" "+y 0 1" "-y 0 -1"; do
  read -r name ux uy <<< "$dir"
  lo=0 hi=800 f=100
  # grow from 100 N until a push is not survived (or the bound), then bisect
  while (( f <= hi )); do
    if survives "$name" $((ux * f)) $((uy * f)); then lo=$f; f=$((f * 2)); else hi=$f; break; fi
  done
  bounded=0
  (( f > 800 )) && { hi=$lo; bounded=1; }
  while (( hi - lo > 10 )); do
    mid=$(((lo + hi) / 2))
    if survives "$name" $((ux * mid)) $((uy * mid)); then lo=$mid; else hi=$mid; fi
  done
  if (( bounded )); then
    echo "push $name: survives ${lo} N, the campaign's upper bound (0.1 s on the pelvis)"
  else
    echo "push $name: survives ${lo} N, fails at ${hi} N (0.1 s on the pelvis)"
  fi
  [[ $first == 1 ]] || echo "," >> "$out/push_campaign.json"
  first=0
  printf '  "%s": {"survived_n": %d, "failed_n": %d}' "$name" "$lo" "$hi" >> "$out/push_campaign.json"
done
printf '\n}\n' >> "$out/push_campaign.json"
echo "push_campaign: $out/push_campaign.json"
