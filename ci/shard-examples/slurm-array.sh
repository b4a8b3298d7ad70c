#!/bin/sh
# Slurm job array: 8 tasks, each runs one shard (SLURM_ARRAY_TASK_ID / _COUNT, read by
# `--shard auto`); a dependent job merges them.
#   sbatch ci/shard-examples/slurm-array.sh
#   sbatch --dependency=afterany:<jobid> --wrap 'stewart-run merge runs/shard-* --out runs/merged'
#SBATCH --job-name=stewart-sweep
#SBATCH --array=0-7
#SBATCH --cpus-per-task=4
#SBATCH --mem=512M
#SBATCH --time=01:00:00
#SBATCH --output=runs/slurm-%A_%a.log
set -eu
BIN=${STEWART_RUN:-./target/release/stewart-run}
# Exit 1 means a bound failed; that is a result for merge, not a job failure.
"$BIN" --shard auto --jobs "${SLURM_CPUS_PER_TASK:-1}" --no-record --quiet \
    --out "runs/shard-${SLURM_ARRAY_TASK_ID}" 'scenarios/*.yaml' 'scenarios/sweeps/*.yaml' || [ $? -eq 1 ]
