#!/usr/bin/env python3
"""How large a region `contrail certify --prove` proves within a budget.

    bench/proof_region.py CLI BUDGET_S SCALE:FRACTION... [-- EXTRA_ARGS...]

For each SCALE:FRACTION pair, runs
`CLI certify --prove --proof-budget BUDGET_S --set certify.region_scale=SCALE
--set certify.proof_rate_fraction=FRACTION EXTRA_ARGS` on the default scenario (the
paper's example) and prints, per controller, the certificate, the proof's status,
the boxes evaluated, its wall time, the rate proved and the fraction of the
region's volume proven (bench/RESULTS.md, docs/method.md §10.8).
"""
import json
import subprocess
import sys
import tempfile


def main():
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    args = sys.argv[1:]
    extra = []
    if "--" in args:
        extra = args[args.index("--") + 1:]
        args = args[:args.index("--")]
    cli, budget, pairs = args[0], args[1], args[2:]
    print("scale  fraction  controller  certificate  status  boxes  wall_s  beta  proven_fraction")
    for pair in pairs:
        scale, fraction = pair.split(":")
        with tempfile.TemporaryDirectory() as out:
            subprocess.run([cli, "certify", "--prove", "--proof-budget", budget, "--set",
                            "certify.region_scale=" + scale, "--set", "certify.proof_rate_fraction=" + fraction,
                            "--out", out + "/c"] + extra, check=True, stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL)
            with open(out + "/c/certificate.json") as f:
                cert = json.load(f)
        for c in cert["controllers"]:
            p = c["proof"] or {}
            print(f"{scale}  {fraction}  {c['controller']}  {c['certificate']}  {p.get('status')}  "
                  f"{p.get('boxes_evaluated')}  {p.get('wall_time_s', 0):.1f}  {p.get('beta')}  "
                  f"{p.get('proven_fraction')}", flush=True)


if __name__ == "__main__":
    main()
