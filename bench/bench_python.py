#!/usr/bin/env python3
"""Benchmark of contrail's Python bindings against the CLI and their targets (not a unit test).

    PYTHONPATH=build/python /usr/bin/python3 bench/bench_python.py [--cli build/apps/contrail] [--repeats 7]

Measures, in one run, the median over --repeats of:

(a) contrail.run() of the paper scenario (both controllers) against `contrail run --no-figures`:
    the simulation time (the sum over the controllers of summary.json's wall_time_s, the same
    field in RunResult.summary) from Python and from the CLI, their ratio (target: Python within
    1.2x of the CLI), and the whole-call wall time of contrail.run() beside that of the CLI process
    (which also starts a process and writes its CSVs; both also synthesise each run's contraction
    metric after the simulation); Python and CLI runs alternate so that both see the same load;
    --threads (default 1: the controllers one after the other) is passed to both;
(b) Controller.compute() called from a Python loop, per call [us] (target <= 3 us; the C++ step
    itself costs about 0.5 us for CBR, bench/bench_control.cpp);
(c) batch model evaluation of 10 000 random states: model.N(Q), model.h(Q, QD) and
    model.forward_dynamics(Q, QD, U) [ms] (target <= 5 ms each).

Prints a table of the medians (and minima) with the targets and exits 0 whatever the outcome (a miss is
reported, not failed). On a loaded or small machine the timings are noisy: compare runs made
under the same load (bench/RESULTS.md).
"""

import argparse
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

import contrail

BATCH = 10_000


def median(values):
    return statistics.median(values) if values else float("nan")


def bench_run(scenario, cli, repeats, threads):
    """(a) contrail.run() against the CLI; returns a dict of lists of samples [s]."""
    out = {"py_sim": [], "py_call": [], "cli_sim": [], "cli_call": [], "py_per": {}, "cli_per": {}}
    tmp = tempfile.mkdtemp(prefix="contrail-bench-")
    try:
        cmd = None
        if cli:
            cmd = [cli, "run", "--no-figures", "--quiet", "--threads", str(threads), "--out",
                   os.path.join(tmp, "run")]
        # Warm-up: load the library, page in the CLI.
        contrail.run(scenario, threads=threads)
        if cmd:
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        for k in range(repeats):
            order = ("py", "cli") if k % 2 == 0 else ("cli", "py")
            for who in order:
                if who == "py":
                    t0 = time.perf_counter()
                    results = contrail.run(scenario, threads=threads)
                    out["py_call"].append(time.perf_counter() - t0)
                    bad = [r.name for r in results.values() if not r.ok]
                    if bad:
                        raise SystemExit(f"contrail.run: {', '.join(bad)} did not finish")
                    per = {r.name: r.summary["wall_time_s"] for r in results.values()}
                    out["py_sim"].append(sum(per.values()))
                    for name, v in per.items():
                        out["py_per"].setdefault(name, []).append(v)
                elif cmd:
                    t0 = time.perf_counter()
                    proc = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
                    out["cli_call"].append(time.perf_counter() - t0)
                    if proc.returncode != 0:
                        raise SystemExit(f"{' '.join(cmd)}: exit {proc.returncode}\n{proc.stderr}")
                    per = {}
                    for name in scenario.controllers:
                        with open(os.path.join(tmp, "run", name, "summary.json")) as f:
                            per[name] = json.load(f)["wall_time_s"]
                    out["cli_sim"].append(sum(per.values()))
                    for name, v in per.items():
                        out["cli_per"].setdefault(name, []).append(v)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return out


def bench_compute(scenario, repeats, calls):
    """(b) Controller.compute() from a Python loop; returns {controller: [us per call, ...]}."""
    t = 0.3
    qr, qrd, qrdd = scenario.reference(t)
    # A state off the reference (as the C++ benchmark: e of the order of the initial error).
    q = np.asarray(qr) + np.array([2.0, 0.5])[: scenario.dof]
    qd = np.asarray(qrd) + 0.1
    out = {}
    for name in scenario.controllers:
        ctrl = scenario.controller(name)
        compute = ctrl.compute
        for _ in range(1000):  # warm-up
            compute(t, q, qd, qr, qrd, qrdd)
        samples = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            for _ in range(calls):
                compute(t, q, qd, qr, qrd, qrdd)
            samples.append((time.perf_counter() - t0) / calls * 1e6)
        out[name] = samples
    return out


