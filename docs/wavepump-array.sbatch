#!/bin/bash
#SBATCH --job-name=wavepump-hindcast
#SBATCH --array=0-15                 # 16 shards; resubmit the same script to resume
#SBATCH --cpus-per-task=4
#SBATCH --time=01:00:00
#SBATCH --output=logs/%x-%A_%a.out
set -euo pipefail
export RAYON_NUM_THREADS=$SLURM_CPUS_PER_TASK
wavepump study studies/synthetic-10y-hindcast.toml --shard auto --out shards/hindcast
