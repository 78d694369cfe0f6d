#!/usr/bin/env bash
# Configures (once) and builds ivorybill into build/ with Ninja and ccache. Extra arguments go to ninja:
# none builds everything (libraries, the command, tests, notebooks, benchmarks); `ivorybill` the command only.
set -euo pipefail
cd "$(dirname "$0")/.."
# Paths inside the repository hash relative to it, and the build folder's own path is not hashed (ccache hashes
# it for -g builds unless told), so every clone of the repository shares the ccache.
export CCACHE_BASEDIR="$PWD"
export CCACHE_NOHASHDIR=true
if [ ! -f build/build.ninja ]; then
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo
fi
cmake --build build -- "$@"
