#!/usr/bin/env bash
# `contrail tune` timed on the CLI (issue 16; target: CBR on the paper's
# scenario with K = 16 plants within 60 s on 2 cores):
#  1. CBR (J, P diagonal, eps, N_g: 6 values) on the built-in paper scenario,
#     K = 16 plants, 200 evaluations, under |u_i| <= 30 000 (feasible) and
#     1 000 (infeasible: CBR's initial input is structural); wall time of the
#     whole process, median of RUNS runs, with the closed-loop runs it used;
#  2. the baseline in the same run: one Monte Carlo study of the same 16
#     plants with CBR alone (`contrail montecarlo --samples 16`), so that the
#     tuner's cost reads as a number of such studies;
#  3. LBR (lambda, kappa, eps_h) under 1 000, once (its cost depends on where
#     the search goes: a small eps_h makes its runs stiff).
# Usage: bench/tune_bench.sh [path/to/contrail]
set -euo pipefail
bin="${1:-build/apps/contrail}"
RUNS="${RUNS:-3}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
median() { sort -g | awk '{a[NR]=$1} END {if (NR) print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }
timed() {  # prints the wall seconds of "$@"
  local s e
  s=$(date +%s.%N)
  "$@" >/dev/null 2>&1 || true
  e=$(date +%s.%N)
  echo "$e - $s" | bc -l
}
runs_of() { python3 -c "import json,sys; j=json.load(open(sys.argv[1])); print(j['evaluations'], j['closed_loop_runs'], j['feasible'])" "$1"; }

echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')"
for U in 30000 1000; do
  for r in $(seq "$RUNS"); do
    timed "$bin" tune --controller cbr --samples 16 --input-limit "$U" --threads 2 --no-figures -q --out "$tmp/cbr"
  done | median | awk -v u="$U" '{printf "tune cbr, K = 16, U = %-6s       %.2f s (median)", u, $1}'
  read -r ev runs feas < <(runs_of "$tmp/cbr/tune.json")
  echo "   $ev evaluations, $runs closed-loop runs, feasible: $feas"
done
for r in $(seq "$RUNS"); do
  timed "$bin" montecarlo --samples 16 --threads 2 --no-figures --set 'controllers=[{name: cbr, type: cbr_direct}]' \
    --out "$tmp/mc"
done | median | awk '{printf "baseline: montecarlo, 16 plants, CBR  %.2f s (median)\n", $1}'
t=$(timed "$bin" tune --controller lbr --samples 16 --input-limit 1000 --threads 2 --no-figures -q --out "$tmp/lbr")
read -r ev runs feas < <(runs_of "$tmp/lbr/tune.json")
printf "tune lbr, K = 16, U = 1000 (once)     %.2f s   %s evaluations, %s closed-loop runs, feasible: %s\n" \
  "$t" "$ev" "$runs" "$feas"
