#!/usr/bin/env bash
# Monte Carlo throughput and memory (issue 5), timed on the CLI:
#  1. throughput: the paper scenario, both controllers, rtol 1e-6 (atol 1e-8),
#     N samples on 1 and 2 threads: samples per second and the 2-thread
#     speed-up (median of RUNS runs); also with the contraction rate metric;
#  2. memory: peak RSS (GNU time) of a 1,000- and a 100,000-sample study. The
#     horizon is shortened (MEM_HORIZON, default 0.02 s) so that 100,000
#     samples finish in minutes; memory per sample does not depend on it
#     (per-sample results stream to disk, nothing per sample is kept).
# Usage: bench/montecarlo_bench.sh [path/to/contrail]
set -euo pipefail
bin="${1:-build/apps/contrail}"
N="${N:-200}"
RUNS="${RUNS:-3}"
MEM_HORIZON="${MEM_HORIZON:-0.02}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
common=(montecarlo --no-figures --set simulation.rtol=1e-6 --set simulation.atol=1e-8)

median() { sort -g | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }
wall() {  # wall seconds of one run
  local s e
  s=$(date +%s.%N)
  "$bin" "${common[@]}" "$@" --out "$tmp/out" 2>/dev/null
  e=$(date +%s.%N)
  echo "$e - $s" | bc -l
}

echo "machine: $(nproc) cores, $(lscpu | sed -n 's/^Model name:\s*//p'), load $(cut -d' ' -f1-3 /proc/loadavg)"
for stride in 0 10; do
  declare -A med=()
  for t in 1 2; do
    med[$t]=$(for r in $(seq "$RUNS"); do wall --samples "$N" --threads "$t" --set metrics.contraction_stride=$stride; done | median)
  done
  rate1=$(echo "$N / ${med[1]}" | bc -l)
  rate2=$(echo "$N / ${med[2]}" | bc -l)
  printf 'throughput (contraction_stride %s): 1 thread %.1f samples/s, 2 threads %.1f samples/s, speed-up %.2f (N = %s, median of %s)\n' \
    "$stride" "$rate1" "$rate2" "$(echo "${med[1]} / ${med[2]}" | bc -l)" "$N" "$RUNS"
done
# Identical results whatever the thread count.
"$bin" "${common[@]}" --samples 50 --threads 1 --out "$tmp/a" 2>/dev/null
"$bin" "${common[@]}" --samples 50 --threads 2 --out "$tmp/b" 2>/dev/null
cmp -s "$tmp/a/samples.csv" "$tmp/b/samples.csv" && echo "samples.csv identical for 1 and 2 threads" || { echo "DIFFERENT"; exit 1; }
for n in 1000 100000; do
  /usr/bin/time -f "%M" -o "$tmp/rss" "$bin" "${common[@]}" --samples "$n" --threads 2 \
    --set simulation.horizon="$MEM_HORIZON" --set metrics.contraction_stride=0 --out "$tmp/m" 2>/dev/null
  echo "memory: $n samples (horizon $MEM_HORIZON s): peak RSS $(cat "$tmp/rss") KB"
done