def bench_batch(scenario, repeats, inner):
    """(c) batch model evaluation of BATCH random states; returns {what: [ms per call, ...]}."""
    model = scenario.model
    n = model.dof
    rng = np.random.default_rng(1)
    Q = rng.uniform(-np.pi, np.pi, (BATCH, n))
    QD = rng.uniform(-2.0, 2.0, (BATCH, n))
    U = rng.uniform(-20.0, 20.0, (BATCH, n))
    cases = {
        "model.N(Q)": (model.N, (Q,)),
        "model.h(Q, QD)": (model.h, (Q, QD)),
        "model.forward_dynamics(Q, QD, U)": (model.forward_dynamics, (Q, QD, U)),
    }
    out = {}
    for what, (fn, args) in cases.items():
        r = fn(*args)  # warm-up, and a check of the shape
        expected = (BATCH, n, n) if what.startswith("model.N") else (BATCH, n)
        if r.shape != expected:
            raise SystemExit(f"{what}: shape {r.shape}, expected {expected}")
        samples = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            for _ in range(inner):
                fn(*args)
            samples.append((time.perf_counter() - t0) / inner * 1e3)
        out[what] = samples
    return out


def main():
    ap = argparse.ArgumentParser(description="Benchmark of contrail's Python bindings (see the docstring).")
    ap.add_argument("--cli", default=os.path.join("build", "apps", "contrail"), help="the contrail CLI binary")
    ap.add_argument("--repeats", type=int, default=7, help="repeats; medians are reported (default 7)")
    ap.add_argument("--threads", type=int, default=1,
                    help="controllers simulated at once in (a), Python and CLI alike (default 1: one after the "
                         "other, the least noisy on a small machine; 0: one thread per controller)")
    ap.add_argument("--calls", type=int, default=20_000, help="compute() calls per repeat in (b)")
    args = ap.parse_args()
    repeats = max(1, args.repeats)

    cli = args.cli if os.path.isfile(args.cli) and os.access(args.cli, os.X_OK) else None
    print(f"contrail {contrail.__version__} ({os.path.dirname(contrail.__file__)}), Python {platform.python_version()}, "
          f"numpy {np.__version__}")
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}; "
          f"repeats {repeats}")
    if cli is None:
        print(f"CLI {args.cli!r} not found: (a) measures Python alone (give --cli PATH)")

    scenario = contrail.load_scenario(None)
    start = time.perf_counter()
    a = bench_run(scenario, cli, repeats, args.threads)
    b = bench_compute(scenario, repeats, max(1, args.calls))
    c = bench_batch(scenario, repeats, inner=5)
    elapsed = time.perf_counter() - start

    rows = []  # (what, median, min, unit, target text, met: True / False / None)
    def row(what, samples, scale, unit, target="", limit=None):
        m = median(samples) * scale
        rows.append((what, m, min(samples) * scale, unit, target, None if limit is None else m <= limit))

    for name in scenario.controllers:
        row(f"(a) run: {name} simulation, Python", a["py_per"][name], 1e3, "ms")
        if cli:
            row(f"(a) run: {name} simulation, CLI", a["cli_per"][name], 1e3, "ms")
    row("(a) run: simulation (sum), Python", a["py_sim"], 1e3, "ms")
    if cli:
        row("(a) run: simulation (sum), CLI", a["cli_sim"], 1e3, "ms")
        ratio = median(a["py_sim"]) / median(a["cli_sim"])
        ratio_min = min(a["py_sim"]) / min(a["cli_sim"])
        rows.append(("(a) run: Python / CLI simulation", ratio, ratio_min, "x", "<= 1.2", ratio <= 1.2))
    row("(a) run: contrail.run() whole call", a["py_call"], 1e3, "ms")
    if cli:
        row("(a) run: CLI process (writes CSVs)", a["cli_call"], 1e3, "ms")
    for name, samples in b.items():
        row(f"(b) {name}.compute() from Python", samples, 1.0, "us", "<= 3 (C++ ~0.5)", 3.0)
    for what, samples in c.items():
        row(f"(c) {what}, {BATCH} states", samples, 1.0, "ms", "<= 5", 5.0)

    width = max(len(r[0]) for r in rows)
    print()
    print(f"{'measure':{width}s}  {'median':>9s} {'min':>9s} {'unit':4s}  {'target (median)':16s} verdict")
    for what, value, low, unit, target, met in rows:
        verdict = "" if met is None else ("met" if met else "MISSED")
        print(f"{what:{width}s}  {value:>9.4g} {low:>9.4g} {unit:4s}  {target:16s} {verdict}")
    missed = [r[0] for r in rows if r[5] is False]
    print(f"\n{len(missed)} target(s) missed" + (": " + "; ".join(missed) if missed else "")
          + f"; {elapsed:.1f} s, load average now {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
