#!/bin/bash
# One study as an array job without MPI (docs/cluster.md): each task runs one shard of the
# sweep points; a last job merges them. Submit with:
#   jobs=$(sbatch --parsable array_study.slurm)
#   sbatch --dependency=afterok:$jobs --wrap \
#     "build/apps/stereobs merge $HOME/studies/crosstalk $HOME/studies/crosstalk-shards/*"
#SBATCH --job-name=stereobs-shard
#SBATCH --array=1-8                  # N = 8 shards, task K runs shard K/8
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=16
#SBATCH --mem=8G
#SBATCH --time=04:00:00
set -euo pipefail

STUDY=${STUDY:-examples/crosstalk_sweep.toml}
SHARDS=${SHARDS:-$HOME/studies/crosstalk-shards}
N=$SLURM_ARRAY_TASK_COUNT
K=$SLURM_ARRAY_TASK_ID

build/apps/stereobs run --config "$STUDY" --shard "$K/$N" --out "$SHARDS/$K" --force \
  --threads "$SLURM_CPUS_PER_TASK"
