#!/usr/bin/env bash
# Submits a blendchair campaign to Slurm in N shards: one array job (one task per shard,
# scripts/slurm/evaluate.sbatch), then a merge job that starts when every task succeeded
# (--dependency=afterok, scripts/slurm/merge.sbatch).
#
#   scripts/slurm/submit.sh [-n SHARDS] [-o OUT] [-b BINARY] [-c CPUS] [-- EVALUATE-FLAGS...]
#
#   -n SHARDS  number of shards (default 8)
#   -o OUT     output folder (default out/slurm): OUT/shard-K/ the partial results,
#              OUT/merged/ the campaign's result, OUT/logs/ the jobs' output, OUT/jobs the
#              two job ids (array, merge)
#   -b BINARY  the blendchair binary (default target/release/blendchair; `cargo build
#              --release` first); it must be reachable from the compute nodes
#   -c CPUS    CPUs per shard (default 2)
#   after --    the flags of `blendchair evaluate` (the same for every shard)
#
# Partition, account and time limit come from sbatch's own environment variables
# (SBATCH_PARTITION, SBATCH_ACCOUNT, SBATCH_TIMELIMIT). Run it from the repository root:
# the jobs run in the submit directory and read the scenes, model and demonstrations from it.
# Prints the two job ids; wait for the merge job (e.g. `squeue -j ID`, or its
# OUT/merged/manifest.json, written last).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
shards=8 out=out/slurm bin=target/release/blendchair cpus=2
while getopts "n:o:b:c:h" opt; do
  case $opt in
    n) shards=$OPTARG ;;
    o) out=$OPTARG ;;
    b) bin=$OPTARG ;;
    c) cpus=$OPTARG ;;
    h) sed -n '2,22p' "$0"; exit 0 ;;
    *) sed -n '2,22p' "$0" >&2; exit 2 ;;
  esac
done
shift $((OPTIND - 1))
if ! [[ $shards =~ ^[1-9][0-9]*$ ]]; then
  echo "submit.sh: -n must be a whole number ≥ 1, got '$shards'" >&2
  exit 2
fi
if [ ! -x "$bin" ]; then
  echo "submit.sh: no executable $bin (build it: cargo build --release, or give -b)" >&2
  exit 2
fi
bin=$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")
mkdir -p "$out/logs"
out=$(cd "$out" && pwd)
array=$(sbatch --parsable --array="1-$shards" --cpus-per-task="$cpus" \
  --chdir="$PWD" --output="$out/logs/shard-%a.out" \
  "$here/evaluate.sbatch" "$bin" "$out" "$shards" "$@")
array=${array%%;*}
merge=$(sbatch --parsable --dependency="afterok:$array" --kill-on-invalid-dep=yes \
  --chdir="$PWD" --output="$out/logs/merge.out" \
  "$here/merge.sbatch" "$bin" "$out" "$shards")
merge=${merge%%;*}
printf '%s %s\n' "$array" "$merge" >"$out/jobs"
echo "array job $array ($shards shards), merge job $merge; result in $out/merged"
