#!/usr/bin/env bash
# One array task = one shard of a blendchair campaign (submit with scripts/slurm/submit.sh).
#
#   sbatch --array=1-N evaluate.sbatch BINARY OUT N EVALUATE-FLAGS...
#
# Task K runs `BINARY evaluate EVALUATE-FLAGS... --shard K/N --out OUT/shard-K`: the K-th of N
# disjoint slices of the campaign's episodes, written as a partial result that
# scripts/slurm/merge.sbatch joins. The job runs in the submit directory (relative scene,
# model and demonstration paths are read from there: submit from the repository root or
# give absolute paths). Rayon uses the task's CPUs (--cpus-per-task).
#SBATCH --job-name=blendchair-shard
#SBATCH --cpus-per-task=2
set -euo pipefail
if [ $# -lt 3 ]; then
  echo "usage: sbatch --array=1-N $0 BINARY OUT N [EVALUATE-FLAGS...]" >&2
  exit 2
fi
bin=$1 out=$2 n=$3
shift 3
k=${SLURM_ARRAY_TASK_ID:?"run as a Slurm array task (sbatch --array=1-$n)"}
if [ -n "${SLURM_CPUS_PER_TASK:-}" ]; then
  export RAYON_NUM_THREADS=$SLURM_CPUS_PER_TASK
fi
echo "shard $k/$n on $(hostname) with ${RAYON_NUM_THREADS:-all} threads: $bin evaluate $* --shard $k/$n --out $out/shard-$k"
exec "$bin" evaluate "$@" --shard "$k/$n" --out "$out/shard-$k"
