#!/usr/bin/env bash
# The merge job of a sharded blendchair campaign (submit with scripts/slurm/submit.sh, which
# makes it depend on the array with --dependency=afterok):
#
#   sbatch --dependency=afterok:ARRAY_JOB merge.sbatch BINARY OUT N
#
# Joins OUT/shard-1 … OUT/shard-N into OUT/merged: the campaign's metrics.csv, report.md,
# plots and manifest, as one unsharded `evaluate` writes them.
#SBATCH --job-name=blendchair-merge
#SBATCH --cpus-per-task=1
set -euo pipefail
if [ $# -ne 3 ]; then
  echo "usage: sbatch $0 BINARY OUT N" >&2
  exit 2
fi
bin=$1 out=$2 n=$3
shards=()
for k in $(seq 1 "$n"); do
  shards+=("$out/shard-$k")
done
echo "merging $n shards on $(hostname) into $out/merged"
exec "$bin" evaluate merge "${shards[@]}" --out "$out/merged"
