#!/usr/bin/env python3
"""The paper's comparison, CBR against LBR, from Python: Figs. 3-5 and a Monte Carlo study.

Runs both controllers of the built-in scenario (the paper's cart with an
inverted pendulum, examples/paper_cart_pendulum.yaml), draws the three
figures that `contrail run` renders with gnuplot (src/plot/figures.cpp):

* fig3_tracking.png: Fig. 3, q_i and the reference q*_i against t;
* fig4_errors.png:   Fig. 4, the tracking errors e_i, full run | zoom after
  the transient (y-range of the steady state t >= t_a);
* fig5_inputs.png:   Fig. 5, the inputs u_i, full run | zoom after CBR's
  initial spike;

then runs a Monte Carlo study over the declared uncertainty set (40 plants,
seed 1, 2 threads) and draws

* montecarlo_hist.png:     histograms of the steady-state RMS error of each
  coordinate over the samples, per controller;
* montecarlo_envelope.png: the band [min, max] of e_i(t) over the samples on
  the steady-state window [t_a, T];

and prints a table of the key metrics (docs/paper-reproduction.md has the
CLI's version of the same comparison). Takes a few seconds.

Run it from the repository root, against a build tree:

    PYTHONPATH=build/python /usr/bin/python3 examples/python/paper.py --out DIR

or, after `pip install --no-build-isolation ./python`, without PYTHONPATH.
The PNGs go to DIR (default results/python). Needs numpy and matplotlib.
"""

import argparse
import math
import os
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import contrail  # noqa: E402

ZOOM_START = 0.5  # [s] start of the zoom panels, as the CLI's figures
COLOURS = {"cbr": "tab:blue", "lbr": "tab:red"}


def input_unit(unit):
    """The unit of the generalised force for a coordinate in `unit` (as the CLI's figures)."""
    return {"m": "N", "rad": "N m"}.get(unit, "-")


def label(r):
    return r.name if r.type == r.name else f"{r.name} ({r.type})"


def colour(r, k):
    return COLOURS.get(r.name, f"C{k}")


def panel_limits(results, column, i, t_from, pad=0.1):
    lo = min(getattr(r, column)[r.t >= t_from, i].min() for r in results.values())
    hi = max(getattr(r, column)[r.t >= t_from, i].max() for r in results.values())
    d = (hi - lo) or abs(hi) or 1.0
    return lo - pad * d, hi + pad * d


def fig3_tracking(results, scenario_name):
    first = next(iter(results.values()))
    names, units = first.coordinate_names, first.coordinate_units
    n = first.dof
    fig, axes = plt.subplots(n, 1, figsize=(10, 3.2 * n), squeeze=False, sharex=True)
    for i, ax in enumerate(axes[:, 0]):
        for k, r in enumerate(results.values()):
            ax.plot(r.t, r.q[:, i], color=colour(r, k), lw=1.5, label=label(r))
        ax.plot(first.t, first.qr[:, i], "k--", lw=1.2, label="reference")
        ax.set_title(f"{names[i]}: tracking")
        ax.set_ylabel(f"{names[i]} [{units[i]}]")
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    axes[-1, 0].set_xlabel("t [s]")
    fig.suptitle(f"Fig. 3  Tracking: q (solid) and reference q* (dashed)  (scenario: {scenario_name})")
    fig.tight_layout()
    return fig


def two_panel(results, column, title, scenario_name, t_range):
    """Figs. 4 and 5: per coordinate the full run | the zoom t >= ZOOM_START, y-range over t >= t_range."""
    first = next(iter(results.values()))
    names, units = first.coordinate_names, first.coordinate_units
    n = first.dof
    is_input = column == "u"
    fig, axes = plt.subplots(n, 2, figsize=(14, 3.4 * n), squeeze=False)
    for i in range(n):
        what = f"{column}_{names[i]}"
        unit = input_unit(units[i]) if is_input else units[i]
        meaning = f"input for {names[i]}" if is_input else f"error {names[i]} - {names[i]}*"
        for j, ax in enumerate(axes[i]):
            for k, r in enumerate(results.values()):
                ax.plot(r.t, getattr(r, column)[:, i], color=colour(r, k), lw=1.3, label=label(r))
            ax.set_ylabel(f"{what} [{unit}]")
            ax.set_xlabel("t [s]")
            ax.grid(alpha=0.3)
            ax.legend(loc="upper right", fontsize=8)
            if j == 0:
                ax.set_title(f"{what} ({meaning}): full run", fontsize=10)
            else:
                ax.set_xlim(ZOOM_START, first.t[-1])
                ax.set_ylim(*panel_limits(results, column, i, t_range))
                zoom = f"{what}: zoom on t >= {ZOOM_START:g} s"
                zoom += (f", y-range of the steady state t >= {t_range:g} s" if t_range > ZOOM_START
                         else " (after the transient)")
                ax.set_title(zoom, fontsize=10)
    fig.suptitle(f"{title}  (scenario: {scenario_name})")
    fig.tight_layout()
    return fig


