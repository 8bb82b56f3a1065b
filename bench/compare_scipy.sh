#!/usr/bin/env bash
# contrail against a SciPy baseline (issue 5).
#
# Times `contrail run` on the paper scenario with only the direct CBR controller
# against bench/scipy_baseline.py (an independent numpy/scipy implementation of
# the same scenario) with three solve_ivp methods, all at the scenario's
# tolerances (rtol 1e-8, atol 1e-10):
#   LSODA : the headline (the loop is stiff; what an expert picks), SciPy's
#           finite-difference Jacobian;
#   BDF   : the second row, SciPy's finite-difference Jacobian;
#   RK45  : explicit Dormand-Prince 5(4), the method of the first baseline; kept
#           as a secondary row, run fewer times because it is slow (~25 s).
# It checks that every method gives the same tracking error as contrail, measures
# the accuracy every run reached against a tight reference, and prints the speed
# ratios and Markdown tables.
#
# Usage: bench/compare_scipy.sh [PATH/TO/contrail]   (default build/apps/contrail)
# Builds nothing. Environment knobs (defaults are the issue's):
#   CONTRAIL_RUNS=5     runs of each contrail configuration (median)
#   SCIPY_RUNS=3        runs of SciPy LSODA and of SciPy BDF (median)
#   SCIPY_RK45_RUNS=1   runs of SciPy RK45 (0 leaves the row out)
#   TOL=1e-4            agreement tolerance |e_contrail - e_scipy| for every method;
#   TOL_LSODA, TOL_BDF, TOL_RK45   override it for one method
#   REF_TOL=1e-9        agreement of contrail dopri5 at rtol 1e-12 with the reference
#   TARGET=300          the issue's target: contrail's simulation at least TARGET
#                       times faster than SciPy LSODA's solve_ivp
#   SCIPY_REF=FILE      reuse a reference (output of scipy_baseline.py --method Radau
#                       --rtol 1e-12 --atol 1e-14) instead of computing it (~15 s)
#   BENCH_SCENARIO=PATH  bench_scenario for the state-only row (default: bench/bench_scenario
#                       beside the binary's apps/ folder; the row is left out when there is none)
#   PYTHON=<python3 that has numpy and scipy>  (default /usr/bin/python3 when it has them;
#                       Debian's python3-numpy and python3-scipy, both in scripts/packages.txt)
#
# Two contrail configurations are timed:
#   dopri5   : --set simulation.integrator=dopri5, the same method family and
#              tolerances as RK45 (Dormand-Prince 5(4), rtol 1e-8, atol 1e-10);
#   default  : the scenario's own integrator (cvode_bdf), what a user gets.
# Ratios: contrail's whole process against each SciPy process, and contrail's
# simulation alone (wall_time_s in summary.json) against solve_ivp alone.
# wall_time_s covers more than solve_ivp does: at each of the 10 001 output
# samples contrail also evaluates the reference and reconstructs the input, and
# the run's observers update the metrics and record the row. The like-for-like
# row, "state only", times the same CVODE loop delivering the state alone on the
# grid into one array (bench_scenario's PaperScenario/0/2/8/0/2,
# SimulationOptions::state_only), which is what solve_ivp returns for t_eval.
#
# Accuracy reached: |e - e_ref| at t = 1, 2, 3, 5 s, e_ref from the script itself
# with Radau at rtol 1e-12, atol 1e-14 (the same right-hand side, so the
# difference is the integration error alone, not a difference between the two
# implementations of the model); one untimed contrail dopri5 run at rtol 1e-12,
# atol 1e-14 cross-checks that reference (within REF_TOL).
#
# Exit status: 0 when e agrees within the method's tolerance at t = 1, 2, 3, 5 s
# for every SciPy method and both contrail configurations and the reference
# cross-check holds, 1 when not, 2 on a setup or run failure. The speed target
# is reported ("met" / "not met"), it does not change the exit status.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
bin="${1:-build/apps/contrail}"
contrail_runs="${CONTRAIL_RUNS:-5}"
scipy_runs="${SCIPY_RUNS:-3}"
rk45_runs="${SCIPY_RK45_RUNS:-1}"
tol="${TOL:-1e-4}"
tol_lsoda="${TOL_LSODA:-$tol}"
tol_bdf="${TOL_BDF:-$tol}"
tol_rk45="${TOL_RK45:-$tol}"
ref_tol="${REF_TOL:-1e-9}"
target="${TARGET:-300}"

