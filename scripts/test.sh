#!/usr/bin/env bash
# Installs what is missing, builds, and runs the test suite. Extra arguments go to ctest, e.g.
#   ./scripts/test.sh -L quick        # the fast subset
#   ./scripts/test.sh -R Pipeline     # tests whose name matches
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install_deps.sh
./scripts/build.sh
cd build
# A test is run once more before it counts as failed: one render test (Viewer.KeysToggle…) aborts at
# start-up about once in 15 runs when another test starts its Xvfb at the same moment; under
# investigation. A test that fails twice fails the suite.
ctest --output-on-failure -j "$(nproc)" --repeat until-pass:2 "$@"
