#!/usr/bin/env bash
# First run on a fresh Debian 12 machine: installs what is missing, builds the `ivorybill` command (and the
# libraries it links, not the test suite: ./scripts/test.sh builds that), and runs the main job —
# pipelines/reconstruct.yaml on the bundled sample phantom — into runs/reconstruct.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install_deps.sh
./scripts/build.sh ivorybill
./build/bin/ivorybill run pipelines/reconstruct.yaml --out runs/reconstruct "$@"
