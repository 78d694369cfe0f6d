#!/usr/bin/env bash
# clang-tidy (.clang-tidy) over C++ sources, with the compile commands of a configured build. The checks
# listed under WarningsAsErrors in .clang-tidy fail the lint (exit 1); the others are printed to read.
#   scripts/lint.sh                   the .cpp files changed since .ci/format_base (committed or not)
#   scripts/lint.sh FILE...           these files (a header is checked through the sources that include it:
#                                     give a .cpp; HeaderFilterRegex reports findings in src/ headers)
#   scripts/lint.sh -p DIR [FILE...]  compile commands from DIR/compile_commands.json (default: build)
# Needs only a configure step, no build: CMAKE_EXPORT_COMPILE_COMMANDS is on in the top CMakeLists.txt, and
# the one generated header (src/pipeline/build_info.h.in) is written at configure time.
set -euo pipefail
cd "$(dirname "$0")/.."

build_dir=build
if [ "${1:-}" = "-p" ]; then
  build_dir="$2"
  shift 2
fi
clang_tidy="${CLANG_TIDY:-clang-tidy}"
command -v "$clang_tidy" >/dev/null || { echo "lint: $clang_tidy not found (Debian package clang-tidy)" >&2; exit 2; }
if [ ! -f "$build_dir/compile_commands.json" ]; then
  echo "lint: $build_dir/compile_commands.json missing; configure first:" >&2
  echo "  cmake -S . -B $build_dir -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo" >&2
  exit 2
fi

files=()
if [ $# -gt 0 ]; then
  files=("$@")
else
  base="$(tr -d '[:space:]' < .ci/format_base)"
  range="$base"
  if ! git cat-file -e "${base}^{commit}" 2>/dev/null; then
    echo "lint: warning: base commit $base (.ci/format_base) is not in this clone; linting the last commit's files" >&2
    range="HEAD~1"
  fi
  while IFS= read -r f; do
    case "$f" in src/*.cpp | tests/*.cpp | notebooks_cpp/*.cpp) [ -f "$f" ] && files+=("$f") ;; esac
  done < <({
    git diff --name-only --diff-filter=ACMR "$range" HEAD 2>/dev/null || true
    git diff --name-only --diff-filter=ACMR HEAD
  } | sort -u)
fi
if [ ${#files[@]} -eq 0 ]; then
  echo "lint: no C++ sources to check"
  exit 0
fi

failed=0
for f in "${files[@]}"; do
  echo "lint: $f"
  "$clang_tidy" -p "$build_dir" --quiet "$f" || failed=1
done
if [ $failed -ne 0 ]; then
  echo "lint: errors above (checks listed under WarningsAsErrors in .clang-tidy)" >&2
  exit 1
fi
echo "lint: ${#files[@]} files, no errors"
