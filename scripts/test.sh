#!/usr/bin/env bash
# Sets up (scripts/setup.sh), then runs every test: the install + consumer project, pytest against
# the installed package, and GoogleTest (ctest) built with AddressSanitizer + UBSan.
set -euo pipefail
cd "$(dirname "$0")/.."
# ccache lets the library build reuse the objects the pip build just compiled: the same compiler
# (g++), flags and generator (Ninja, which compiles from the build root, so paths made relative to
# the clone are the same): one Release compile of the core instead of two.
FREECOVER_EXTRA_APT="chromium chromium-driver ccache ninja-build ${FREECOVER_EXTRA_APT:-}"
export CCACHE_BASEDIR="$PWD" CCACHE_DIR=${CCACHE_DIR:-$PWD/build/ccache} CXX=${CXX:-g++}
export CMAKE_CXX_COMPILER_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER:-ccache}
FREECOVER_EXTRA_APT="$FREECOVER_EXTRA_APT" scripts/setup.sh
JOBS=${CMAKE_BUILD_PARALLEL_LEVEL:-2}
phase() { echo "==> [$((SECONDS / 60)) min $((SECONDS % 60)) s] $*"; }

phase "C++ library (Release), installed, and the consumer project built against it"
# Only the library: its objects are ccache hits from the pip build. The GoogleTest suite is built
# once, under the sanitizers below (a second, uninstrumented build of it doubled the C++ time).
if [ -f build/release/CMakeCache.txt ] && ! grep -q "^CMAKE_GENERATOR:INTERNAL=Ninja" build/release/CMakeCache.txt; then
  rm -rf build/release
fi
cmake -G Ninja -S . -B build/release -DCMAKE_BUILD_TYPE=Release -DFREECOVER_TESTS=OFF -DFREECOVER_PYTHON=OFF \
  -DCMAKE_INSTALL_PREFIX="$PWD/build/install" >/dev/null
cmake --build build/release -j "$JOBS"
cmake --install build/release >/dev/null
cmake -S tests/consumer -B build/consumer -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$PWD/build/install" >/dev/null
cmake --build build/consumer -j "$JOBS"
build/consumer/freecover_consumer

phase "pytest (on $JOBS workers; a file with a costly module fixture stays on one)"
export FREECOVER_INSTALL_PREFIX="$PWD/build/install"
.venv/bin/python -m pytest -q -p no:cacheprovider -n "$JOBS" --dist loadgroup

phase "GoogleTest (ctest) under AddressSanitizer + UBSan"
scripts/sanitize.sh
phase "done"
