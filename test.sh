#!/usr/bin/env bash
# Installs what is missing, builds with warnings as errors and runs every test (GUI tests
# under Xvfb). Exits non-zero on any failure.
#   ./test.sh            the build of the `ci` preset (the `dev` flags without debug
#                        information), its tests, the Debian package test and the fuzz targets
#   GIMBALLAB_ASAN=1 ./test.sh
#                        also builds the `asan` preset (address and undefined-behaviour
#                        sanitizers; core, CLI and their tests) and runs its tests
set -euo pipefail
cd "$(dirname "$0")"
./install-deps.sh
jobs=$(nproc 2>/dev/null || echo 2)
cmake --preset ci > /dev/null
cmake --build --preset ci -j "$jobs"
ctest --preset ci -j "$jobs" --timeout 600
# The Debian package, unpacked and run from outside the source tree (lintian and validators).
tests/package/test_package.sh build/ci
if [ -x tests/fuzz/run_fuzz.sh ]; then
  tests/fuzz/run_fuzz.sh
fi
if [ "${GIMBALLAB_ASAN:-0}" = 1 ]; then
  cmake --preset asan > /dev/null
  cmake --build --preset asan -j "$jobs"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
    ctest --preset asan -j "$jobs" --timeout 1800
fi