def montecarlo_hist(mc, coordinate_names):
    n = len(coordinate_names)
    fig, axes = plt.subplots(1, n, figsize=(6 * n, 3.8), squeeze=False)
    controllers = list(mc.summary)
    for i, ax in enumerate(axes[0]):
        col = f"rms_error_{i + 1}"
        values = {c: mc.controller(c)[col] for c in controllers}
        finite = np.concatenate([v[np.isfinite(v)] for v in values.values()])
        bins, log = 10, False
        if finite.size and finite.min() > 0:
            lo, hi = finite.min(), finite.max()
            log = hi / lo > 3  # values spread over decades: log-spaced bins
            bins = np.geomspace(lo, hi, 30) if log else np.linspace(lo, hi, 25)
        for k, c in enumerate(controllers):
            v = values[c][np.isfinite(values[c])]
            ax.hist(v, bins=bins, alpha=0.6, color=COLOURS.get(c, f"C{k}"), label=f"{c} ({v.size} ok)")
        if log:
            ax.set_xscale("log")
        ax.set_title(f"steady-state RMS of e_{coordinate_names[i]} over {mc.completed} plants", fontsize=10)
        ax.set_xlabel(f"rms_error_{i + 1}")
        ax.set_ylabel("samples")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Monte Carlo over the declared uncertainty set")
    fig.tight_layout()
    return fig


