#!/usr/bin/env bash
# The viewer's ctests (deploy/viewer/CMakeLists.txt):
#   viewer_ctest.sh unit                      node's test runner on web/data.js and server.mjs
#   viewer_ctest.sh browser BIN_DIR WORK_DIR  a 600-tick lockstep wall stand-up made with BIN_DIR's
#                                             toro_launch into WORK_DIR/run, then test/viewer_test.mjs on it
#                                             in headless Chromium (screenshots in WORK_DIR/run/viewer/)
# Exit 77 (ctest SKIP_RETURN_CODE) with a message when node/npm or Chromium is missing.
set -euo pipefail
here="$(cd "$(dirname "$(readlink -f "${BASH_SOURCE[0]}")")/.." && pwd)"
repo="$(cd "$here/../.." && pwd)"
mode="${1:-}"
for tool in node npm; do
  if ! command -v "$tool" >/dev/null; then
    echo "SKIPPED: '$tool' not found (apt-get install nodejs npm; deploy/install_deps.sh installs them)"
    exit 77
  fi
done
if ! "$here/ensure_modules.sh"; then
  echo "viewer_ctest: npm ci failed in $here (is the npm registry reachable?)" >&2
  exit 1
fi
case "$mode" in
  unit)
    cd "$here"
    exec node --test test/data.test.mjs test/server.test.mjs
    ;;
  browser)
    bin="${2:?BIN_DIR missing}"
    work="${3:?WORK_DIR missing}"
    if [[ -n "${CHROMIUM:-}" && ! -x "$CHROMIUM" ]]; then
      echo "viewer_ctest: CHROMIUM='$CHROMIUM' is not an executable" >&2
      exit 1
    fi
    if [[ -z "${CHROMIUM:-}" ]] && ! command -v chromium >/dev/null && ! command -v chromium-browser >/dev/null; then
      echo "SKIPPED: no Chromium (apt-get install chromium; deploy/install_deps.sh installs it; or set CHROMIUM=PATH)"
      exit 77
    fi
    if [[ ! -x "$bin/toro_launch" ]]; then
      echo "viewer_ctest: $bin/toro_launch not built (cmake --build BUILD --target toro_launch sim_bridge" \
           "state_estimator dcm_planner cam_optimizer wbc)" >&2
      exit 1
    fi
    run="$work/run"
    rm -rf "$run"
    mkdir -p "$work"
    # A domain of its own (as the integration harness picks them) so a running demo is never seen.
    domain="${TORO_VIEWER_TEST_DOMAIN:-$((10 + ($$ * 7 + 17 * 13) % 200))}"
    echo "viewer_ctest: lockstep wall stand-up, 600 ticks, domain $domain -> $run"
    if ! "$bin/toro_launch" --profile "$repo/deploy/profiles/toro.yaml" --bin-dir "$bin" --run-dir "$run" \
         --mode lockstep --scenario wall --ticks 600 --domain "$domain" > "$work/launch.out" 2>&1; then
      tail -20 "$work/launch.out" >&2
      echo "viewer_ctest: the run failed (launcher output: $work/launch.out)" >&2
      exit 1
    fi
    cd "$here"
    exec node test/viewer_test.mjs "$run"
    ;;
  *)
    echo "usage: viewer_ctest.sh unit | browser BIN_DIR WORK_DIR" >&2
    exit 2
    ;;
esac
