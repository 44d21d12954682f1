#!/usr/bin/env bash
# One shard of a sheen study per array task.
#
#   sbatch --array=0-7 deploy/slurm/study.sbatch SCENE.toml OUT [sheen study flags...]
#
# Every task measures its share of the sweep's points into OUT (a folder every node sees)
# and records them in OUT/.sheen/shard-I-of-N.json; `sheen study merge OUT` then writes
# study.csv, study.json and the diagram. `deploy/slurm/submit study ...` submits the array
# and the merge together. The shard comes from SLURM_ARRAY_TASK_ID (see docs/cluster.md);
# the array must be 0-(N-1), or SHEEN_SHARD_COUNT=N must be exported with it.
#SBATCH --job-name=sheen-study
#SBATCH --array=0-3
#SBATCH --cpus-per-task=1
#SBATCH --output=sheen-study-%A_%a.out
# On GPU nodes ask for a GPU per task as well (and see docs/cluster.md for the driver):
##SBATCH --gres=gpu:1
set -euo pipefail
if (($# < 2)); then
  echo "usage: sbatch --array=0-(N-1) study.sbatch SCENE.toml OUT [sheen study flags...]" >&2
  exit 2
fi
scene=$1 out=$2
shift 2
exec "${SHEEN:-sheen}" study "$scene" --out "$out" --shard auto "$@"
