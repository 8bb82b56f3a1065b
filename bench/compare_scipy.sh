#!/usr/bin/env bash
# contrail against a SciPy baseline (issue 5).
#
# Times `contrail run` on the paper scenario with only the direct CBR controller
# against bench/scipy_baseline.py (an independent numpy/scipy implementation of
# the same scenario), checks that both give the same tracking error, and prints
# the speed ratios and a Markdown table.
#
# Usage: bench/compare_scipy.sh [PATH/TO/contrail]   (default build/apps/contrail)
# Builds nothing. Environment knobs (defaults are the issue's):
#   CONTRAIL_RUNS=5  SCIPY_RUNS=3  TOL=1e-4  PYTHON=<python3 that has scipy>
#
# Two contrail configurations are timed:
#   dopri5   : --set simulation.integrator=dopri5, the same method family and
#              tolerances as the baseline (Dormand-Prince 5(4), rtol 1e-8, atol 1e-10);
#   default  : the scenario's own integrator (cvode_bdf), what a user gets.
# Exit status: 0 when e agrees within TOL at t = 1, 2, 3, 5 s for both
# configurations, 1 when it does not, 2 on a setup or run failure.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
bin="${1:-build/apps/contrail}"
contrail_runs="${CONTRAIL_RUNS:-5}"
scipy_runs="${SCIPY_RUNS:-3}"
tol="${TOL:-1e-4}"

[[ -x "$bin" ]] || { echo "compare_scipy: no contrail binary at '$bin' (build it first)" >&2; exit 2; }

# The python3 first on PATH may be a pyenv one without scipy; Debian's has it.
if [[ -z "${PYTHON:-}" ]]; then
  for cand in /usr/bin/python3 python3; do
    if "$cand" -c 'import numpy, scipy' 2>/dev/null; then PYTHON="$cand"; break; fi
  done
fi
[[ -n "${PYTHON:-}" ]] || { echo "compare_scipy: no python3 with numpy and scipy found" >&2; exit 2; }

work="$(mktemp -d "${TMPDIR:-/tmp}/compare_scipy.XXXXXX")"
trap 'rm -rf "$work"' EXIT

# The scenario: the built-in paper example, CBR only, no contraction-rate sampling.
cbr_only='controllers=[{name: cbr, type: cbr_direct, J: 400, P: 400, eps: 4, geodesic: {steps: 10, rule: euler}}]'
common=(run --quiet --no-figures --set "$cbr_only" --set metrics.contraction_stride=0)

now() { date +%s.%N; }

# time_contrail LABEL [extra --set args...]
# Runs contrail $contrail_runs times; appends "process_wall summary_wall" lines to
# $work/LABEL.times and keeps the last run's output folder as $work/LABEL.out.
time_contrail() {
  local label="$1"; shift
  local out="$work/$label.out"
  : > "$work/$label.times"
  for ((i = 0; i < contrail_runs; i++)); do
    rm -rf "$out"
    local t0 t1
    t0="$(now)"
    "$bin" "${common[@]}" --out "$out" "$@" || { echo "compare_scipy: contrail ($label) failed" >&2; exit 2; }
    t1="$(now)"
    "$PYTHON" - "$t0" "$t1" "$out/cbr/summary.json" >> "$work/$label.times" <<'EOF'
import json, sys
t0, t1, path = float(sys.argv[1]), float(sys.argv[2]), sys.argv[3]
print(t1 - t0, json.load(open(path))["wall_time_s"])
EOF
  done
}

echo "compare_scipy: contrail = $bin, python = $PYTHON, runs: contrail $contrail_runs, scipy $scipy_runs" >&2
echo "compare_scipy: command (dopri5): $bin ${common[*]} --out DIR --set simulation.integrator=dopri5" >&2

time_contrail dopri5 --set simulation.integrator=dopri5
time_contrail default

# SciPy: $scipy_runs runs, each one JSON line plus the process wall measured here.
: > "$work/scipy.jsonl"
for ((i = 0; i < scipy_runs; i++)); do
  t0="$(now)"
  "$PYTHON" "$here/scipy_baseline.py" > "$work/scipy.one" || { echo "compare_scipy: scipy baseline failed" >&2; exit 2; }
  t1="$(now)"
  "$PYTHON" - "$t0" "$t1" "$work/scipy.one" >> "$work/scipy.jsonl" <<'EOF'
import json, sys
d = json.load(open(sys.argv[3]))
d["wall_process_s"] = float(sys.argv[2]) - float(sys.argv[1])
print(json.dumps(d))
EOF
done

