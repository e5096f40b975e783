#!/usr/bin/env bash
# The naming convention (README "Contributing"), checked by clang-tidy's readability-identifier-naming over
# every C++ source of the project that is not a test, bench or fuzz target (their names follow the same
# rules; the headers they include are checked through the libraries). Uses the build's
# compile_commands.json.  deploy/check_naming.sh BUILD_DIR [JOBS]
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:?usage: deploy/check_naming.sh BUILD_DIR [JOBS]}"
jobs="${2:-$(nproc)}"
[ -f "$build/compile_commands.json" ] || { echo "check_naming: $build/compile_commands.json missing (configure with CMAKE_EXPORT_COMPILE_COMMANDS=ON)" >&2; exit 2; }
command -v run-clang-tidy >/dev/null || { echo "check_naming: run-clang-tidy missing (Debian package clang-tidy)" >&2; exit 2; }
mapfile -t files < <(/usr/bin/python3 - "$repo" "$build/compile_commands.json" <<'PY'
import json, sys, os
repo, cc = sys.argv[1], sys.argv[2]
seen = set()
for e in json.load(open(cc)):
    f = os.path.realpath(os.path.join(e["directory"], e["file"]))
    rel = os.path.relpath(f, repo)
    if rel.startswith("..") or rel.startswith("build") or f in seen: continue
    parts = rel.split(os.sep)
    if any(p in ("test", "bench", "fuzz", "node_modules") for p in parts[:-1]): continue
    seen.add(f); print(f)
PY
)
echo "check_naming: ${#files[@]} sources, $jobs jobs"
out="$(mktemp)"
if ! run-clang-tidy -p "$build" -j "$jobs" -quiet "${files[@]}" >"$out" 2>&1; then
  grep -E "error:|warning:" "$out" | sort -u | head -200 >&2
  echo "check_naming: names that break the convention (README Contributing); full log: $out" >&2
  exit 1
fi
rm -f "$out"
echo "check_naming: OK"
