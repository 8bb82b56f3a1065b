#!/usr/bin/env bash
# Test of scripts/check-deps.sh: it passes on scripts/packages.txt, and fails,
# naming the package, on a copy of the list without libsundials-dev (the
# package whose absence once broke the README's setup on a fresh machine).
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

"$root/scripts/check-deps.sh" >"$work/full.out" 2>&1
rc=$?
cat "$work/full.out"
[ "$rc" -eq 0 ] || fail "check-deps.sh fails on scripts/packages.txt (exit $rc)"

grep -vx 'libsundials-dev' "$root/scripts/packages.txt" >"$work/packages.txt"
grep -qx 'libsundials-dev' "$root/scripts/packages.txt" || fail "scripts/packages.txt does not list libsundials-dev"
"$root/scripts/check-deps.sh" --packages "$work/packages.txt" >"$work/cut.out" 2>&1
rc=$?
cat "$work/cut.out"
[ "$rc" -eq 1 ] || fail "check-deps.sh exits $rc without libsundials-dev (expected 1)"
grep -qE '^  libsundials-dev ' "$work/cut.out" || fail "check-deps.sh does not name libsundials-dev"
echo "PASS"
