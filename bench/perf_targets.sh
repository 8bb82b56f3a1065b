#!/usr/bin/env bash
# The performance targets of issue 17, timed on the CLI (whole processes),
# for a contrail binary and optionally a baseline binary in the same run
# (taking turns run by run, so that both see the same machine load; Monte
# Carlo runs one binary after the other):
#   1. `contrail run --no-figures` of the paper scenario (built-in default),
#      both controllers: as shipped (contraction figures on, metric synthesis),
#      and with metrics.contraction_stride=0; process wall time, median;
#   2. `contrail certify` of the paper scenario: wall time, median;
#   3. Monte Carlo of the paper scenario, both controllers, rtol 1e-6, with the
#      contraction figures (stride 10), N samples on 2 threads: samples per
#      second (the whole process, median), and the peak RSS of 1x and 4x N
#      (flat memory);
#   4. the process floor: `contrail --help` and /bin/true.
# Usage: bench/perf_targets.sh NEW_BINARY [BASE_BINARY]
# Knobs: RUNS=11 (run/help), CERT_RUNS=3, MC_RUNS=3, N=200.
set -euo pipefail
new="${1:?usage: bench/perf_targets.sh NEW_BINARY [BASE_BINARY]}"
base="${2:-}"
RUNS="${RUNS:-11}"
CERT_RUNS="${CERT_RUNS:-3}"
MC_RUNS="${MC_RUNS:-3}"
N="${N:-200}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

bins=("$new")
[[ -n "$base" ]] && bins+=("$base")
for b in "${bins[@]}"; do [[ -x "$b" ]] || { echo "perf_targets: no binary at '$b'" >&2; exit 2; }; done

echo "machine: $(nproc) cores, $(lscpu | sed -n 's/^Model name:\s*//p'), load $(cut -d' ' -f1-3 /proc/loadavg)"
echo "new: $new${base:+, base: $base}"

# medians_ms RUNS ARGS...: for every binary in $bins, the median wall time of
# RUNS runs of "BINARY ARGS...", in ms, space-separated. The binaries take
# turns run by run (new, base, new, base, ...), so that a slow spell of the
# machine falls on both alike; a run that fails stops the script.
medians_ms() {
  local runs="$1"; shift
  python3 - "$runs" "${#bins[@]}" "${bins[@]}" "$@" <<'EOF'
import statistics, subprocess, sys, time
runs, nb = int(sys.argv[1]), int(sys.argv[2])
binaries, args = sys.argv[3:3 + nb], sys.argv[3 + nb:]
ts = [[] for _ in binaries]
for _ in range(runs):
    for i, b in enumerate(binaries):
        t0 = time.perf_counter()
        r = subprocess.run([b] + args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        ts[i].append(time.perf_counter() - t0)
        if r.returncode != 0 and args != ["--help"]:
            sys.exit(f"perf_targets: {b} {' '.join(args)} failed ({r.returncode}): {r.stderr.decode().strip()}")
print(" ".join(f"{statistics.median(t) * 1000:.1f}" for t in ts))
EOF
}
# median_ms RUNS CMD...: the median wall time of RUNS runs of one command, in ms.
median_ms() {
  local runs="$1"; shift
  local bins=("$1"); shift
  medians_ms "$runs" "$@"
}

row() {  # row LABEL RUNS ARGS... : one column per binary
  local label="$1" runs="$2"; shift 2
  local out=""
  for m in $(medians_ms "$runs" "$@"); do out+=" $m ms |"; done
  echo "| $label |$out"
}

header="| case | new |"
[[ -n "$base" ]] && header+=" base |"
echo
echo "$header"
echo "|---|---:|$([[ -n "$base" ]] && echo -n '---:|')"
row "run --no-figures (default: contraction figures, synthesis), 2 threads" "$RUNS" run --quiet --no-figures --out "$tmp/r"
row "run --no-figures, contraction_stride=0, 2 threads" "$RUNS" run --quiet --no-figures --out "$tmp/r" --set metrics.contraction_stride=0
row "run --no-figures, contraction_stride=0, 1 thread" "$RUNS" run --quiet --no-figures --out "$tmp/r" --set metrics.contraction_stride=0 --threads 1
row "certify" "$CERT_RUNS" certify --out "$tmp/c"
row "contrail --help" "$RUNS" --help
echo "| /bin/true | $(median_ms "$RUNS" /bin/true) ms |"

echo
echo "Monte Carlo: $N samples, 2 threads, rtol 1e-6, atol 1e-8, contraction_stride 10 (samples per second, median of $MC_RUNS)"
for b in "${bins[@]}"; do
  ms="$(median_ms "$MC_RUNS" "$b" montecarlo --no-figures --samples "$N" --threads 2 --set simulation.rtol=1e-6 \
        --set simulation.atol=1e-8 --set metrics.contraction_stride=10 --out "$tmp/mc")"
  rss1="$(/usr/bin/time -f %M "$b" montecarlo --no-figures --samples "$N" --threads 2 --set simulation.horizon=0.05 \
        --out "$tmp/m1" 2>&1 >/dev/null | tail -1)"
  rss4="$(/usr/bin/time -f %M "$b" montecarlo --no-figures --samples "$((4 * N))" --threads 2 --set simulation.horizon=0.05 \
        --out "$tmp/m4" 2>&1 >/dev/null | tail -1)"
  python3 -c "print(f'  $b: {$N / ($ms / 1000):.1f} samples/s ({$ms:.0f} ms), peak RSS {$rss1} KB ($N samples) / {$rss4} KB ($((4 * N)), horizon 0.05 s)')"
done
