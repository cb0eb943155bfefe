#!/usr/bin/env bash
# A sweep too large for one machine, spread over a cluster as a Slurm job array: each array
# task runs one shard (instances whose number is I modulo N), and a dependent job merges them
# into exactly what one unsharded run would have written.
#
#   mkdir -p logs results && sbatch --array=0-31 docs/slurm-sweep.sh big-sweep.toml 32
#   sbatch --dependency=afterok:<array job id> --wrap \
#       "caudal merge results/big-*-shard-*-of-32 --out results/big"
#
# A preempted or failed node requeues its task (--requeue); the task passes --resume on every
# start, so a requeued one goes on from the chunks it finished and a first start simply runs.
# caudal must be on PATH on the compute nodes (cargo install --path . on a shared filesystem).
#SBATCH --job-name=caudal-sweep
#SBATCH --cpus-per-task=16
#SBATCH --time=02:00:00
#SBATCH --requeue
#SBATCH --output=logs/caudal-%A_%a.out
#SBATCH --open-mode=append
set -euo pipefail
sweep_file=${1:?usage: slurm-sweep.sh SWEEP.toml N}
shards=${2:?usage: slurm-sweep.sh SWEEP.toml N}
i=${SLURM_ARRAY_TASK_ID:?run me as a Slurm array task}
name=$(sed -n 's/^name *= *"\(.*\)".*/\1/p' "$sweep_file" | head -n 1)
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
caudal sweep "$sweep_file" --backend auto --shard "$i/$shards" --resume \
    --out "results/${name}-shard-${i}-of-${shards}"