# Medians, agreement, ratios, table.
"$PYTHON" - "$work" "$tol" <<'EOF'
import csv, json, statistics, sys

work, tol = sys.argv[1], float(sys.argv[2])
REPORT_TIMES = ("1", "2", "3", "5")

scipy = [json.loads(line) for line in open(f"{work}/scipy.jsonl")]
e_scipy = scipy[-1]["e"]   # deterministic: every run gives the same e
sc_proc = statistics.median(r["wall_process_s"] for r in scipy)
sc_solve = statistics.median(r["wall_solve_s"] for r in scipy)
sc_total = statistics.median(r["wall_total_s"] for r in scipy)

def contrail_e(label):
    """e_1, e_2 at the report times from trajectory.csv (1 ms grid)."""
    wanted = {round(float(t) * 1000): t for t in REPORT_TIMES}
    found = {}
    with open(f"{work}/{label}.out/cbr/trajectory.csv") as f:
        for row in csv.DictReader(f):
            k = round(float(row["t"]) * 1000)
            if k in wanted:
                found[wanted[k]] = [float(row["e_1"]), float(row["e_2"])]
    return found

ok = True
results = {}
for label in ("dopri5", "default"):
    times = [tuple(map(float, l.split())) for l in open(f"{work}/{label}.times")]
    proc = statistics.median(t[0] for t in times)
    sim = statistics.median(t[1] for t in times)
    summary = json.load(open(f"{work}/{label}.out/cbr/summary.json"))
    e = contrail_e(label)
    diffs = {t: max(abs(e[t][i] - e_scipy[t][i]) for i in range(2)) for t in REPORT_TIMES}
    agree = all(d <= tol for d in diffs.values())
    ok &= agree
    results[label] = dict(proc=proc, sim=sim, e=e, diffs=diffs, agree=agree,
                          method=summary["integrator"]["method"], stats=summary["stats"])

print(f"SciPy RK45 (median of {len(scipy)}): process {sc_proc:.3f} s, solve_ivp {sc_solve:.3f} s, "
      f"script total {sc_total:.3f} s, nfev {scipy[-1]['nfev']}; "
      f"python {scipy[-1]['python']}, numpy {scipy[-1]['numpy']}, scipy {scipy[-1]['scipy']}")
for label, r in results.items():
    print(f"contrail {label} ({r['method']}, median): process {r['proc']:.4f} s, simulation "
          f"(summary wall_time_s) {r['sim']:.4f} s, rhs evaluations {r['stats']['rhs_evaluations']}; "
          f"ratio SciPy/contrail: process {sc_proc / r['proc']:.0f}x, solve {sc_solve / r['sim']:.0f}x")

print()
print("| contrail integrator | contrail process [s] | contrail simulation [s] | SciPy process [s] "
      "| SciPy solve_ivp [s] | ratio, process | ratio, solve | target >= 100x (solve / process) |")
print("|---|---:|---:|---:|---:|---:|---:|---|")
for label, r in results.items():
    rp, rs = sc_proc / r["proc"], sc_solve / r["sim"]
    verdict = lambda x: "met" if x >= 100 else "not met"
    print(f"| {r['method']} | {r['proc']:.4f} | {r['sim']:.4f} | {sc_proc:.2f} | {sc_solve:.2f} "
          f"| {rp:.0f}x | {rs:.0f}x | {verdict(rs)} / {verdict(rp)} |")

print()
print(f"Agreement, |e_contrail - e_scipy| (max over the 2 coordinates), tolerance {tol:g}:")
print()
print("| t [s] | e_scipy (e_1, e_2) | e_contrail dopri5 | diff dopri5 | e_contrail cvode_bdf | diff cvode_bdf |")
print("|---:|---|---|---:|---|---:|")
for t in REPORT_TIMES:
    d5, dd = results["dopri5"], results["default"]
    fmt = lambda v: f"{v[0]:.9f}, {v[1]:.9f}"
    print(f"| {t} | {fmt(e_scipy[t])} | {fmt(d5['e'][t])} | {d5['diffs'][t]:.1e} "
          f"| {fmt(dd['e'][t])} | {dd['diffs'][t]:.1e} |")
print()
print("agreement: " + ("ok" if ok else "FAILED") + " (" +
      ", ".join(f"{l}: {'ok' if r['agree'] else 'FAILED'}" for l, r in results.items()) + ")")
sys.exit(0 if ok else 1)
EOF
