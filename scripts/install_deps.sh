#!/usr/bin/env bash
# Installs the Debian 12 packages ivorybill builds and tests with. Safe to run again: apt-get only
# installs what is missing. Needs root (or sudo).
#   --bench   also what tests/bench compares against (scikit-image's marching cubes)
# Then node and npm (when the commands are missing) and the Khronos glTF validator, an npm package, into
# IVORYBILL_NODE_TOOLS (default /opt/ivorybill/node_tools), where the glTF export's tests look for it.
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake ninja-build ccache pkg-config git
  # geometry and numerics: VTK, OpenVDB (+ Boost iostreams, TBB), CGAL (+ Eigen), TetGen, Ceres, GLM
  libvtk9-dev libopenvdb-dev libboost-iostreams-dev libtbb-dev
  libcgal-dev libeigen3-dev libtet1.5-dev libceres-dev libsuitesparse-dev libglm-dev
  # the tetgen command checks animation meshes for self-intersections (tetgen -d)
  tetgen
  # CalculiX (ccx 2.20) solves the FEM exports in tests/fem (skipped without it)
  calculix-ccx
  # Gmsh (4.8 on Debian 12) checks and re-saves the MSH 4.1 export in tests/fem (skipped without it)
  gmsh
  # fast mesh decimation (meshopt_simplify: ~17x faster than vtkQuadricDecimation, docs/building.md)
  libmeshoptimizer-dev
  # configuration, command line, JSON manifests, formatting
  libyaml-cpp-dev libcli11-dev nlohmann-json3-dev libfmt-dev
  # file formats: gzip (NRRD, NIfTI; libdeflate reads whole volumes ~2x faster than zlib, zlib writes and is
  # the fallback), TIFF stacks, DICOM series, sha256 of outputs
  zlib1g-dev libdeflate-dev libtiff-dev libgdcm-dev libssl-dev
  # style checks (scripts/check_format.sh, scripts/lint.sh)
  clang-format clang-tidy
  # fuzzing (scripts/fuzz.sh): clang 14 with libFuzzer and the sanitizer runtimes; python3 writes the seeds
  clang libclang-rt-14-dev python3
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
  # headless rendering for QA images (VTK 9.1 on Debian is X11-only)
  xvfb xauth
  # Blender (3.4 on Debian 12) imports the wingbeat's BVH in tests/motion/slow (skipped without it)
  blender
  # a real one-node Slurm for the Slurm executor's tests (scripts/slurm_local.sh starts it on loopback)
  slurm-wlm munge
)

if [ "${1:-}" = "--bench" ]; then
  packages+=(python3-skimage python3-numpy)
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# node and npm by command rather than by package: a machine may have them from another Debian source that
# bundles npm with nodejs, and asking for Debian's npm beside it would conflict.
command -v node >/dev/null 2>&1 || missing+=(nodejs)
command -v npm >/dev/null 2>&1 || missing+=(npm)

sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#packages[@]} packages present"
else
  echo "install_deps: installing ${#missing[@]} packages: ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  echo "install_deps: done"
fi

# The Khronos glTF validator (tests/motion/gltf_validator_test.cpp runs it through node). A pinned version,
# installed only when that version is not already there.
node_tools="${IVORYBILL_NODE_TOOLS:-/opt/ivorybill/node_tools}"
validator_version="2.0.0-dev.3.10"
validator_package="$node_tools/node_modules/gltf-validator/package.json"
if [ -f "$validator_package" ] && grep -q "\"version\": *\"$validator_version\"" "$validator_package"; then
  echo "install_deps: gltf-validator $validator_version present in $node_tools"
else
  echo "install_deps: installing gltf-validator $validator_version into $node_tools"
  $sudo mkdir -p "$node_tools"
  # The validator checks the glTF export in the tests; without it (no registry reachable) they skip, saying so.
  $sudo npm install --prefix "$node_tools" --no-audit --no-fund --loglevel=error "gltf-validator@$validator_version" \
    >/dev/null || echo "install_deps: gltf-validator could not be installed; the glTF validator tests will skip"
fi
