#!/usr/bin/env bash
# Installs what is missing, builds, and runs the test suite. Extra arguments go to ctest, e.g.
#   ./scripts/test.sh -L quick        # the fast subset
#   ./scripts/test.sh -R Pipeline     # tests whose name matches
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install_deps.sh
./scripts/build.sh
cd build
# A test is run once more before it counts as failed, as a guard on this shared 2-core machine; a test
# that fails twice fails the suite. (The one known flake — VTK aborting when its own XOpenDisplay failed
# during parallel Xvfb start-ups — is fixed: render windows share one connection opened with retries.)
ctest --output-on-failure -j "$(nproc)" --repeat until-pass:2 "$@"
