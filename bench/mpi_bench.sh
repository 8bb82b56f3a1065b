#!/usr/bin/env bash
# Studies shared among MPI ranks (issue 15), timed on the CLI:
#  1. speed-up: the Monte Carlo of the paper scenario (both controllers, as
#     shipped: rtol 1e-6 with the contraction figures), N samples, on
#     1 rank x 1 thread, 1 rank x 2 threads and 2 ranks x 1 thread
#     (mpirun), RUNS runs of each, interleaved; medians of the whole
#     command's wall time, and the speed-ups against 1 x 1;
#  2. the share of the workers' time outside the closed-loop runs on a BIG-
#     sample study (default 10 000) on 2 ranks x 1 thread and on 1 rank x 2
#     threads, figures included: summary.json's timing block
#     (outside_runs_fraction = 1 - busy_s / (total_time_s x ranks x threads)).
#  3. the files of 2 ranks equal those of 1 x 1 (all but the timing block).
# Usage: bench/mpi_bench.sh [path/to/contrail]   (N, RUNS, BIG override)
set -euo pipefail
bin="$(realpath "${1:-build/apps/contrail}")"
N="${N:-400}"
RUNS="${RUNS:-5}"
BIG="${BIG:-10000}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
mpirun=(mpirun -n 2 --bind-to none)

run() {  # run RANKS THREADS OUT ARGS...: prints the command's wall seconds
  local ranks="$1" threads="$2" out="$3"
  shift 3
  local pre=()
  [ "$ranks" -gt 1 ] && pre=("${mpirun[@]}")
  local s e
  s=$(date +%s.%N)
  "${pre[@]}" "$bin" montecarlo --threads "$threads" --out "$out" "$@" 2>/dev/null
  e=$(date +%s.%N)
  python3 -c "print($e - $s)"
}
median() { python3 -c 'import sys, statistics; print(statistics.median(float(x) for x in sys.stdin.read().split()))'; }
field() { python3 -c "import json, sys; print(json.load(open('$1'))['timing']['$2'])"; }

echo "machine: $(nproc) cores, $(lscpu | sed -n 's/^Model name:\s*//p'), load $(cut -d' ' -f1-3 /proc/loadavg)"
echo "contrail: $bin; mpirun: $(mpirun --version | head -1)"
declare -A t11 t12 t21
for r in $(seq "$RUNS"); do
  t11[$r]=$(run 1 1 "$tmp/a" --samples "$N")
  t12[$r]=$(run 1 2 "$tmp/b" --samples "$N")
  t21[$r]=$(run 2 1 "$tmp/c" --samples "$N")
done
m11=$(printf '%s\n' "${t11[@]}" | median)
m12=$(printf '%s\n' "${t12[@]}" | median)
m21=$(printf '%s\n' "${t21[@]}" | median)
python3 - "$N" "$RUNS" "$m11" "$m12" "$m21" <<'PY'
import sys
n, runs, a, b, c = int(sys.argv[1]), int(sys.argv[2]), *map(float, sys.argv[3:])
print(f"speed-up, {n} samples, median of {runs} (whole command):")
print(f"  1 rank  x 1 thread : {a:7.2f} s  {n / a:6.1f} samples/s")
print(f"  1 rank  x 2 threads: {b:7.2f} s  {n / b:6.1f} samples/s  speed-up {a / b:.2f}")
print(f"  2 ranks x 1 thread : {c:7.2f} s  {n / c:6.1f} samples/s  speed-up {a / c:.2f}")
PY
# The same files (the last runs of each): all but summary.json's timing block.
python3 - "$tmp/a" "$tmp/c" <<'PY'
import json, os, sys, filecmp
a, c = sys.argv[1:]
same = True
for root, _, files in os.walk(a):
    for f in files:
        p = os.path.relpath(os.path.join(root, f), a)
        if p == "summary.json":
            x, y = (json.load(open(os.path.join(d, p))) for d in (a, c))
            x.pop("timing"), y.pop("timing")
            same = same and x == y
        else:
            same = same and filecmp.cmp(os.path.join(a, p), os.path.join(c, p), shallow=False)
print("files of 2 ranks equal those of 1 x 1 (but timing):", same)
PY
for cfg in "2 1" "1 2"; do
  set -- $cfg
  w=$(run "$1" "$2" "$tmp/big" --samples "$BIG")
  printf '%s samples on %s rank(s) x %s thread(s): %.1f s, %.1f samples/s; study %.1f s of %.1f s; busy %.1f s; outside the runs: %.2f%%\n' \
    "$BIG" "$1" "$2" "$w" "$(python3 -c "print($BIG / $w)")" "$(field "$tmp/big/summary.json" wall_time_s)" \
    "$(field "$tmp/big/summary.json" total_time_s)" "$(field "$tmp/big/summary.json" busy_s)" \
    "$(python3 -c "print(100 * $(field "$tmp/big/summary.json" outside_runs_fraction))")"
done
