#!/usr/bin/env bash
# Installs what is missing, builds with warnings as errors and runs every test (GUI tests
# under Xvfb). Exits non-zero on any failure.
#   ./test.sh          1. the `ci` preset (the `dev` flags without debug information): the
#                         product, the GUI tests (widgets, ui, the GUI and report CLI tests)
#                         and the Debian package test;
#                      2. the `asan` preset (clang 16 with the address and undefined-behaviour
#                         sanitizers): core, the CLI and every Qt-free test (core modules and
#                         CLI), then the fuzz targets of that build, each for a bounded time.
#   GIMBALLAB_SANITIZE=0 ./test.sh
#                      the first part only, with the Qt-free tests in it (quicker while
#                      developing).
set -euo pipefail
cd "$(dirname "$0")"
./install-deps.sh
jobs=$(nproc 2>/dev/null || echo 2)
stamp() { echo "test.sh: $1 after $(($(date +%s) - start)) s"; }
start=$(date +%s)
sanitize="${GIMBALLAB_SANITIZE:-1}"
# With the sanitizers on, the Qt-free tests are built and run once, in the `asan` build.
qt_free_tests=ON
[ "$sanitize" != 0 ] && qt_free_tests=OFF
cmake --preset ci -DGIMBALLAB_QT_FREE_TESTS="$qt_free_tests" > /dev/null
cmake --build --preset ci -j "$jobs"
stamp "ci build"
ctest --preset ci -j "$jobs" --timeout 600
# The Debian package, unpacked and run from outside the source tree (lintian and validators).
tests/package/test_package.sh build/ci
stamp "ci tests and package"
if [ "$sanitize" != 0 ]; then
  cmake --preset asan > /dev/null
  cmake --build --preset asan -j "$jobs"
  stamp "asan build"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1 \
    UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --preset asan -j "$jobs" --timeout 1800
  stamp "asan tests"
  tests/fuzz/run_fuzz.sh 8
  stamp "fuzz"
fi