[[ -x "$bin" ]] || { echo "compare_scipy: no contrail binary at '$bin' (build it first)" >&2; exit 2; }
((scipy_runs >= 1)) || { echo "compare_scipy: SCIPY_RUNS must be at least 1" >&2; exit 2; }

# The python3 first on PATH may be a pyenv one without scipy; Debian's has it.
if [[ -z "${PYTHON:-}" ]]; then
  for cand in /usr/bin/python3 python3; do
    if "$cand" -c 'import numpy, scipy' 2>/dev/null; then PYTHON="$cand"; break; fi
  done
fi
[[ -n "${PYTHON:-}" ]] || { echo "compare_scipy: no python3 with numpy and scipy found (Debian: apt-get install python3-scipy)" >&2; exit 2; }

work="$(mktemp -d "${TMPDIR:-/tmp}/compare_scipy.XXXXXX")"
trap 'rm -rf "$work"' EXIT

# The scenario: the built-in paper example, CBR only, no contraction-rate sampling.
cbr_only='controllers=[{name: cbr, type: cbr_direct, J: 400, P: 400, eps: 4, geodesic: {steps: 10, rule: euler}}]'
common=(run --quiet --no-figures --set "$cbr_only" --set metrics.contraction_stride=0)

now() { date +%s.%N; }

