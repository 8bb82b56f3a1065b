#!/usr/bin/env bash
# Builds contrail with its tests and runs the whole suite with ctest.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${BUILD_DIR:-$root/build}"
"$root/scripts/install-deps.sh"
"$root/scripts/build.sh" -DCONTRAIL_BUILD_TESTS=ON -DCONTRAIL_BUILD_BENCHMARKS=ON "$@"
ctest --test-dir "$build" --output-on-failure -j "${JOBS:-$(nproc)}"