def montecarlo_envelope(mc, results, t_a):
    first = next(iter(results.values()))
    names, units = first.coordinate_names, first.coordinate_units
    n = first.dof
    fig, axes = plt.subplots(n, 1, figsize=(10, 3.2 * n), squeeze=False, sharex=True)
    for i, ax in enumerate(axes[:, 0]):
        for k, (c, env) in enumerate(mc.envelopes.items()):
            keep = env["t"] >= t_a
            col = COLOURS.get(c, f"C{k}")
            ax.fill_between(env["t"][keep], env["lo"][keep, i], env["hi"][keep, i], color=col, alpha=0.25,
                            label=f"{c}: min..max over the plants")
            if c in results:
                r = results[c]
                ax.plot(r.t[r.t >= t_a], r.e[r.t >= t_a, i], color=col, lw=1, label=f"{c}: the scenario's plant")
        ax.set_ylabel(f"e_{names[i]} [{units[i]}]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
    axes[-1, 0].set_xlabel("t [s]")
    fig.suptitle(f"Tracking-error envelope over {mc.completed} plants, t >= t_a = {t_a:g} s")
    fig.tight_layout()
    return fig


def fmt(v):
    """A metric for the table: 4 significant digits, "-" for a value that could not be computed (null)."""
    return "-" if v is None else f"{v:.4g}"


def print_tables(results, mc):
    first = next(iter(results.values()))
    names = first.coordinate_names

    def rms_norm(r):  # RMS of ||e|| over the window, from the per-coordinate RMS values
        v = r.metrics["rms_error"]
        return None if None in v else math.sqrt(sum(x * x for x in v))

    def tv(r):  # total variation of u over the window, summed over the inputs
        v = r.metrics["total_variation_input"]
        return None if None in v else sum(v)

    rows = [("status", lambda r: r.status)]
    rows += [(f"RMS e_{x} (t >= t_a)", lambda r, i=i: fmt(r.metrics["rms_error"][i])) for i, x in enumerate(names)]
    rows += [("RMS ||e|| (t >= t_a)", lambda r: fmt(rms_norm(r)))]
    rows += [(f"peak |u_{x}|", lambda r, i=i: fmt(r.metrics["peak_abs_input"][i])) for i, x in enumerate(names)]
    rows += [
        ("TV of u (t >= t_a)", lambda r: fmt(tv(r))),
        ("control energy", lambda r: fmt(r.metrics["control_energy"])),
        ("settling time [s]", lambda r: fmt(r.metrics["settling_time"])),
        ("simulation time [s]", lambda r: f"{r.summary['wall_time_s']:.3g}"),
    ]
    print(f"\nThe paper's comparison (t_a = {first.metrics['t_a']:g} s):")
    print(f"  {'metric':28s}" + "".join(f"{c:>14s}" for c in results))
    for what, fn in rows:
        print(f"  {what:28s}" + "".join(f"{fn(r):>14s}" for r in results.values()))

    print(f"\nMonte Carlo, {mc.completed} plants (seed {mc.options['seed']}), {mc.wall_time_s:.2f} s:")
    print(f"  {'metric':28s}" + "".join(f"{c:>14s}" for c in mc.summary))
    print(f"  {'success rate':28s}" + "".join(f"{fmt(s['success_rate']):>14s}" for s in mc.summary.values()))
    for i, x in enumerate(names):
        for stat in ("median", "p95", "max"):
            cells = [s["metrics"][f"rms_error_{i + 1}"][stat] for s in mc.summary.values()]
            print(f"  {f'RMS e_{x}: {stat}':28s}" + "".join(f"{fmt(v):>14s}" for v in cells))
    for i, x in enumerate(names):
        cells = [s["metrics"][f"peak_abs_input_{i + 1}"]["max"] for s in mc.summary.values()]
        print(f"  {f'peak |u_{x}|: max':28s}" + "".join(f"{fmt(v):>14s}" for v in cells))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=os.path.join("results", "python"), help="folder of the PNGs")
    ap.add_argument("--samples", type=int, default=40, help="Monte Carlo samples (plants)")
    ap.add_argument("--seed", type=int, default=1, help="Monte Carlo seed")
    ap.add_argument("--threads", type=int, default=2, help="Monte Carlo worker threads")
    args = ap.parse_args()
    start = time.perf_counter()
    os.makedirs(args.out, exist_ok=True)

    scenario = contrail.load_scenario(None)  # the built-in paper example
    print(f"scenario {scenario.name}: controllers {', '.join(scenario.controllers)}, horizon {scenario.horizon:g} s")
    results = contrail.run(scenario)
    for r in results.values():
        print(f"  {r.name}: {r.status}, {r.t_end:g} s simulated in {r.summary['wall_time_s']:.3g} s")
        if not r.ok:
            print(f"    {r.message}")
    results = {name: r for name, r in results.items() if r.ok}
    if not results:
        raise SystemExit("no run finished: nothing to plot")
    first = next(iter(results.values()))
    t_a = first.metrics["t_a"]  # start of the steady-state window of the metrics (docs/method.md, §12)

    figures = {
        "fig3_tracking": fig3_tracking(results, scenario.name),
        "fig4_errors": two_panel(results, "e", "Fig. 4  Tracking errors e = q - q*", scenario.name, t_a),
        "fig5_inputs": two_panel(results, "u", "Fig. 5  Control inputs u", scenario.name, ZOOM_START),
    }

    print(f"Monte Carlo: {args.samples} plants, seed {args.seed}, {args.threads} threads", flush=True)
    mc = contrail.montecarlo(scenario, samples=args.samples, seed=args.seed, threads=args.threads, progress=True)
    figures["montecarlo_hist"] = montecarlo_hist(mc, first.coordinate_names)
    figures["montecarlo_envelope"] = montecarlo_envelope(mc, results, t_a)

    for stem, fig in figures.items():
        path = os.path.join(args.out, stem + ".png")
        fig.savefig(path, dpi=100)
        plt.close(fig)
        print(f"wrote {path}")

    print_tables(results, mc)
    print(f"\ndone in {time.perf_counter() - start:.1f} s")


if __name__ == "__main__":
    main()
