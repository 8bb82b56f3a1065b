#!/usr/bin/env bash
# Fails when a C++ file of the tree differs from .clang-format (clang-format
# --dry-run -Werror); prints each offending file and line. Fix with
#   scripts/check-format.sh --fix
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
command -v clang-format >/dev/null || { echo "check-format: clang-format not found (scripts/install-deps.sh)" >&2; exit 2; }
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  mapfile -t files < <(git ls-files -- '*.cpp' '*.hpp' '*.h' '*.cc')
else
  mapfile -t files < <(find apps bench examples fuzz include python src tests -name '*.cpp' -o -name '*.hpp' -o -name '*.h')
fi
if [ "${1:-}" = "--fix" ]; then
  clang-format -i "${files[@]}"
  echo "check-format: formatted ${#files[@]} files"
  exit 0
fi
if ! out="$(clang-format --dry-run -Werror "${files[@]}" 2>&1)"; then
  echo "$out" | grep -E '^[^ ].*: (error|warning):' >&2 || echo "$out" >&2
  bad="$(echo "$out" | sed -n 's/^\([^:]*\):[0-9]*:[0-9]*: .*/\1/p' | sort -u)"
  echo "check-format: FAILED: $(echo "$bad" | wc -l) of ${#files[@]} files differ from .clang-format: $(echo $bad)" >&2
  echo "check-format: run scripts/check-format.sh --fix" >&2
  exit 1
fi
echo "check-format: ok, ${#files[@]} files match .clang-format ($(clang-format --version | sed 's/.*version \([0-9.]*\).*/\1/'))"
