#!/usr/bin/env bash
# Installs everything freecover needs on a fresh Debian 12/13 machine (run as root or with sudo):
# the C++ -dev packages from Debian, then a virtualenv in .venv with the Python package built and installed.
set -euo pipefail
cd "$(dirname "$0")/.."

SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
APT_PACKAGES="build-essential cmake python3-venv python3-dev libeigen3-dev libcgal-dev liborocos-kdl-dev liburdfdom-dev libgtest-dev libfcl-dev"
if [ -n "${FREECOVER_EXTRA_APT:-}" ]; then APT_PACKAGES="$APT_PACKAGES $FREECOVER_EXTRA_APT"; fi
missing=$(dpkg-query -W -f='${Package} ${Status}\n' $APT_PACKAGES 2>/dev/null | grep -v "install ok installed" | cut -d' ' -f1 || true)
missing="$missing $(for p in $APT_PACKAGES; do dpkg-query -W "$p" >/dev/null 2>&1 || echo "$p"; done)"
if [ -n "$(echo $missing)" ]; then
  echo "==> apt-get install$missing"
  $SUDO apt-get update -q
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends $missing
fi

PYTHON=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  echo "==> creating .venv"
  "$PYTHON" -m venv .venv
fi
.venv/bin/python -m pip install -q --upgrade pip
echo "==> pip install . (builds the C++ core; the build dir is cached in build/)"
CMAKE_BUILD_PARALLEL_LEVEL=${CMAKE_BUILD_PARALLEL_LEVEL:-2} .venv/bin/python -m pip install -q ".[gui,test]"
