#!/usr/bin/env bash
# Checks that the C++ files changed since the commit in .ci/format_base (committed since then, or not yet
# committed) are formatted as .clang-format says. Older files are formatted when they are next changed,
# rather than in one commit that would bury every line's history. Exits 1 and says what to run when a
# file is not formatted; takes a second or two.
#   scripts/check_format.sh            the changed files
#   scripts/check_format.sh FILE...    these files
set -euo pipefail
cd "$(dirname "$0")/.."

clang_format="${CLANG_FORMAT:-clang-format}"
if ! command -v "$clang_format" >/dev/null; then
  echo "check_format: $clang_format not found (Debian package clang-format)" >&2
  exit 2
fi

is_checked() {  # C++ sources and headers of the project's own code
  case "$1" in
    src/*.cpp | src/*.h | tests/*.cpp | tests/*.h | notebooks_cpp/*.cpp | notebooks_cpp/*.h) return 0 ;;
    *) return 1 ;;
  esac
}

files=()
if [ $# -gt 0 ]; then
  files=("$@")
else
  base="$(tr -d '[:space:]' < .ci/format_base)"
  if git cat-file -e "${base}^{commit}" 2>/dev/null; then
    range="$base"
  else
    # A shallow clone may not hold the base: check what the last commit changed instead.
    echo "check_format: warning: base commit $base (.ci/format_base) is not in this clone;" \
      "checking the files changed by the last commit only" >&2
    range="HEAD~1"
    if ! git cat-file -e "HEAD~1^{commit}" 2>/dev/null; then
      echo "check_format: warning: the last commit's parent is not in this clone either; checking uncommitted" \
        "changes only" >&2
      range=""
    fi
  fi
  while IFS= read -r f; do
    [ -f "$f" ] && is_checked "$f" && files+=("$f")
  done < <(
    {
      [ -z "$range" ] || git diff --name-only --diff-filter=ACMR "$range" HEAD
      git diff --name-only --diff-filter=ACMR HEAD  # staged and unstaged changes
      git ls-files --others --exclude-standard      # new files not yet added
    } | sort -u
  )
fi

if [ ${#files[@]} -eq 0 ]; then
  echo "check_format: no changed C++ files"
  exit 0
fi

bad=()
for f in "${files[@]}"; do
  "$clang_format" --dry-run -Werror "$f" >/dev/null 2>&1 || bad+=("$f")
done
if [ ${#bad[@]} -eq 0 ]; then
  echo "check_format: ${#files[@]} changed C++ files formatted"
  exit 0
fi
echo "check_format: ${#bad[@]} of ${#files[@]} changed C++ files are not formatted (.clang-format). To fix, run:" >&2
for f in "${bad[@]}"; do
  echo "  clang-format -i $f" >&2
done
echo "(clang-format --dry-run FILE shows what would change.)" >&2
exit 1
