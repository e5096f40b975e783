#!/bin/sh
# harness_selftest.sh BINARY: runs the harness self-test passing, then failing, in a temp dir of its own,
# and checks what freshDir's folder became each time (see harness_selftest.cpp).
bin="$1"
tmp="$(mktemp -d)" || exit 1
log="$tmp.log"
status=0
# The rule as shipped: without the keep-all switch whatever the caller's environment has.
if ! env -u TORO_KEEP_TEST_RUNS TEST_TMPDIR="$tmp" "$bin" >"$log" 2>&1; then
  echo "the passing run failed:"; cat "$log"; status=1
elif [ -n "$(ls -A "$tmp")" ]; then
  echo "a passing run left its folder: $(ls -A "$tmp")"; status=1
fi
if env -u TORO_KEEP_TEST_RUNS TEST_TMPDIR="$tmp" HARNESS_SELFTEST_FAIL=1 "$bin" >"$log" 2>&1; then
  echo "the failing run passed:"; cat "$log"; status=1
elif ! [ -f "$tmp"/toro_selftest_*/recording.csv ]; then
  echo "a failing run's folder is gone:"; cat "$log"; status=1
elif ! grep -q "run folder kept: $tmp/toro_selftest_" "$log"; then
  echo "a failing run did not name its folder:"; cat "$log"; status=1
fi
rm -rf "$tmp"/toro_selftest_*
if ! TORO_KEEP_TEST_RUNS=1 TEST_TMPDIR="$tmp" "$bin" >"$log" 2>&1; then
  echo "the passing run with TORO_KEEP_TEST_RUNS=1 failed:"; cat "$log"; status=1
elif ! [ -f "$tmp"/toro_selftest_*/recording.csv ]; then
  echo "TORO_KEEP_TEST_RUNS=1 did not keep a passing run's folder:"; cat "$log"; status=1
fi
rm -rf "$tmp" "$log"
[ "$status" -eq 0 ] && echo "run folders: removed after a pass, kept and named after a failure, kept with TORO_KEEP_TEST_RUNS=1"
exit "$status"
