#!/usr/bin/env bash
# Sets up everything and runs the paper's example: installs the Debian
# packages, builds, and runs `contrail run` on the built-in paper scenario,
# writing results/ (per-run trajectories and summaries, comparison, figures).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/install-deps.sh"
"$root/scripts/build.sh" -DCONTRAIL_BUILD_TESTS=OFF -DCONTRAIL_BUILD_BENCHMARKS=OFF
"${BUILD_DIR:-$root/build}/apps/contrail" run --out "${OUT_DIR:-$root/results}" "$@"
