#!/usr/bin/env bash
# Installs every build and run dependency of toro-standup from Debian packages.
# Idempotent: when everything is present it only runs dpkg-query and exits (well under a second).
set -euo pipefail

PACKAGES=(
  build-essential cmake pkg-config git python3
  libfastrtps-dev libfastcdr-dev fastddsgen
  fastdds-tools   # fastdds shm clean, fast-discovery-server (the stack across two hosts, --set discovery=server)
  iproute2        # ip netns / veth / tc for the two-host test (test/integration/two_hosts_test.cpp)
  openssl   # DDS Security credentials (deploy/security/make_security.sh)
  libeigen3-dev liburdfdom-dev liburdfdom-tools libbullet-dev
  libyaml-cpp-dev libspdlog-dev libcli11-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  clang libclang-rt-14-dev   # clang for the libFuzzer target (its runtime is only recommended by clang)
  clang-tidy   # the naming check (deploy/check_naming.sh, run-clang-tidy)
  python3-numpy python3-matplotlib   # the stand-up report and its figures (deploy/report/standup_report.py)
  nodejs npm chromium   # the replay viewer (deploy/viewer: npm ci from its lockfile) and its headless test
)

missing=()
for p in "${PACKAGES[@]}"; do
  # A nodejs build that bundles npm (NodeSource's: Provides/Conflicts npm) stands for Debian's npm.
  if [[ "$p" == npm ]] && command -v npm >/dev/null; then continue; fi
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi

echo "install_deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "install_deps: done"