# time_contrail LABEL RUNS [extra --set args...]
# Runs contrail RUNS times; appends "process_wall summary_wall" lines to
# $work/LABEL.times and keeps the last run's output folder as $work/LABEL.out.
time_contrail() {
  local label="$1" runs="$2"; shift 2
  local out="$work/$label.out"
  : > "$work/$label.times"
  for ((i = 0; i < runs; i++)); do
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

# time_scipy METHOD RUNS: RUNS runs of the baseline, each one JSON line (with the
# accuracy against the reference) plus the process wall measured here.
time_scipy() {
  local method="$1" runs="$2"
  : > "$work/scipy_$method.jsonl"
  for ((i = 0; i < runs; i++)); do
    local t0 t1
    t0="$(now)"
    "$PYTHON" "$here/scipy_baseline.py" --method "$method" --reference "$ref" > "$work/scipy.one" ||
      { echo "compare_scipy: scipy baseline ($method) failed" >&2; exit 2; }
    t1="$(now)"
    "$PYTHON" - "$t0" "$t1" "$work/scipy.one" >> "$work/scipy_$method.jsonl" <<'EOF'
import json, sys
d = json.load(open(sys.argv[3]))
d["wall_process_s"] = float(sys.argv[2]) - float(sys.argv[1])
print(json.dumps(d))
EOF
  done
}

echo "compare_scipy: contrail = $bin, python = $PYTHON, runs: contrail $contrail_runs, scipy LSODA/BDF $scipy_runs, RK45 $rk45_runs" >&2
echo "compare_scipy: command (dopri5): $bin ${common[*]} --out DIR --set simulation.integrator=dopri5" >&2
echo "compare_scipy: command (scipy):  $PYTHON $here/scipy_baseline.py --method METHOD --reference REF.json" >&2

time_contrail dopri5 "$contrail_runs" --set simulation.integrator=dopri5
time_contrail default "$contrail_runs"
# Untimed: the cross-check of the reference by the independent implementation.
time_contrail dopri5_tight 1 --set simulation.integrator=dopri5 --set simulation.rtol=1e-12 --set simulation.atol=1e-14

if [[ -n "${SCIPY_REF:-}" ]]; then
  ref="$SCIPY_REF"
  [[ -r "$ref" ]] || { echo "compare_scipy: SCIPY_REF '$ref' not readable" >&2; exit 2; }
else
  ref="$work/reference.json"
  echo "compare_scipy: reference: scipy_baseline.py --method Radau --rtol 1e-12 --atol 1e-14" >&2
  "$PYTHON" "$here/scipy_baseline.py" --method Radau --rtol 1e-12 --atol 1e-14 > "$ref" ||
    { echo "compare_scipy: reference run failed" >&2; exit 2; }
fi

methods=(LSODA BDF)
time_scipy LSODA "$scipy_runs"
# The state-only simulation, right after LSODA (the same spell of a noisy machine).
bench_scenario="${BENCH_SCENARIO:-$(dirname "$bin")/../bench/bench_scenario}"
: > "$work/state_only.json"
if [[ -x "$bench_scenario" ]]; then
  echo "compare_scipy: command (state only): $bench_scenario --benchmark_filter='PaperScenario/0/2/8/0/2\$'" \
    "--benchmark_repetitions=$contrail_runs" >&2
  "$bench_scenario" --benchmark_filter='PaperScenario/0/2/8/0/2$' --benchmark_repetitions="$contrail_runs" \
    --benchmark_report_aggregates_only=true --benchmark_format=json > "$work/state_only.json" 2> /dev/null ||
    { echo "compare_scipy: $bench_scenario failed" >&2; exit 2; }
else
  echo "compare_scipy: no bench_scenario at '$bench_scenario' (build with -DCONTRAIL_BUILD_BENCHMARKS=ON): no state-only row" >&2
fi
time_scipy BDF "$scipy_runs"
if ((rk45_runs > 0)); then
  time_scipy RK45 "$rk45_runs"
  methods+=(RK45)
fi

# Medians, accuracy, agreement, ratios, tables.
"$PYTHON" - "$work" "$ref" "$target" "$ref_tol" "LSODA=$tol_lsoda" "BDF=$tol_bdf" "RK45=$tol_rk45" "${methods[@]}" <<'EOF'
import csv, json, statistics, sys

work, ref_path, target, ref_tol = sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4])
tols = {k: float(v) for k, v in (a.split("=") for a in sys.argv[5:8])}
methods = sys.argv[8:]
REPORT_TIMES = ("1", "2", "3", "5")
OLD_TARGET = 100   # the first baseline's target, against RK45

ref = json.load(open(ref_path))
e_ref = ref["e"]
ref_label = f"{ref['method']} rtol {ref['rtol']:g}, atol {ref['atol']:g}"

def dmax(a, b):
    return max(abs(a[i] - b[i]) for i in range(2))

scipy = {}
for m in methods:
    runs = [json.loads(line) for line in open(f"{work}/scipy_{m}.jsonl")]
    last = runs[-1]   # deterministic: every run gives the same e and counters
    scipy[m] = dict(n=len(runs), last=last, e=last["e"],
                    proc=statistics.median(r["wall_process_s"] for r in runs),
                    solve=statistics.median(r["wall_solve_s"] for r in runs),
                    total=statistics.median(r["wall_total_s"] for r in runs),
                    acc={t: dmax(last["e"][t], e_ref[t]) for t in REPORT_TIMES})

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

contrail = {}
for label in ("dopri5", "default", "dopri5_tight"):
    times = [tuple(map(float, l.split())) for l in open(f"{work}/{label}.times")]
    summary = json.load(open(f"{work}/{label}.out/cbr/summary.json"))
    e = contrail_e(label)
    contrail[label] = dict(proc=statistics.median(t[0] for t in times),
                           sim=statistics.median(t[1] for t in times), e=e,
                           method=summary["integrator"]["method"], stats=summary["stats"],
                           acc={t: dmax(e[t], e_ref[t]) for t in REPORT_TIMES})
timed = ("dopri5", "default")

