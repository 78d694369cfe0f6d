#!/usr/bin/env bash
# Builds the libFuzzer targets of tests/fuzz with clang into build-fuzz/ (-DIVORYBILL_FUZZ=ON: ASan, UBSan and
# the fuzzer's coverage instrumentation), collects their seed corpora (scripts/fuzz_corpus.sh) and fuzzes.
#   scripts/fuzz.sh [--seconds N] [TARGET...]   the targets one after the other, N seconds each (default 600);
#                                               TARGET: a name (nrrd, dicom, ...), `readers` (every target but
#                                               the pipeline and sweep ones) or `all` (the default)
#   scripts/fuzz.sh --smoke [TARGET...]         each target 30 s
#   scripts/fuzz.sh --build [TARGET...]         build and collect the corpora only
#   scripts/fuzz.sh --list                      the targets
# Each run uses -rss_limit_mb=2048 -timeout=10 and a -max_len fitting its format. The inputs a run finds
# interesting accumulate in build-fuzz/corpus-grown/TARGET (the next run starts from them); a crash, sanitizer
# report, timeout or out-of-memory input is written to build-fuzz/findings/TARGET/ and makes the script exit 1
# after the remaining targets have run. Reproduce one with build-fuzz/fuzz/fuzz_TARGET FILE.
# FUZZ_JOBS sets the build's parallelism (default: ninja's); FUZZ_FLAGS adds libFuzzer flags.
set -euo pipefail
cd "$(dirname "$0")/.."
export CCACHE_BASEDIR="$PWD"
export CCACHE_NOHASHDIR=true

targets=(nrrd nhdr metaimage nifti vti dicom tiff raw_sidecar slicer_markups vtp trc marker_csv gmsh_msh
  calculix_dat patagium_materials pipeline_config sweep_config)

max_len_of() {  # bytes: a small volume for the binary formats, a long text for the text ones
  case "$1" in
    nrrd | nhdr | metaimage | nifti | vti | dicom | tiff | vtp) echo 65536 ;;
    pipeline_config | sweep_config | patagium_materials) echo 8192 ;;
    *) echo 16384 ;;
  esac
}

# The pipeline and sweep targets are left out: they need the pipeline library, and with it every library.
readers=(nrrd nhdr metaimage nifti vti dicom tiff raw_sidecar slicer_markups vtp trc marker_csv gmsh_msh calculix_dat
  patagium_materials)
mode=run
seconds=600
selected=()
while [ $# -gt 0 ]; do
  case "$1" in
    --smoke) mode=smoke; seconds=30 ;;
    --build) mode=build ;;
    --seconds) seconds="$2"; shift ;;
    --list) printf '%s\n' "${targets[@]}"; exit 0 ;;
    -h | --help) sed -n '2,14p' "$0"; exit 0 ;;
    all) selected+=("${targets[@]}") ;;
    readers) selected+=("${readers[@]}") ;;
    *)
      if ! printf '%s\n' "${targets[@]}" | grep -qx -- "$1"; then
        echo "fuzz.sh: unknown target '$1'; known: ${targets[*]}, readers, all" >&2
        exit 2
      fi
      selected+=("$1")
      ;;
  esac
  shift
done
[ ${#selected[@]} -gt 0 ] || selected=("${targets[@]}")

if [ ! -f build-fuzz/build.ninja ]; then
  cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DIVORYBILL_FUZZ=ON \
    -DCMAKE_C_COMPILER="${FUZZ_CC:-clang}" -DCMAKE_CXX_COMPILER="${FUZZ_CXX:-clang++}"
fi
ninja_targets=()
for t in "${selected[@]}"; do ninja_targets+=("fuzz_$t"); done
cmake --build build-fuzz -- ${FUZZ_JOBS:+-j "$FUZZ_JOBS"} "${ninja_targets[@]}"
./scripts/fuzz_corpus.sh build-fuzz/corpus
[ "$mode" = build ] && exit 0

# Leaks are findings too; a UBSan report stops the run (the code is built with -fno-sanitize-recover).
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$PWD/tests/sanitizers/lsan.supp}"
# The targets' folders (tests/fuzz/fuzz_support.h) go here: one that crashed cannot remove its own.
export TMPDIR="$PWD/build-fuzz/tmp"
rm -rf "$TMPDIR"
mkdir -p "$TMPDIR"
failed=()
for t in "${selected[@]}"; do
  grown="build-fuzz/corpus-grown/$t"
  findings="build-fuzz/findings/$t"
  mkdir -p "$grown" "$findings"
  log="build-fuzz/logs/$t.log"
  mkdir -p build-fuzz/logs
  echo "fuzz.sh: $t for ${seconds} s (log: $log)"
  # The grown corpus comes first: libFuzzer writes the new inputs it finds into the first folder.
  status=0
  # shellcheck disable=SC2086
  build-fuzz/fuzz/fuzz_"$t" "$grown" "build-fuzz/corpus/$t" -max_total_time="$seconds" -rss_limit_mb=2048 \
    -timeout=10 -max_len="$(max_len_of "$t")" -artifact_prefix="$findings/" -print_final_stats=1 \
    -interrupted_exitcode=72 ${FUZZ_FLAGS:-} >"$log" 2>&1 || status=$?
  if [ "$status" -eq 0 ]; then
    runs="$(grep -m1 '^stat::number_of_executed_units' "$log" | awk '{print $2}')"
    echo "fuzz.sh: $t clean: ${runs:-?} executions, $((${runs:-0} / seconds)) per second"
  elif [ "$status" -eq 72 ]; then
    # SIGINT or SIGTERM: libFuzzer stops without a finding; the targets left are not run.
    echo "fuzz.sh: $t interrupted by a signal, no finding so far (log: $log); stopping" >&2
    exit 130
  else
    echo "fuzz.sh: $t FOUND A PROBLEM; $findings/ holds the input, $log the report:" >&2
    grep -m3 -E 'ERROR|SUMMARY|runtime error|timeout|out-of-memory' "$log" >&2 || tail -n 20 "$log" >&2
    failed+=("$t")
  fi
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz.sh: findings in: ${failed[*]}" >&2
  exit 1
fi
