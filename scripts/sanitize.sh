#!/usr/bin/env bash
# Builds the GoogleTest suite with AddressSanitizer + UndefinedBehaviorSanitizer
# (FREECOVER_SANITIZE=ON) into build/sanitize and runs it with ctest. Any sanitizer report
# aborts the test that triggered it, so this script exits non-zero on any finding or failure.
#
#   scripts/sanitize.sh                 # the whole suite
#   scripts/sanitize.sh -R geometry     # extra arguments go to ctest
#
# Environment: CMAKE_BUILD_PARALLEL_LEVEL (default 2), FREECOVER_SANITIZE_BUILD_TYPE
# (default RelWithDebInfo at -O1 -g1: under the sanitizers -O1 compiles in about half the time of -O2,
# and line tables alone keep file:line in stack traces at a fraction of full debug info's cost).
set -euo pipefail
cd "$(dirname "$0")/.."
JOBS=${CMAKE_BUILD_PARALLEL_LEVEL:-2}
BUILD_TYPE=${FREECOVER_SANITIZE_BUILD_TYPE:-RelWithDebInfo}
BUILD_DIR=build/sanitize

# Exported before the build too: gtest_discover_tests runs each test binary at build time.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}

start=$(date +%s)
echo "==> configure ($BUILD_TYPE, ASan + UBSan) in $BUILD_DIR"
GENERATOR=$(command -v ninja >/dev/null && echo Ninja || echo "Unix Makefiles")
# a build dir made by another generator cannot be reconfigured
if [ -f "$BUILD_DIR/CMakeCache.txt" ] && ! grep -q "^CMAKE_GENERATOR:INTERNAL=$GENERATOR\$" "$BUILD_DIR/CMakeCache.txt"; then
  rm -rf "$BUILD_DIR"
fi
cmake -G "$GENERATOR" -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE="$BUILD_TYPE" -DFREECOVER_SANITIZE=ON -DFREECOVER_TESTS=ON \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DFREECOVER_PYTHON=OFF -DFREECOVER_BENCH=OFF >/dev/null
echo "==> build (-j$JOBS)"
cmake --build "$BUILD_DIR" -j "$JOBS"
built=$(date +%s)
echo "==> ctest (ASAN_OPTIONS=$ASAN_OPTIONS UBSAN_OPTIONS=$UBSAN_OPTIONS)"
status=0
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS" "$@" || status=$?
end=$(date +%s)
echo "==> build $((built - start)) s, tests $((end - built)) s; ctest exit status $status"
exit "$status"
