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
# expect_failure FILE LINE_TO_APPEND MESSAGE: the check must exit 1 and report
# "FILE:LINE: MESSAGE".
expect_failure() {
  copy
  printf '%s\n' "$2" >>"$work/tree/$1"
  "$check" "$work/tree" >"$work/bad.out" 2>&1
  rc=$?
  cat "$work/bad.out"
  [ "$rc" -eq 1 ] || fail "exits $rc on $1 given $2 (expected 1)"
  grep -qF -- "$3" <(grep "^$1:[0-9]*: " "$work/bad.out") || fail "does not name $1 with: $3"
}
expect_failure include/contrail/models/model.hpp '#include "contrail/io/scenario.hpp"' \
  'a core file includes contrail/io/scenario.hpp'
expect_failure src/analysis/metrics.cpp '#include <fstream>' 'a core file includes <fstream>'
expect_failure include/contrail/studies/run.hpp '#include "contrail/io/output.hpp"' \
  'a studies file includes contrail/io/output.hpp'
expect_failure src/studies/montecarlo.cpp '#include <filesystem>' 'a studies file includes <filesystem>'
# An installed header of the app layer may not expose yaml-cpp.
expect_failure include/contrail/io/config.hpp '#include <yaml-cpp/yaml.h>' 'an installed header includes yaml-cpp/yaml.h'
echo "PASS"
