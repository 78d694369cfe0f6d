#!/usr/bin/env bash
# First run on a fresh Debian 12 machine: installs what is missing, builds, and runs the main job —
# pipelines/reconstruct.yaml on the bundled sample phantom — into runs/reconstruct.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install_deps.sh
./scripts/build.sh
./build/bin/ivorybill run pipelines/reconstruct.yaml --out runs/reconstruct "$@"
