#!/usr/bin/env bash
# Proof that a refactor keeps lockstep runs bit-reproducible: runs the wall (3000 ticks), chair (3000) and stand
# (2000) scenarios in lockstep through toro_launch with BIN_DIR's binaries into OUT_DIR, then compares every
# recording file (but bridge_timing.csv, wall-clock) with REF_DIR, made the same way before the change.
#   test/campaigns/lockstep_identity.sh BIN_DIR OUT_DIR [REF_DIR] [DOMAIN_BASE]
# Without REF_DIR it only makes the runs (to serve as the reference). Exit 1 if any file differs.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
bin="${1:?usage: lockstep_identity.sh BIN_DIR OUT_DIR [REF_DIR] [DOMAIN_BASE]}"; out="${2:?OUT_DIR}"
ref="${3:-}"; d="${4:-60}"
mkdir -p "$out"
for sc in wall:3000 chair:3000 stand:2000; do
  name=${sc%%:*}; ticks=${sc##*:}; d=$((d + 1))
  rm -rf "${out:?}/$name"
  "$bin/toro_launch" --profile "$repo/deploy/profiles/toro.yaml" --bin-dir "$bin" --run-dir "$out/$name" \
    --mode lockstep --scenario "$name" --ticks "$ticks" --domain "$d" > "$out/$name.log" 2>&1 ||
    { echo "lockstep_identity: the $name run failed (see $out/$name.log)" >&2; exit 1; }
done
[ -n "$ref" ] || { echo "lockstep_identity: reference runs made in $out"; exit 0; }
same=0; differ=0
for name in wall chair stand; do
  for f in "$ref/$name"/recording/*.csv; do
    b=$(basename "$f"); [ "$b" = bridge_timing.csv ] && continue
    if cmp -s "$f" "$out/$name/recording/$b"; then same=$((same + 1)); else differ=$((differ + 1)); echo "DIFFERENT $name/$b"; fi
  done
done
echo "lockstep_identity: $same identical, $differ different"
[ "$differ" -eq 0 ]
