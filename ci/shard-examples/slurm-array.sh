#!/bin/sh
# Slurm job array: each task runs one shard of the batch (`--shard auto` reads
# SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT) into runs/<array job id>/shard-<task id>;
# a dependent job merges them. From the repository root, with stewart-run built
# (cargo build --release -p stewart-runner) on storage every node sees:
#   mkdir -p runs     # Slurm opens the --output log before the script runs
#   job=$(sbatch --parsable ci/shard-examples/slurm-array.sh)
#   sbatch --dependency=afterany:$job --output=runs/merge-%j.log \
#     --wrap "./target/release/stewart-run merge runs/$job/shard-* --out runs/$job/merged"
# Scenario files or quoted globs after the script's name replace the batch (default: the suite
# and its sweeps); options on the sbatch command line replace the #SBATCH lines (the array size
# is the shard count). merge exits 2, naming the shard, when a task failed, was cancelled, is
# unfinished after a requeue or is from another batch; `scontrol show job $job` says why.
#SBATCH --job-name=stewart-sweep
#SBATCH --array=0-7
#SBATCH --cpus-per-task=4
#SBATCH --mem=512M
#SBATCH --time=01:00:00
#SBATCH --output=runs/slurm-%A_%a.log
set -eu
BIN=${STEWART_RUN:-./target/release/stewart-run}
if [ $# -eq 0 ]; then
  set -- 'scenarios/*.yaml' 'scenarios/sweeps/*.yaml'
fi
# Exit 1 means a bound failed; that is a result for merge, not a job failure.
"$BIN" --shard auto --jobs "${SLURM_CPUS_PER_TASK:-1}" --no-record --quiet \
  --out "runs/${SLURM_ARRAY_JOB_ID}/shard-${SLURM_ARRAY_TASK_ID}" "$@" || [ $? -eq 1 ]
