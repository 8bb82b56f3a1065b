#!/usr/bin/env python3
"""Times two builds of the CLI on the same command, interleaved.

    bench/cli_interleave.py BASE_CLI NEW_CLI ROUNDS -- ARGS...

Each round runs `BASE_CLI ARGS` and `NEW_CLI ARGS` one after the other (the
order alternates between rounds), timing the wall clock of each process; an
`--out DIR` in ARGS gets a per-binary suffix so the two never share a folder.
Prints the median and minimum over the rounds for both and their ratios
(new / base). Interleaving puts both builds under the same load
(bench/RESULTS.md).
"""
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
    mb, mn = statistics.median(times["base"]), statistics.median(times["new"])
    lb, ln = min(times["base"]), min(times["new"])
    print(f"rounds {rounds}: base median {mb:.3f} s (min {lb:.3f}), new median {mn:.3f} s (min {ln:.3f}); "
          f"ratio new/base: median {mn / mb:.2f}, min {ln / lb:.2f}")


if __name__ == "__main__":
    main()
