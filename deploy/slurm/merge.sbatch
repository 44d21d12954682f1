#!/usr/bin/env bash
# The merge of a sharded job, as a job that runs after the array:
#
#   sbatch --dependency=afterany:ARRAY_JOB_ID deploy/slurm/merge.sbatch study|render|test DIR...
#
# `afterany` runs it even when a shard failed, so that its log names every missing unit;
# it fails then, and succeeds once the failed shards have been rerun.
#SBATCH --job-name=sheen-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=sheen-merge-%j.out
set -euo pipefail
if (($# < 2)); then
  echo "usage: sbatch merge.sbatch study|render|test DIR..." >&2
  exit 2
fi
kind=$1
shift
exec "${SHEEN:-sheen}" "$kind" merge "$@"
