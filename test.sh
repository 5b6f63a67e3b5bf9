#!/usr/bin/env bash
# Installs what is missing, builds with warnings as errors and runs every test (GUI tests
# under Xvfb). Exits non-zero on any failure.
set -euo pipefail
cd "$(dirname "$0")"
./install-deps.sh
jobs=$(nproc 2>/dev/null || echo 2)
cmake --preset dev > /dev/null
cmake --build --preset dev -j "$jobs"
ctest --preset dev -j "$jobs" --timeout 600
# The Debian package, unpacked and run from outside the source tree (lintian and validators).
tests/package/test_package.sh build/dev
if [ -x tests/fuzz/run_fuzz.sh ]; then
  tests/fuzz/run_fuzz.sh
fi