# The state alone on the grid (bench_scenario), when it ran: its median time.
state_only = None
text = open(f"{work}/state_only.json").read()
if text.strip():
    for b in json.loads(text)["benchmarks"]:
        if b.get("aggregate_name") == "median":
            scale = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}[b["time_unit"]]
            state_only = dict(sim=b["real_time"] * scale, n=b.get("repetitions", 0), rhs=b.get("rhs_evals"), err=b.get("err"))

ok = True
agreement = {}
for m in methods:
    for c in timed:
        diffs = {t: dmax(contrail[c]["e"][t], scipy[m]["e"][t]) for t in REPORT_TIMES}
        good = all(d <= tols[m] for d in diffs.values())
        ok &= good
        agreement[(m, c)] = (diffs, good)
ref_check = max(contrail["dopri5_tight"]["acc"].values())
ref_ok = ref_check <= ref_tol
ok &= ref_ok

s0 = next(iter(scipy.values()))["last"]
print(f"python {s0['python']}, numpy {s0['numpy']}, scipy {s0['scipy']}; every SciPy method at rtol "
      f"{s0['rtol']:g}, atol {s0['atol']:g}, Jacobian of the implicit ones by SciPy's finite differences")
for m, s in scipy.items():
    l = s["last"]
    print(f"SciPy {m} (median of {s['n']}): process {s['proc']:.3f} s, solve_ivp {s['solve']:.3f} s, "
          f"script total {s['total']:.3f} s; nfev {l['nfev']}, njev {l['njev']}, nlu {l['nlu']}, "
          f"rhs calls {l['rhs_calls']}; max |e - e_ref| {max(s['acc'].values()):.1e}")
for label in timed:
    r = contrail[label]
    print(f"contrail {label} ({r['method']}, median of {len(open(f'{work}/{label}.times').readlines())}): "
          f"process {r['proc']:.4f} s, simulation (summary wall_time_s) {r['sim']:.4f} s, "
          f"rhs evaluations {r['stats']['rhs_evaluations']}; max |e - e_ref| {max(r['acc'].values()):.1e}")
if state_only:
    print(f"contrail cvode_bdf, state only (bench_scenario, median of {state_only['n']}): simulation "
          f"{state_only['sim']:.4f} s, rhs evaluations {state_only['rhs']:.0f}; max |e - e_ref(dopri5 rtol 1e-12)| "
          f"{state_only['err']:.1e}")
print(f"reference: scipy_baseline.py {ref_label} ({ref['rhs_calls']} rhs calls, solve_ivp "
      f"{ref['wall_solve_s']:.1f} s); cross-check, contrail dopri5 at rtol 1e-12, atol 1e-14: "
      f"max |e - e_ref| {ref_check:.1e} (tolerance {ref_tol:g}: {'ok' if ref_ok else 'FAILED'})")

def verdict(x, goal):
    return "met" if x >= goal else "not met"

print()
print("| SciPy method | SciPy process [s] | SciPy solve_ivp [s] | contrail integrator | contrail process [s] "
      "| contrail simulation [s] | ratio, process | ratio, simulation / solve_ivp | target |")
print("|---|---:|---:|---|---:|---:|---:|---:|---|")
for m, s in scipy.items():
    for c in timed:
        r = contrail[c]
        rp, rs = s["proc"] / r["proc"], s["solve"] / r["sim"]
        if m == "LSODA":
            goal = f">= {target:g}x (simulation): {verdict(rs, target)}"
        elif m == "RK45":
            goal = f"old >= {OLD_TARGET}x (simulation / process): {verdict(rs, OLD_TARGET)} / {verdict(rp, OLD_TARGET)}"
        else:
            goal = "-"
        print(f"| {m} (median of {s['n']}) | {s['proc']:.2f} | {s['solve']:.3f} | {r['method']} "
              f"| {r['proc']:.4f} | {r['sim']:.4f} | {rp:.0f}x | {rs:.0f}x | {goal} |")
    if state_only:
        rs = s["solve"] / state_only["sim"]
        goal = f">= {target:g}x (the state alone): {verdict(rs, target)}" if m == "LSODA" else "-"
        print(f"| {m} (median of {s['n']}) | {s['proc']:.2f} | {s['solve']:.3f} | cvode_bdf, state only "
              f"| | {state_only['sim']:.4f} | | {rs:.0f}x | {goal} |")

