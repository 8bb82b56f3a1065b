#!/usr/bin/env python3
"""Compares two builds of a Google Benchmark binary on a shared machine.

    bench/interleave_bench.py BASE_BINARY NEW_BINARY NAME[,NAME...] [ROUNDS] [REPETITIONS]

For every round and benchmark NAME (matched as ^BM_NAME$), runs both binaries
one after the other (the order alternates between rounds) with
--benchmark_repetitions=REPETITIONS (default 5) and keeps each run's median CPU
time. Prints, per benchmark, the median and the minimum over the ROUNDS
(default 6) of those medians for both binaries and their ratios (new / base).
Interleaving puts both builds under the same load; the minimum is the least
disturbed run (bench/RESULTS.md).
"""
import json
import statistics
import subprocess
import sys


def main():
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    binaries = {"base": sys.argv[1], "new": sys.argv[2]}
    names = sys.argv[3].split(",")
    rounds = int(sys.argv[4]) if len(sys.argv) > 4 else 6
    reps = int(sys.argv[5]) if len(sys.argv) > 5 else 5
    res = {b: {n: [] for n in names} for b in binaries}
    for r in range(rounds):
        for n in names:
            for b in (["base", "new"] if r % 2 == 0 else ["new", "base"]):
                out = subprocess.run([binaries[b], f"--benchmark_filter=^BM_{n}$",
                                      f"--benchmark_repetitions={reps}",
                                      "--benchmark_report_aggregates_only=true", "--benchmark_format=json"],
                                     capture_output=True, text=True, check=True).stdout
                for x in json.loads(out)["benchmarks"]:
                    if x.get("aggregate_name") == "median":
                        res[b][n].append(x["cpu_time"])
    print(f"{'benchmark':28s} {'base med':>9s} {'new med':>9s} {'ratio':>6s} {'base min':>9s} {'new min':>9s} {'ratio':>6s}")
    for n in names:
        bm, nm = statistics.median(res["base"][n]), statistics.median(res["new"][n])
        bn, nn = min(res["base"][n]), min(res["new"][n])
        print(f"{n:28s} {bm:9.4g} {nm:9.4g} {nm / bm:6.3f} {bn:9.4g} {nn:9.4g} {nn / bn:6.3f}")


if __name__ == "__main__":
    main()
