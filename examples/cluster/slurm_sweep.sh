#!/bin/bash
# A sedpack sweep as a Slurm job array: each array task runs one shard of the cases
# (`--shard $SLURM_ARRAY_TASK_ID/$N`: the cases with index % N == task id), all writing into the
# same output folder on a shared file system; a last job, started when every task has ended,
# merges their results into results.csv, results_mean.csv and the figures (`--collect`).
#
# Submit from the repository root (edit the partition / time / paths for your cluster):
#   N=16 examples/cluster/slurm_sweep.sh submit [examples/sweeps/paper.toml] [OUT]
# which runs
#   sbatch --array=0-$((N-1)) examples/cluster/slurm_sweep.sh shard SWEEP OUT N
#   sbatch --dependency=afterany:<array job id> examples/cluster/slurm_sweep.sh collect SWEEP OUT
# A task that hits its time limit leaves checkpoints: resubmitting the same array resumes every
# unfinished case and skips the finished ones.
#SBATCH --job-name=sedpack-sweep
#SBATCH --cpus-per-task=8
#SBATCH --time=24:00:00
#SBATCH --output=sedpack-sweep-%A_%a.log
set -euo pipefail

SEDPACK=${SEDPACK:-build/bin/sedpack}
mode=${1:-submit}
sweep=${2:-examples/sweeps/paper.toml}
out=${3:-paper}

case "$mode" in
  submit)
    n=${N:-16}
    array_id=$(sbatch --parsable --array=0-$((n - 1)) "$0" shard "$sweep" "$out" "$n")
    sbatch --dependency=afterany:"$array_id" --cpus-per-task=1 --time=00:30:00 \
      "$0" collect "$sweep" "$out"
    echo "submitted array job $array_id ($n shards) and its collect job; results in $out"
    ;;
  shard)
    n=$4
    # One case at a time per task, each with every core Slurm gave the task (the sweep counts the
    # cores in its CPU affinity mask, which Slurm restricts to --cpus-per-task); a 9000-grain case
    # scales to several threads, and results do not depend on the thread count.
    "$SEDPACK" sweep "$sweep" --out "$out" --shard "$SLURM_ARRAY_TASK_ID/$n" --jobs 1
    ;;
  collect)
    "$SEDPACK" sweep "$sweep" --out "$out" --collect
    ;;
  *)
    echo "usage: $0 submit|shard|collect [SWEEP.toml] [OUT] [N]" >&2
    exit 2
    ;;
esac
