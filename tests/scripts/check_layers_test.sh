#!/usr/bin/env bash
# Test of tests/scripts/check_layers.sh: on a scratch copy of the library
# (include/, src/, cmake/), a core header given an app-layer include, a core
# source given <fstream>, a studies header given an app-layer include, a
# studies source given <filesystem> and an installed app-layer header given
# yaml-cpp must each make it fail, naming the file and line.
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
# expect_failure FILE LINE_TO_APPEND WHAT LAYER: the check must exit 1 and name FILE.
expect_failure() {
  copy
  printf '%s\n' "$2" >>"$work/tree/$1"
  "$check" "$work/tree" >"$work/bad.out" 2>&1
  rc=$?
  cat "$work/bad.out"
  [ "$rc" -eq 1 ] || fail "exits $rc on $1 including $3 (expected 1)"
  grep -q "^$1:[0-9]*: a $4 file includes $3" "$work/bad.out" || fail "does not name $1"
}
expect_failure include/contrail/models/model.hpp '#include "contrail/io/scenario.hpp"' contrail/io/scenario.hpp core
expect_failure src/analysis/metrics.cpp '#include <fstream>' '<fstream>' core
expect_failure include/contrail/studies/run.hpp '#include "contrail/io/output.hpp"' contrail/io/output.hpp studies
expect_failure src/studies/montecarlo.cpp '#include <filesystem>' '<filesystem>' studies

# An installed header of the app layer may not expose yaml-cpp.
copy
printf '%s\n' '#include <yaml-cpp/yaml.h>' >>"$work/tree/include/contrail/io/config.hpp"
"$check" "$work/tree" >"$work/bad.out" 2>&1
rc=$?
cat "$work/bad.out"
[ "$rc" -eq 1 ] || fail "exits $rc on an installed header including yaml-cpp (expected 1)"
grep -q "^include/contrail/io/config.hpp:[0-9]*: an installed header includes yaml-cpp/yaml.h" "$work/bad.out" ||
  fail "does not name include/contrail/io/config.hpp"
echo "PASS"
