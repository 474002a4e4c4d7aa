#!/usr/bin/env bash
# Sets up (scripts/setup.sh), then runs every test: GoogleTest (ctest) on a Release build, the
# install + consumer project, and pytest against the installed package. The same suite under
# AddressSanitizer + UBSan is scripts/sanitize.sh (about 25 min on 2 cores: it compiles the core a
# second time, instrumented); run it with FREECOVER_SANITIZE=1, or on its own.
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

phase "C++ library and GoogleTest (Release); ctest; the library installed and the consumer project built against it"
# The library's objects are ccache hits from the pip build; only the tests compile here.
if [ -f build/release/CMakeCache.txt ] && ! grep -q "^CMAKE_GENERATOR:INTERNAL=Ninja" build/release/CMakeCache.txt; then
  rm -rf build/release
fi
cmake -G Ninja -S . -B build/release -DCMAKE_BUILD_TYPE=Release -DFREECOVER_TESTS=ON -DFREECOVER_PYTHON=OFF \
  -DFREECOVER_BENCH=OFF -DCMAKE_INSTALL_PREFIX="$PWD/build/install" >/dev/null
cmake --build build/release -j "$JOBS"
ctest --test-dir build/release --output-on-failure -j "$JOBS"
cmake --install build/release >/dev/null
cmake -S tests/consumer -B build/consumer -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$PWD/build/install" >/dev/null
cmake --build build/consumer -j "$JOBS"
build/consumer/freecover_consumer

phase "pytest (on $JOBS workers; a file with a costly module fixture stays on one)"
export FREECOVER_INSTALL_PREFIX="$PWD/build/install"
.venv/bin/python -m pytest -q -p no:cacheprovider -n "$JOBS" --dist loadgroup

if [ "${FREECOVER_SANITIZE:-0}" = 1 ]; then
  phase "GoogleTest (ctest) under AddressSanitizer + UBSan"
  scripts/sanitize.sh
fi
phase "done"
