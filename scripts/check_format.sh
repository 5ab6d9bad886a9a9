#!/usr/bin/env bash
# The clang-format check (ctest `format`): every C++ line added or changed since BASE, in the
# commits and in the working tree, is formatted as .clang-format says. Lines older than BASE
# are left as they are: this is a check, not a reformat of the whole tree.
# Fix what it reports: git clang-format-14 --binary clang-format-14 BASE
# Usage: scripts/check_format.sh [BASE]
set -euo pipefail
cd "$(dirname "$0")/.."
base=${1:-c6a72ad3b813fba85bf42ce841b94463006dc4cd}
command -v git-clang-format-14 > /dev/null || { echo "check_format: git-clang-format-14 not found (apt install clang-format-14)" >&2; exit 2; }
if ! git rev-parse --git-dir > /dev/null 2>&1; then
  echo "check_format: not a git checkout: nothing to compare with (run it in a clone)" >&2; exit 2
fi
if ! git cat-file -e "$base^{commit}" 2>/dev/null; then
  echo "check_format: base commit $base is not in this clone (a shallow clone? fetch the history)" >&2; exit 2
fi
out=$(git-clang-format-14 --binary clang-format-14 --style file --diff "$base" -- '*.cpp' '*.h' 2>&1 || true)
if grep -q '^diff --git\|^@@' <<< "$out"; then
  echo "check_format: lines changed since $base are not formatted as .clang-format says:" >&2
  echo "$out" >&2
  echo "check_format: apply with: git clang-format-14 --binary clang-format-14 $base" >&2
  exit 1
fi
echo "check_format: every C++ line changed since $base is formatted"
