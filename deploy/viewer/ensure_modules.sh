#!/usr/bin/env bash
# Installs deploy/viewer/node_modules with `npm ci` (exactly package-lock.json) when it is missing or
# older than the lockfile. Quiet when it is up to date.
set -euo pipefail
here="$(cd "$(dirname "$(readlink -f "${BASH_SOURCE[0]}")")" && pwd)"
for tool in node npm; do
  if ! command -v "$tool" >/dev/null; then
    echo "toro_view: '$tool' not found: install Debian's nodejs and npm (deploy/install_deps.sh)" >&2
    exit 3
  fi
done
stamp="$here/node_modules/.package-lock.json"
if [[ ! -f "$stamp" || "$here/package-lock.json" -nt "$stamp" ]]; then
  echo "toro_view: npm ci (first start: installing the page's packages into $here/node_modules)" >&2
  (cd "$here" && npm ci --no-audit --no-fund --loglevel=error) >&2
fi
