#!/usr/bin/env bash
# Starts a single-node Slurm cluster on this machine, runs a command against it, and stops every
# daemon it started (by PID) when the command ends, fails or is interrupted. Run as root.
#
#   bash ci/slurm-cluster.sh COMMAND [ARG...]      # e.g. bash ci/slurm-cluster.sh sinfo
#
# The command sees SLURM_CONF (the generated slurm.conf: the Slurm client commands read it) and
# STEWART_SLURM_DIR (the cluster's state, spool and log/ directory, removed afterwards unless
# the cluster did not come up: then its logs stay and the error names them).
# What runs: munged with a freshly generated key on its own socket; slurmctld and slurmd in the
# foreground, logging to $STEWART_SLURM_DIR/log/. No cgroups are needed (proctrack/linuxproc,
# task/none); one node of 2 CPUs in one partition, `ci`; no accounting database, so `sacct`
# has nothing to report: finished jobs stay visible to `scontrol show job` for MinJobAge (1 h).
# Packages: slurm-wlm and munge (ci/install-system-packages.sh).
# Environment: SLURM_CLUSTER_TIMEOUT (seconds to wait for the node to be idle, default 60),
# SLURM_CLUSTER_PORT (slurmctld's port, default 16817; slurmd takes the next one).
set -euo pipefail

if [ $# -eq 0 ]; then
  echo "usage: bash ci/slurm-cluster.sh COMMAND [ARG...]" >&2
  exit 2
fi
if [ "$(id -u)" != 0 ]; then
  echo "error: ci/slurm-cluster.sh starts munged, slurmctld and slurmd as root; run it as root" >&2
  exit 2
fi
for tool in munged slurmctld slurmd sinfo; do
  if ! command -v "$tool" >/dev/null; then
    echo "error: $tool not found; install the packages with: bash ci/install-system-packages.sh (slurm-wlm, munge)" >&2
    exit 2
  fi
done

timeout_s=${SLURM_CLUSTER_TIMEOUT:-60}
ctld_port=${SLURM_CLUSTER_PORT:-16817}
slurmd_port=$((ctld_port + 1))
dir=$(mktemp -d /tmp/stewart-slurm.XXXXXX)
chmod 755 "$dir"
mkdir -p "$dir"/{munge,state,spool,log,run}
chmod 711 "$dir/munge"
pids=()
keep_logs=""

stop() {
  local status=$?
  trap - EXIT INT TERM
  if [ -n "${SLURM_CONF:-}" ] && [ ${#pids[@]} -gt 1 ]; then
    # Jobs first, so that no slurmstepd outlives its slurmd.
    scancel --quiet --full --state=RUNNING,PENDING,SUSPENDED --partition=ci 2>/dev/null || true
    for _ in $(seq 1 20); do
      [ -z "$(squeue -h -o %i 2>/dev/null)" ] && break
      sleep 0.5
    done
  fi
  # Stop in the reverse order of starting: slurmd, slurmctld, munged.
  for ((i = ${#pids[@]} - 1; i >= 0; i--)); do
    kill -TERM "${pids[i]}" 2>/dev/null || true
  done
  for pid in "${pids[@]}"; do
    for _ in $(seq 1 50); do
      kill -0 "$pid" 2>/dev/null || break
      sleep 0.2
    done
    if kill -0 "$pid" 2>/dev/null; then
      echo "warning: PID $pid did not stop on SIGTERM within 10 s; sending SIGKILL" >&2
      kill -KILL "$pid" 2>/dev/null || true
    fi
    wait "$pid" 2>/dev/null || true
  done
  if [ -n "$keep_logs" ]; then
    rm -rf "$dir/state" "$dir/spool" "$dir/munge"
  else
    rm -rf "$dir"
  fi
  exit "$status"
}
trap stop EXIT
trap 'exit 130' INT TERM

# Names the log of a daemon that did not come up and shows its end (and what it printed
# before it could open the log, e.g. a slurm.conf error).
fail() {
  local log=$2
  echo "error: $1" >&2
  for file in "$log" "${log%.log}.stderr"; do
    if [ -s "$file" ]; then
      echo "  $file (last 20 lines):" >&2
      tail -n 20 "$file" | sed 's/^/    /' >&2
    fi
  done
  echo "  (the logs stay in $dir/log)" >&2
  keep_logs=1
  exit 1
}

# munge: a new random key, its own socket, log and seed under $dir/munge.
dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$dir/munge/munge.key"
munge_socket=$dir/munge/munge.socket.2
munged --foreground --force --key-file="$dir/munge/munge.key" --socket="$munge_socket" \
  --pid-file="$dir/munge/munged.pid" --seed-file="$dir/munge/munged.seed" \
  --log-file="$dir/log/munged.log" >"$dir/log/munged.stderr" 2>&1 &
pids+=($!)
for _ in $(seq 1 $((timeout_s * 5))); do
  [ -S "$munge_socket" ] && break
  kill -0 "${pids[0]}" 2>/dev/null || fail "munged exited" "$dir/log/munged.log"
  sleep 0.2
done
[ -S "$munge_socket" ] || fail "munged did not open $munge_socket within ${timeout_s} s" "$dir/log/munged.log"

host=$(hostname -s)
node=$host
memory_mb=$(slurmd -C | sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p')
export SLURM_CONF=$dir/slurm.conf
export STEWART_SLURM_DIR=$dir
cat >"$SLURM_CONF" <<EOF
ClusterName=stewart-ci
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$munge_socket
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/run/slurmctld.pid
SlurmdPidFile=$dir/run/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
SlurmdParameters=config_overrides
MinJobAge=3600
NodeName=$node NodeHostname=$host NodeAddr=127.0.0.1 CPUs=2 RealMemory=$memory_mb State=UNKNOWN
PartitionName=ci Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF

slurmctld -D -i -f "$SLURM_CONF" >"$dir/log/slurmctld.stderr" 2>&1 &
pids+=($!)
slurmd -D -f "$SLURM_CONF" -N "$node" >"$dir/log/slurmd.stderr" 2>&1 &
pids+=($!)

# Wait for the node to be idle; name the log of whichever daemon is missing.
state=""
for _ in $(seq 1 $((timeout_s * 2))); do
  kill -0 "${pids[1]}" 2>/dev/null || fail "slurmctld exited" "$dir/log/slurmctld.log"
  kill -0 "${pids[2]}" 2>/dev/null || fail "slurmd exited" "$dir/log/slurmd.log"
  state=$(sinfo -h -n "$node" -o %T 2>/dev/null || true)
  [ "$state" = idle ] && break
  sleep 0.5
done
if [ "$state" != idle ]; then
  if [ -z "$state" ]; then
    fail "sinfo got no answer from slurmctld within ${timeout_s} s" "$dir/log/slurmctld.log"
  fi
  fail "node $node is '$state', not idle, after ${timeout_s} s" "$dir/log/slurmd.log"
fi
echo "slurm: node $node idle (2 CPUs, partition ci); munged, slurmctld, slurmd PIDs ${pids[*]}; logs in $dir/log"

"$@"
