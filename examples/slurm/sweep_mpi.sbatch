#!/bin/bash
# A gain sweep shared among the MPI ranks of a Slurm job: 20 x 20 values of
# CBR's eps and J, each point a Monte Carlo of 1 000 plants (400 000
# closed-loop runs per controller). Every rank runs the same command; rank 0
# hands out the runs, journals each result in OUT.partial/ and writes the
# files. Requeued (time limit, preemption, a lost node), the job continues
# where it stopped. See docs/distributed.md.
#
#   sbatch examples/slurm/sweep_mpi.sbatch
#   SAMPLES=100 OUT=results/quick sbatch examples/slurm/sweep_mpi.sbatch
#
#SBATCH --job-name=cbr-sweep
#SBATCH --nodes=4
#SBATCH --ntasks-per-node=32
#SBATCH --cpus-per-task=1
#SBATCH --time=04:00:00
#SBATCH --requeue
#SBATCH --open-mode=append
set -euo pipefail
scenario="${SCENARIO:-examples/paper_cart_pendulum.yaml}"
out="${OUT:-results/sweep_eps_J}"
samples="${SAMPLES:-1000}"
read -r -a grid <<<"${GRID:---grid controllers.cbr.eps=1:16:20:log --grid controllers.cbr.J=100:1600:20:log}"
# A journal left by an earlier run of this job: continue it.
where=(--out "$out")
if [ -d "$out.partial" ]; then where=(--resume "$out"); fi
# --kill-on-bad-exit: a rank that dies ends the whole job at once (nothing
# waits for it; the journal keeps every finished run). --mpi: the PMI plugin
# of Open MPI on your site's Slurm (pmix on most).
srun --kill-on-bad-exit=1 --mpi="${SRUN_MPI:-pmix}" \
  contrail sweep "$scenario" "${grid[@]}" --samples "$samples" --threads "${SLURM_CPUS_PER_TASK:-1}" "${where[@]}" -q
