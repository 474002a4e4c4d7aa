#!/usr/bin/env bash
# Sets up (scripts/setup.sh), then runs every test: GoogleTest (ctest), the install + consumer
# project, and pytest against the installed package.
set -euo pipefail
cd "$(dirname "$0")/.."
# ccache lets the GoogleTest build reuse the library objects the pip build just compiled: the same
# compiler (g++), flags and generator (Ninja, which compiles from the build root, so paths made
# relative to the clone are the same): one Release compile of the core instead of two.
FREECOVER_EXTRA_APT="chromium chromium-driver ccache ninja-build ${FREECOVER_EXTRA_APT:-}"
export CCACHE_BASEDIR="$PWD" CCACHE_DIR=${CCACHE_DIR:-$PWD/build/ccache} CXX=${CXX:-g++}
export CMAKE_CXX_COMPILER_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER:-ccache}
FREECOVER_EXTRA_APT="$FREECOVER_EXTRA_APT" scripts/setup.sh
JOBS=${CMAKE_BUILD_PARALLEL_LEVEL:-2}

echo "==> C++ build and GoogleTest"
# a build/ctest made by another generator cannot be reconfigured with Ninja
if [ -f build/ctest/CMakeCache.txt ] && ! grep -q "^CMAKE_GENERATOR:INTERNAL=Ninja" build/ctest/CMakeCache.txt; then
  rm -rf build/ctest
fi
cmake -G Ninja -S . -B build/ctest -DCMAKE_BUILD_TYPE=Release -DFREECOVER_TESTS=ON -DCMAKE_INSTALL_PREFIX="$PWD/build/install" >/dev/null
cmake --build build/ctest -j "$JOBS"
ctest --test-dir build/ctest --output-on-failure -j "$JOBS"

echo "==> install and build the consumer project against it"
cmake --install build/ctest >/dev/null
cmake -S tests/consumer -B build/consumer -DCMAKE_PREFIX_PATH="$PWD/build/install" >/dev/null
cmake --build build/consumer -j "$JOBS"
build/consumer/freecover_consumer

echo "==> pytest"
export FREECOVER_INSTALL_PREFIX="$PWD/build/install"
.venv/bin/python -m pytest -q -p no:cacheprovider

echo "==> GoogleTest again under AddressSanitizer + UBSan"
scripts/sanitize.sh
