#!/usr/bin/env bash
# The shipped Slurm job array (ci/shard-examples/slurm-array.sh) on a real single-node Slurm
# cluster (ci/slurm-cluster.sh, started around this script; run as root from ci/test.sh):
#  1. the suite, its sweeps and a 200-variant sweep (ci/slurm-sweep-200.yaml) as 4 array tasks
#     of 1 CPU and a merge job after them (--dependency=afterany), against one unsharded
#     `stewart-run --jobs 2` on the same 2 CPUs: summary.json, junit.xml, sweeps.md, report.md
#     and report.html equal byte for byte (no field varies: wall times are never written to
#     them), the merge job's exit code equals the unsharded run's; wall times printed;
#  2. a task requeued while it runs (`scontrol requeue`) runs twice: the merge notes it and its
#     result still equals the unsharded run;
#  3. a task cancelled while pending (never ran), one cancelled while running (a node crash)
#     and one requeued and cancelled in its second run: the merge job exits 2 naming the
#     unfinished shard, and merges of what is left name the missing one; shards of two batches
#     mixed are refused, naming the foreign one.
# Jobs are waited for by polling squeue (bounded by SLURM_TEST_TIMEOUT, default 300 s); their
# end state and exit code come from `scontrol show job` (sacct needs slurmdbd and a database,
# which this cluster does not run).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ -z "${STEWART_SLURM_DIR:-}" ]; then
  exec bash ci/slurm-cluster.sh bash ci/slurm-test.sh "$@"
fi

timeout_s=${SLURM_TEST_TIMEOUT:-300}
bin="$(realpath -m "${CARGO_TARGET_DIR:-target}")/release/stewart-run"
export STEWART_RUN="$bin" # the array script runs this binary (sbatch passes the environment)
array=ci/shard-examples/slurm-array.sh
work=runs/slurm
# The selection of ci/test.sh's `cargo test --workspace --release`: the same features, so its build is
# reused (with `-p stewart-runner`, dev-dependencies' features differ and the runner, clap and rayon
# compile again).
cargo build --release --locked --workspace --bins --tests
rm -rf "$work"
mkdir -p "$work" runs

step() { printf '\n--> %s\n' "$*"; }
die() {
  echo "error: $*" >&2
  exit 1
}
now() { date +%s.%N; }
seconds_since() { echo "$(now) - $1" | bc -l | xargs printf '%.1f'; }

# wait_gone JOB: until JOB (an array: all its tasks) has left the queue.
wait_gone() {
  local deadline=$((SECONDS + timeout_s))
  while [ -n "$(squeue -h -j "$1" -o %i 2>/dev/null)" ]; do
    if [ $SECONDS -ge $deadline ]; then
      squeue >&2
      die "job $1 still queued after ${timeout_s} s (scontrol show job $1; logs in runs/)"
    fi
    sleep 0.2
  done
}

# wait_for CONDITION...: polls a command (bounded) until it succeeds.
wait_for() {
  local deadline=$((SECONDS + timeout_s))
  until "$@"; do
    [ $SECONDS -lt $deadline ] || die "timed out after ${timeout_s} s waiting for: $*"
    sleep 0.05
  done
}

# job_field JOB FIELD: a field of `scontrol show job` (e.g. JobState, ExitCode).
job_field() { scontrol show job "$1" | tr ' ' '\n' | sed -n "s/^$2=//p" | head -n 1; }

# submit_array SCENARIO...: the shipped script at CI size, held; prints the job id. Job ids
# start again at 1 on every new cluster: the output directory of an earlier cluster's job with
# the same id is removed before the caller releases the job (scontrol release).
submit_array() {
  local job
  job=$(sbatch --parsable --hold --array=0-3 --cpus-per-task=1 "$array" "$@")
  rm -rf "runs/$job" runs/slurm-"${job}"_*.log
  echo "$job"
}

# submit_merge JOB: the merge of JOB's shards as a dependent job; prints its job id.
submit_merge() {
  sbatch --parsable --dependency="afterany:$1" --output="runs/merge-%j.log" \
    --wrap "$bin merge runs/$1/shard-* --out runs/$1/merged"
}

# expect_merge_exit MERGE-JOB CODE: the merge job ended with CODE.
expect_merge_exit() {
  local code
  code=$(job_field "$1" ExitCode)
  [ "$code" = "$2:0" ] || die "merge job $1 ended with exit code $code, not $2 (log: runs/merge-$1.log):
$(cat "runs/merge-$1.log")"
}

# expect_log FILE TEXT: FILE says TEXT.
expect_log() {
  grep -qF -- "$2" "$1" || die "$1 does not say \`$2\`:
$(cat "$1")"
}

# same_outputs DIR-A DIR-B: the batch files are equal byte for byte.
same_outputs() {
  for file in summary.json junit.xml sweeps.md report.md report.html; do
    cmp "$1/$file" "$2/$file" || die "$file differs between $1 and $2"
  done
}

batch=('scenarios/*.yaml' 'scenarios/sweeps/*.yaml' ci/slurm-sweep-200.yaml)

step "one machine: the batch unsharded, --jobs 2"
started=$(now)
set +e
"$bin" --jobs 2 --no-record --quiet --out "$work/one" "${batch[@]}" >"$work/one.log"
one_code=$?
set -e
one_s=$(seconds_since "$started")
[ "$one_code" -lt 2 ] || die "the unsharded run exited $one_code: $(cat "$work/one.log")"
runs=$(grep -m1 '"scenarios":' "$work/one/summary.json" | tr -dc 0-9)
echo "$runs runs in ${one_s} s (exit $one_code)"

