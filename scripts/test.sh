#!/usr/bin/env bash
# Installs what is missing, builds everything (the tests and notebooks too), and runs the test suite. Extra
# arguments go to ctest, e.g.
#   ./scripts/test.sh -L quick        # the fast subset
#   ./scripts/test.sh -R Pipeline     # tests whose name matches
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install_deps.sh
./scripts/build.sh
cd build
# A test is run once more before it counts as failed, as a guard against load on a shared 2-core machine;
# a test that fails twice fails the suite. (Parallel Xvfb start-ups can make an X connection fail: render
# windows therefore share one connection opened with retries, src/qa/headless_display.h.)
ctest --output-on-failure -j "$(nproc)" --repeat until-pass:2 "$@"
