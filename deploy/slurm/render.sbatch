#!/usr/bin/env bash
# One shard of a batch of frames per array task.
#
#   sbatch --array=0-7 deploy/slurm/render.sbatch SCENE.toml OUT/f-####.png A..B [sheen render flags...]
#
# Frame A+i is rendered by shard i mod N into the pattern's folder (which every node sees);
# each shard records its frames in .sheen/shard-I-of-N.json there, and
# `sheen render merge FOLDER` checks that every frame is in place.
# `deploy/slurm/submit render ...` submits the array and that check together.
#SBATCH --job-name=sheen-render
#SBATCH --array=0-3
#SBATCH --cpus-per-task=1
#SBATCH --output=sheen-render-%A_%a.out
##SBATCH --gres=gpu:1
set -euo pipefail
if (($# < 3)); then
  echo "usage: sbatch --array=0-(N-1) render.sbatch SCENE.toml PATTERN A..B [sheen render flags...]" >&2
  exit 2
fi
scene=$1 pattern=$2 frames=$3
shift 3
exec "${SHEEN:-sheen}" render "$scene" --frames "$frames" -o "$pattern" --shard auto "$@"
