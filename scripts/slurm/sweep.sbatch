#!/usr/bin/env bash
# A `dad sweep` as a Slurm job array: each array task runs one shard of the sweep (dad reads
# SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT), all into the same --out folder; when
# every task has finished, `dad merge DIR` writes DIR/sweep.csv and DIR/summary.csv.
#
#   sbatch --array=0-3 scripts/slurm/sweep.sbatch configs/cartpole.toml \
#       --seeds 0..16 --grid dad.iterations=5,10 --out results/cartpole-sweep
#   dad merge results/cartpole-sweep          # after the array has finished
#
# Any number of tasks works (points are dealt round-robin); use --array=0-(N-1) with N no
# larger than the number of points. A task that fails or is cancelled (SIGTERM is handled:
# finished points are kept) can be re-submitted alone (--array=K) and resumes. Set DAD to
# the binary if `dad` is not on PATH (default: target/release/dad of the submit folder, if
# built). Threads per task: --cpus-per-task (default 1).
#SBATCH --job-name=dad-sweep
#SBATCH --cpus-per-task=1
#SBATCH --output=dad-sweep-%A_%a.out
set -euo pipefail

if [ -z "${DAD:-}" ]; then
  if command -v dad >/dev/null 2>&1; then DAD=dad; else DAD=target/release/dad; fi
fi
threads=()
case " $* " in
  *" --threads "* | *" --threads="*) ;;
  *) threads=(--threads "${SLURM_CPUS_PER_TASK:-1}") ;;
esac
echo "dad sweep, array task ${SLURM_ARRAY_TASK_ID:-?} of ${SLURM_ARRAY_TASK_COUNT:-?} on $(hostname)"
exec "$DAD" sweep "$@" "${threads[@]}" --quiet
