#!/usr/bin/env bash
# The quick test suite under AddressSanitizer and UndefinedBehaviorSanitizer, built with gcc into build-asan/
# (-DIVORYBILL_SANITIZE=ON: every ivorybill source and test with -fsanitize=address,undefined
# -fno-sanitize-recover=undefined). Any report -- memory error, leak, undefined behaviour -- ends the test
# program with an error, so the test fails. Extra arguments go to ctest (default: -L quick).
#   scripts/sanitize.sh                     build the quick tests, run them all
#   scripts/sanitize.sh -L io               one module's tests (the build is still every quick test)
#   SANITIZE_TARGETS="ivorybill_io_tests ivorybill_core_tests" scripts/sanitize.sh -L 'io|core'
#                                           build only these test programs, then run their tests
# SANITIZE_JOBS sets the build's parallelism (default: ninja's). Leaks inside Debian's libraries, which are not
# instrumented, are suppressed by tests/sanitizers/lsan.supp (each entry says why).
set -euo pipefail
cd "$(dirname "$0")/.."
export CCACHE_BASEDIR="$PWD"
export CCACHE_NOHASHDIR=true
# The sanitized objects have a cache of their own, so that they do not push the regular build's out of it.
export CCACHE_DIR="${SANITIZE_CCACHE_DIR:-$HOME/.cache/ccache-sanitize}"
export CCACHE_MAXSIZE="${SANITIZE_CCACHE_MAXSIZE:-8G}"
root="$PWD"
# Also set for the build: gtest_discover_tests runs each test program once to list its tests.
# intercept_tls_get_addr=0: gcc 12's runtime takes a dynamic TLS block whose address is 16 past a page boundary
# for one with a pre-2.25 glibc header and reads the two words before it as a range; LeakSanitizer's tracer then
# scans garbage and dies ("Tracer caught signal 11") at exit. Mesa's llvmpipe threads in the rendering tests
# hit it whenever their blocks happen to land there. Fixed in the runtime of GCC 14 and LLVM 17.
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:halt_on_error=1:strict_string_checks=1:detect_stack_use_after_return=0:check_initialization_order=1:intercept_tls_get_addr=0"
export LSAN_OPTIONS="suppressions=$root/tests/sanitizers/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"

quick_targets=(ivorybill ivorybill_core_tests ivorybill_io_tests ivorybill_phantom_tests ivorybill_volume_tests
  ivorybill_surface_tests ivorybill_rig_tests ivorybill_motion_tests ivorybill_fem_tests ivorybill_qa_tests
  ivorybill_pipeline_tests ivorybill_cli_tests)
# The executable notebooks are quick tests too (label notebooks).
for notebook in notebooks_cpp/*.cpp; do quick_targets+=("notebook_$(basename "$notebook" .cpp)"); done
read -r -a targets <<<"${SANITIZE_TARGETS:-${quick_targets[*]}}"

if [ ! -f build-asan/build.ninja ]; then
  # -O1 -g1: about the sanitizers' usual optimisation, and line tables only (the reports' file:line), which
  # compile much faster than full debug information.
  cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DIVORYBILL_SANITIZE=ON \
    -DIVORYBILL_BUILD_BENCHMARKS=OFF -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1"
fi
start=$(date +%s)
cmake --build build-asan -- ${SANITIZE_JOBS:+-j "$SANITIZE_JOBS"} "${targets[@]}"
echo "sanitize: build $(($(date +%s) - start)) s"
[ $# -gt 0 ] || set -- -L quick
cd build-asan
start=$(date +%s)
status=0
# Sanitized programs are 2-3 times slower: the timeout is raised, and a test that fails once is run again (as
# scripts/test.sh does for load on a shared machine) -- a sanitizer report repeats, so it still fails.
ctest --output-on-failure -j "$(nproc)" --timeout 600 --repeat until-pass:2 "$@" || status=$?
echo "sanitize: tests $(($(date +%s) - start)) s"
exit $status
