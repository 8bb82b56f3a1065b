#!/usr/bin/env bash
# MuJoCo as the true plant (issue 13), timed on the CLI:
#  1. a 10 s run of each controller of examples/iiwa14_mujoco.yaml (the 7-joint
#     arm with damping, armature and motor limits; MuJoCo RK4 at 1 ms, control
#     at 1 kHz): the seconds `contrail run` reports per controller ("10 s
#     simulated in X s"), median of RUNS runs; the target is 1 s;
#  2. the baseline in the same run: the same loop on contrail's own plant
#     (examples/iiwa14_payload.yaml with RK4 at 1 ms, control at 1 kHz; CBR
#     diverges there, without the armature: docs/mujoco.md);
#  3. the whole `contrail run --no-figures` process of the MuJoCo example, and
#     with `--frames --fps 30` (300 frames of 640x480 per controller).
# Usage: bench/mujoco_bench.sh [path/to/contrail]
set -euo pipefail
bin="${1:-build/apps/contrail}"
RUNS="${RUNS:-5}"
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
median() { sort -g | awk '{a[NR]=$1} END {if (NR) print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }
per_controller() {  # label, then the run's arguments
  local label="$1"
  shift
  for c in cbr computed_torque lbr; do
    for r in $(seq "$RUNS"); do
      { "$bin" run "$@" --no-figures -j 1 --out "$tmp/run" 2>&1 || true; } |
        sed -n "s/^$c: ok, [0-9.]* s simulated in \([0-9.e-]*\) s.*/\1/p"
    done | median | awk -v c="$c" -v l="$label" \
      '{printf "%-34s %-16s %.3f s (median)\n", l, c, $1; done = 1} END {if (!done) printf "%-34s %-16s did not finish\n", l, c}'
  done
}
whole() {  # label, then the run's arguments
  local label="$1"
  shift
  for r in $(seq "$RUNS"); do
    s=$(date +%s.%N)
    "$bin" run "$@" --out "$tmp/whole" >/dev/null 2>&1 || true
    e=$(date +%s.%N)
    echo "$e - $s" | bc -l
  done | median | awk -v l="$label" '{printf "%-51s %.3f s (median)\n", l, $1}'
}

echo "machine: $(nproc) cores, $(lscpu | sed -n 's/^Model name:\s*//p'), load $(cut -d' ' -f1-3 /proc/loadavg)"
per_controller "MuJoCo plant (iiwa14_mujoco)" "$root/examples/iiwa14_mujoco.yaml"
per_controller "contrail's plant, same loop" "$root/examples/iiwa14_payload.yaml" --set simulation.integrator=rk4 \
  --set simulation.dt=1.0e-3 --set simulation.control_rate=1000
whole "whole process, MuJoCo example, --no-figures" "$root/examples/iiwa14_mujoco.yaml" --no-figures
RUNS=1 whole "whole process, MuJoCo example, --frames (x3 ctrl)" "$root/examples/iiwa14_mujoco.yaml" --no-figures \
  --frames --fps 30
