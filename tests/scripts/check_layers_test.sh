#!/usr/bin/env bash
# Test of tests/scripts/check_layers.sh: on a scratch copy of the library
# (include/, src/, cmake/), one core header given an app-layer include, and one
# core source given <fstream>, must each make it fail, naming the file and line.
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
check="$root/tests/scripts/check_layers.sh"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

copy() {
  rm -rf "$work/tree" && mkdir -p "$work/tree" && cp -r "$root/include" "$root/src" "$root/cmake" "$work/tree/"
}

copy
"$check" "$work/tree" >"$work/clean.out" 2>&1 || { cat "$work/clean.out"; fail "fails on the unchanged tree"; }

copy
printf '#include "contrail/io/scenario.hpp"\n' >>"$work/tree/include/contrail/models/model.hpp"
"$check" "$work/tree" >"$work/bad.out" 2>&1
rc=$?
cat "$work/bad.out"
[ "$rc" -eq 1 ] || fail "exits $rc on a core header including io/scenario.hpp (expected 1)"
grep -q '^include/contrail/models/model.hpp:[0-9]*: a core file includes contrail/io/scenario.hpp' "$work/bad.out" ||
  fail "does not name include/contrail/models/model.hpp"

copy
printf '#include <fstream>\n' >>"$work/tree/src/analysis/metrics.cpp"
"$check" "$work/tree" >"$work/io.out" 2>&1
rc=$?
cat "$work/io.out"
[ "$rc" -eq 1 ] || fail "exits $rc on a core source including <fstream> (expected 1)"
grep -q '^src/analysis/metrics.cpp:[0-9]*: a core file includes <fstream>' "$work/io.out" ||
  fail "does not name src/analysis/metrics.cpp"
echo "PASS"