print()
print("Work per solve: SciPy nfev / njev / nlu / every rhs call (FD Jacobian included); contrail rhs evaluations.")
print()
print("| run | nfev | njev | nlu | rhs calls |")
print("|---|---:|---:|---:|---:|")
for m, s in scipy.items():
    l = s["last"]
    print(f"| SciPy {m} | {l['nfev']} | {l['njev']} | {l['nlu']} | {l['rhs_calls']} |")
for c in timed:
    print(f"| contrail {contrail[c]['method']} | | | | {contrail[c]['stats']['rhs_evaluations']} |")

print()
print(f"Accuracy reached, |e - e_ref| (max over the 2 coordinates), e_ref from {ref_label}:")
print()
cols = [f"SciPy {m}" for m in scipy] + [f"contrail {contrail[c]['method']}" for c in timed] \
       + ["contrail dopri5 rtol 1e-12"]
print("| t [s] | e_ref (e_1, e_2) | " + " | ".join(cols) + " |")
print("|---:|---|" + "---:|" * len(cols))
fmt = lambda v: f"{v[0]:.9f}, {v[1]:.9f}"
for t in REPORT_TIMES:
    vals = [scipy[m]["acc"][t] for m in scipy] + [contrail[c]["acc"][t] for c in (*timed, "dopri5_tight")]
    print(f"| {t} | {fmt(e_ref[t])} | " + " | ".join(f"{v:.1e}" for v in vals) + " |")

print()
print("e at the report times (e_1, e_2):")
print()
cols = [f"SciPy {m}" for m in scipy] + [f"contrail {contrail[c]['method']}" for c in timed]
print("| t [s] | " + " | ".join(cols) + " |")
print("|---:|" + "---|" * len(cols))
for t in REPORT_TIMES:
    vals = [scipy[m]["e"][t] for m in scipy] + [contrail[c]["e"][t] for c in timed]
    print(f"| {t} | " + " | ".join(fmt(v) for v in vals) + " |")

print()
print("Agreement, |e_contrail - e_scipy| (max over the 2 coordinates):")
print()
print("| SciPy method | contrail integrator | " + " | ".join(f"t = {t} s" for t in REPORT_TIMES)
      + " | tolerance | agreement |")
print("|---|---|" + "---:|" * len(REPORT_TIMES) + "---:|---|")
for (m, c), (diffs, good) in agreement.items():
    print(f"| {m} | {contrail[c]['method']} | " + " | ".join(f"{diffs[t]:.1e}" for t in REPORT_TIMES)
          + f" | {tols[m]:g} | {'ok' if good else 'FAILED'} |")

print()
if "LSODA" in scipy:
    for c in timed:
        rs = scipy["LSODA"]["solve"] / contrail[c]["sim"]
        print(f"target: contrail {contrail[c]['method']} simulation {rs:.0f}x faster than SciPy LSODA's "
              f"solve_ivp, >= {target:g}x: {verdict(rs, target)}")
    if state_only:
        rs = scipy["LSODA"]["solve"] / state_only["sim"]
        print(f"target, like for like: contrail cvode_bdf, the state alone on the grid, {rs:.0f}x faster than "
              f"SciPy LSODA's solve_ivp, >= {target:g}x: {verdict(rs, target)}")
print("agreement: " + ("ok" if ok else "FAILED") + " (" +
      ", ".join(f"{m}/{contrail[c]['method']}: {'ok' if g else 'FAILED'}" for (m, c), (_, g) in agreement.items())
      + f", reference cross-check: {'ok' if ref_ok else 'FAILED'})")
sys.exit(0 if ok else 1)
EOF
