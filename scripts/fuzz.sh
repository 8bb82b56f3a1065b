#!/usr/bin/env bash
# Fuzzes the scenario loader (fuzz/fuzz_scenario.cpp, libFuzzer + ASan + UBSan)
# for FUZZ_SECONDS (default 60) from a scratch corpus seeded with
# examples/*.yaml. Builds with clang in build-fuzz/ (override with BUILD_DIR).
# Fails on any crash, leak, timeout, out-of-memory or sanitizer report; the
# offending input is kept in BUILD_DIR/artifacts/ and printed in the log.
#
#   scripts/fuzz.sh                  # fuzz for FUZZ_SECONDS
#   scripts/fuzz.sh FILE...          # only run the given inputs (reproduce a finding)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${BUILD_DIR:-$root/build-fuzz}"
jobs="${JOBS:-$(nproc)}"
seconds="${FUZZ_SECONDS:-60}"
"$root/scripts/install-deps.sh"
# -O1 -g1 (line tables) as in scripts/sanitize.sh: half the build time of -O2 -g.
CC="${CC:-clang}" CXX="${CXX:-clang++}" cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
  -DCONTRAIL_WERROR=ON \
  -DCONTRAIL_FUZZ=ON -DCONTRAIL_BUILD_TESTS=OFF -DCONTRAIL_BUILD_BENCHMARKS=OFF \
  -DCONTRAIL_BUILD_APPS=OFF -DCONTRAIL_BUILD_EXAMPLES=OFF
cmake --build "$build" -j "$jobs" --target fuzz_scenario
fuzzer="$build/fuzz/fuzz_scenario"

export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
if command -v llvm-symbolizer >/dev/null; then
  export ASAN_SYMBOLIZER_PATH="$(command -v llvm-symbolizer)"
fi
limits=(-rss_limit_mb=2048 -max_len=8192 -timeout=10)

if [ $# -gt 0 ]; then
  exec "$fuzzer" "${limits[@]}" "$@"
fi

# Scratch corpus: the examples, the past findings (fuzz/regressions/), and the paper's example with a few `#set`
# override lines (the harness applies `#set KEY=VALUE` comment lines as --set).
corpus="$build/corpus" artifacts="$build/artifacts" log="$build/fuzz.log"
rm -rf "$corpus" "$artifacts"
mkdir -p "$corpus" "$artifacts"
cp "$root"/examples/*.yaml "$corpus/"
cp "$root"/fuzz/regressions/*.yaml "$corpus/" 2>/dev/null || true  # past findings, replayed first
{
  cat "$root/examples/paper_cart_pendulum.yaml"
  printf '#set simulation.horizon=2\n#set controllers.cbr.J=[[400,0],[0,300]]\n#set reference.offset=[0, 1]\n'
} > "$corpus/paper_with_overrides.yaml"
# Expressions for the parser (the harness reads `#expr SOURCE` lines).
printf '%s\n' '#expr 9.8 + sin(t)' '#expr -x^2^-1 + min(t, 1 - x, 3) * avg(t, x)' \
  '#expr (t > 0.5 && x < 1.5 ? exp(-t) : sqrt(abs(x))) / (1 + t^2)' '#expr atan2(x, t) + rint(t) - sign(x) * log10(x)' \
  > "$corpus/expressions.yaml"

echo "fuzz: running fuzz_scenario for ${seconds} s (log: $log)"
set +e
"$fuzzer" "${limits[@]}" -max_total_time="$seconds" -print_final_stats=1 \
  -dict="$root/fuzz/scenario.dict" -artifact_prefix="$artifacts/" "$corpus" > "$log" 2>&1
rc=$?
set -e
grep -E '^#[0-9]+\s+(INITED|DONE|pulse)|^Done |^stat::' "$log" | tail -n 12 || true

runs=$(sed -n 's/^Done \([0-9]*\) runs in \([0-9]*\) second.*/\1/p' "$log" | tail -n 1)
[ -n "$runs" ] || runs=$(sed -n 's/^stat::number_of_executed_units: *\([0-9]*\).*/\1/p' "$log" | tail -n 1)
findings=$(find "$artifacts" -type f | wc -l)
if [ "$rc" -ne 0 ] || [ "$findings" -ne 0 ] || grep -qE 'ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error:' "$log"; then
  echo "fuzz: FAILED (exit $rc, $findings artifact(s) in $artifacts/): last 80 log lines:" >&2
  tail -n 80 "$log" >&2
  for f in "$artifacts"/*; do
    [ -f "$f" ] || continue
    echo "--- $f ($(wc -c < "$f") bytes), reproduce with: scripts/fuzz.sh $f" >&2
    head -c 2000 "$f" | cat -v >&2
    echo >&2
  done
  exit 1
fi
echo "fuzz: clean, ${runs:-?} executions in ${seconds} s, corpus $(find "$corpus" -type f | wc -l) inputs"
