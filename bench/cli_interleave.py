#!/usr/bin/env python3
"""Times two builds of the CLI on the same command, interleaved.

    bench/cli_interleave.py BASE_CLI NEW_CLI ROUNDS -- ARGS...

Each round runs `BASE_CLI ARGS` and `NEW_CLI ARGS` one after the other (the
order alternates between rounds), timing the wall clock of each process; an
`--out DIR` in ARGS gets a per-binary suffix so the two never share a folder.
Prints the median and minimum over the rounds for both and their ratios
(new / base). With `--out DIR`, a `contrail run` also leaves DIR/NAME/summary.json
per controller: the medians of their `wall_time_s` (each simulation alone) are
printed the same way. Interleaving puts both builds under the same load
(bench/RESULTS.md).
"""
import glob
import json
import os
import statistics
import subprocess
import sys
import time


def main():
    if len(sys.argv) < 5 or "--" not in sys.argv:
        sys.exit(__doc__)
    sep = sys.argv.index("--")
    base, new, rounds = sys.argv[1], sys.argv[2], int(sys.argv[3])
    args = sys.argv[sep + 1:]
    times = {"base": [], "new": []}
    sims = {"base": {}, "new": {}}  # controller -> wall_time_s of each round
    for r in range(rounds):
        for tag in (["base", "new"] if r % 2 == 0 else ["new", "base"]):
            exe = base if tag == "base" else new
            a = list(args)
            if "--out" in a:
                i = a.index("--out") + 1
                a[i] = a[i] + "-" + tag
            t0 = time.perf_counter()
            subprocess.run([exe] + a, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)
            times[tag].append(time.perf_counter() - t0)
            if "--out" in a:
                for path in glob.glob(os.path.join(a[a.index("--out") + 1], "*", "summary.json")):
                    with open(path) as f:
                        wall = json.load(f).get("wall_time_s")
                    if isinstance(wall, (int, float)):
                        sims[tag].setdefault(os.path.basename(os.path.dirname(path)), []).append(wall)
    report(f"rounds {rounds}, whole process", times["base"], times["new"])
    for name in sorted(set(sims["base"]) & set(sims["new"])):
        report(f"  {name} wall_time_s", sims["base"][name], sims["new"][name])


def report(label, base, new):
    mb, mn = statistics.median(base), statistics.median(new)
    lb, ln = min(base), min(new)
    print(f"{label}: base median {1e3 * mb:.2f} ms (min {1e3 * lb:.2f}), new median {1e3 * mn:.2f} ms "
          f"(min {1e3 * ln:.2f}); ratio new/base: median {mn / mb:.3f}, min {ln / lb:.3f}")


if __name__ == "__main__":
    main()
