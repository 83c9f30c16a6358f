#!/usr/bin/env bash
# Run a gearscope sweep as a Slurm job array: one shard per array task, then
# merge the shards' tables. A failed shard writes nothing (outputs are renamed
# into place only when complete) and can be rerun alone; a rerun replaces its
# own output and touches no other shard.
#
#   sbatch --array=1-16 scripts/slurm-sweep.sh sweep.toml results/
#   # when all tasks are done:
#   gearscope merge results/sweep-shard-*-of-16.jsonl --out results/sweep
#
#SBATCH --job-name=gearscope-sweep
#SBATCH --cpus-per-task=4
#SBATCH --time=01:00:00
#SBATCH --output=gearscope-sweep-%A_%a.log
set -euo pipefail
sweep_file=${1:?usage: slurm-sweep.sh SWEEP.toml OUT_DIR}
out_dir=${2:?usage: slurm-sweep.sh SWEEP.toml OUT_DIR}
mkdir -p "$out_dir"
shard=${SLURM_ARRAY_TASK_ID:-1}
count=${SLURM_ARRAY_TASK_COUNT:-1}
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-$(nproc)}
gearscope sweep "$sweep_file" --out-dir "$out_dir" --shard "$shard/$count" --quiet --no-recording