step "Slurm: the job array (4 tasks of 1 CPU on 2 CPUs) and the merge after it"
job=$(submit_array "${batch[@]}")
merge_job=$(submit_merge "$job")
started=$(now)
scontrol release "$job"
wait_gone "$merge_job"
array_s=$(seconds_since "$started")
for task in 0 1 2 3; do
  [ "$(job_field "${job}_$task" JobState)" = COMPLETED ] ||
    die "array task ${job}_$task: $(job_field "${job}_$task" JobState) (log: runs/slurm-${job}_$task.log)"
done
expect_merge_exit "$merge_job" "$one_code"
same_outputs "$work/one" "runs/$job/merged"
main_job=$job
first_start=$(for t in 0 1 2 3; do job_field "${job}_$t" StartTime; done | sort | head -n 1)
last_end=$(for t in 0 1 2 3; do job_field "${job}_$t" EndTime; done | sort | tail -n 1)
span_s=$(($(date -d "$last_end" +%s) - $(date -d "$first_start" +%s)))
echo "merged output equals the unsharded run's (summary.json junit.xml sweeps.md report.md report.html)"
echo "wall time: one machine ${one_s} s; the job array from its release to the merged result ${array_s} s"
echo "  (Slurm's clock, 1 s resolution: tasks ran $first_start to $last_end, ${span_s} s; merge job $(job_field "$merge_job" StartTime) to $(job_field "$merge_job" EndTime))"

# A slower batch for the failure cases: each task runs long enough to be caught running.
cat >"$work/long.yaml" <<'EOF'
name: slurm_long
duration_s: 300.0
seed: 3
controller: {kind: pid, period_s: 0.001, kp: 20000, ki: 0, kd: 40}
faults: {sensor: {noise_leg_length_m: 1.0e-6}}
bounds:
  - max_abs: {signal: error.z, value: 1.0e-3}
sweep:
  random: {count: 8, seed: 4, params: {controller.kd: {uniform: [20, 60]}}}
EOF
long=("$work/long.yaml")
manifest_says() { grep -qF -- "$2" "runs/$1/shard.json" 2>/dev/null; }
is_running() { [ "$(job_field "$1" JobState)" = RUNNING ]; }

# requeue JOB_TASK: back to pending and eligible at once (a requeued job waits ~2 min otherwise).
requeue() {
  scontrol requeue "$1"
  wait_for bash -c "[ \"\$(scontrol show job $1 | tr ' ' '\n' | sed -n 's/^JobState=//p')\" = PENDING ]"
  scontrol update JobId="$1" StartTime=now
}

step "Slurm: a task requeued while running runs twice; the merge is still the unsharded run's"
set +e
"$bin" --jobs 2 --no-record --quiet --out "$work/long-one" "${long[@]}" >"$work/long-one.log"
long_code=$?
set -e
job=$(submit_array "${long[@]}")
merge_job=$(submit_merge "$job")
scontrol release "$job"
wait_for manifest_says "$job/shard-1" '"state": "running"'
requeue "${job}_1"
wait_gone "$merge_job"
expect_merge_exit "$merge_job" "$long_code"
expect_log "runs/merge-$merge_job.log" "shard 2/4 ran 2 times"
manifest_says "$job/shard-1" '"attempt": 2' || die "runs/$job/shard-1/shard.json: not attempt 2"
same_outputs "$work/long-one" "runs/$job/merged"
requeued_job=$job
echo "requeued task ran twice (attempt 2 in runs/$job/shard-1/shard.json); merged output equals the unsharded run's"

step "Slurm: tasks cancelled pending, cancelled running, requeued and cancelled: merge exits 2"
job=$(submit_array "${long[@]}")
merge_job=$(submit_merge "$job")
scancel "${job}_3" # pending: never runs
scontrol release "$job"
wait_for manifest_says "$job/shard-1" '"state": "running"'
scancel "${job}_1" # a node crash in the middle of the task
wait_for manifest_says "$job/shard-2" '"state": "running"'
requeue "${job}_2"
wait_for manifest_says "$job/shard-2" '"attempt": 2'
wait_for is_running "${job}_2"
scancel "${job}_2" # the second run stopped too
wait_gone "$merge_job"
expect_merge_exit "$merge_job" 2
expect_log "runs/merge-$merge_job.log" "shard 2/4 (attempt 1, job ${job}_1) did not finish"
[ ! -e "runs/$job/merged/summary.json" ] || die "the refused merge wrote runs/$job/merged/summary.json"
check_merge() { # expected text, then merge's directories
  local says=$1 code=0
  shift
  "$bin" merge "$@" --out "$work/refused" >"$work/refused.log" 2>&1 || code=$?
  [ "$code" = 2 ] || die "merge $* exited $code, not 2: $(cat "$work/refused.log")"
  expect_log "$work/refused.log" "$says"
}
check_merge "shard 3/4 (attempt 2, job ${job}_2) did not finish" "runs/$job/shard-0" "runs/$job/shard-2"
[ ! -e "runs/$job/shard-3" ] || die "runs/$job/shard-3 exists, but its task was cancelled before it ran"
check_merge "shard 4/4 missing" \
  "runs/$job/shard-0" "runs/$requeued_job/shard-1" "runs/$requeued_job/shard-2"
check_merge "runs/$requeued_job/shard-3 (shard 4/4 of batch" \
  "runs/$main_job/shard-0" "runs/$main_job/shard-1" "runs/$main_job/shard-2" "runs/$requeued_job/shard-3"
echo "each refused with exit 2, naming the shard"
