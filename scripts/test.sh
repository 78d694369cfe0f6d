#!/usr/bin/env bash
# Installs what is missing, builds, and runs the test suite. Extra arguments go to ctest, e.g.
#   ./scripts/test.sh -L quick        # the fast subset
#   ./scripts/test.sh -R Pipeline     # tests whose name matches
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install_deps.sh
./scripts/build.sh
cd build
ctest --output-on-failure -j "$(nproc)" "$@"
