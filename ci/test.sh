#!/usr/bin/env bash
# The project's test command (README "Test"): formatting, lints, every crate's tests, the firmware
# builds, and the scenario suite. Run from anywhere; it installs the system packages it needs first
# (as root, or with sudo).
#
#   bash ci/test.sh [JOB...]
#
# JOB: lint, host, firmware, c or viewers runs only that job's steps (the GitHub workflow runs the
# five as parallel jobs); all of them, in this file's order, without arguments. Each job also
# runs alone on a fresh clone: it builds what it needs.
set -euo pipefail
cd "$(dirname "$0")/.."

JOBS=(lint host firmware c viewers)
if [ $# -gt 0 ]; then
  for job in "$@"; do
    [[ " ${JOBS[*]} " == *" $job "* ]] || { echo "ci/test.sh: unknown job '$job' (jobs: ${JOBS[*]})" >&2; exit 2; }
  done
  JOBS=("$@")
fi
job() { [[ " ${JOBS[*]} " == *" $1 "* ]]; }
# Each step's wall time and the CPU time of its finished processes (user + system), printed as
# a table at the end: what a CI run's minutes go to.
TICKS="$(getconf CLK_TCK)"
STEP_LOG="$(mktemp)"
step_name=""; step_wall=0; step_cpu=0
children_cpu() { awk -v t="$TICKS" '{ printf "%.1f", ($16 + $17) / t }' "/proc/$$/stat"; }
end_step() {
  [ -n "$step_name" ] || return 0
  local cpu; cpu="$(children_cpu)"
  awk -v w="$((SECONDS - step_wall))" -v c="$cpu" -v c0="$step_cpu" -v n="$step_name" \
    'BEGIN { printf "%6d s %8.1f CPU-s  %s\n", w, c - c0, n }' >> "$STEP_LOG"
}
step() {
  end_step
  step_name="$*"; step_wall=$SECONDS; step_cpu="$(children_cpu)"
  printf '\n==> %s\n' "$*"
}
report_steps() {
  local status=$?
  end_step
  printf '\n==> time per step (wall, CPU of its finished processes; %s CPUs, load %s)\n' \
    "$(nproc)" "$(cut -d' ' -f1-3 /proc/loadavg)"
  cat "$STEP_LOG"
  printf '%6d s in all\n' "$SECONDS"
  rm -f "$STEP_LOG"
  return "$status"
}
trap report_steps EXIT

step "system packages (ci/install-system-packages.sh; nothing to do when they are installed)"
bash ci/install-system-packages.sh

if job lint; then
step "cargo fmt --check"
cargo fmt --all -- --check

step "rust-version in Cargo.toml and the README = what the locked dependencies need"
bash ci/check-rust-version.sh

step "the runner crates', the model's and the control and runtime crates' modules import one another without a cycle"
python3 ci/check-module-cycles.py

step "cargo clippy (host crates; meanwhile the shard examples' validators install and run, see the next step)"
# The validators' first run mostly waits for npm and PyPI: in the background, it costs no time.
shard_log="$(mktemp)"
bash ci/validate-shard-examples.sh > "$shard_log" 2>&1 &
shard_pid=$!
trap 'kill "$shard_pid" 2>/dev/null || true; report_steps' EXIT
cargo clippy --workspace --all-targets -- -D warnings

step "shard examples: the GitHub matrix with actionlint, the Kubernetes Indexed Job with its schema"
shard_status=0
wait "$shard_pid" || shard_status=$?
cat "$shard_log"
rm -f "$shard_log"
[ "$shard_status" = 0 ] || { echo "ci/test.sh: ci/validate-shard-examples.sh failed (exit $shard_status)" >&2; exit 1; }
fi

if job host; then
step "cargo test (host crates and end-to-end tests)"
cargo test --workspace --release
fi

if job firmware; then
step "shared no_std crates build for thumbv8m.main-none-eabihf"
bash firmware/check-thumb.sh

step "firmware: qemu-an505 and frdm-mcxn947 (fmt, clippy, build)"
bash ci/build-firmware.sh --lint
# A CARGO_TARGET_DIR set elsewhere must not move the ELFs (the build is a no-op here).
CARGO_TARGET_DIR="$(mktemp -d)" bash ci/build-firmware.sh qemu-an505 > /dev/null

step "firmware in QEMU: handshake, lockstep bit-exactness, reset, panic exit code"
bash ci/qemu-smoke.sh
fi

if job host; then
step "scenario suite against the committed baseline (report in runs/sim)"
bash ci/suite.sh

step "Slurm: the shipped job array on a single-node cluster equals one machine; lost, requeued, foreign shards refused"
bash ci/slurm-test.sh
fi

if job c; then
step "C99 protocol + PID library: host and Cortex-M33 builds, vectors, sanitizers, pty tests"
bash ci/build-c.sh

step "the C controller on a pty against stewart-run --target serial equals --target sim"
python3 firmware/c/tests/serial_scenarios.py --stewart-run "${CARGO_TARGET_DIR:-target}/release/stewart-run" \
  --controller firmware/c/build/host/stewart_c_controller --out runs/c-serial scenarios/pid_*.yaml

step "serial timing at 115200 baud through the link emulator with the C controller (the Rust controller's ran in cargo test)"
cargo test --release --quiet --workspace --test link_timing -- --ignored --skip pipelined_real_time_at_500
fi

if job firmware; then
step "HIL suite: paper and PID scenarios on the firmware in QEMU against sim, serial-path tests"
HIL_OUT="$PWD/runs/hil" bash ci/hil-suite.sh   # runs/hil/{sim,qemu}: keeps the suite report in runs/sim

step "control laws and lab 4 part B on the firmware in QEMU: compute-time column, verdicts as sim"
QEMU_LAWS_OUT="$PWD/runs/qemu-laws" bash ci/qemu-laws.sh
fi

if job host; then
step "recordings in the stock Rerun viewer (pip rerun-sdk, no rerun feature): URDF, /tf, plots, screenshot"
bash ci/rerun-native.sh
fi

if job viewers; then
step "viewers: replay, --rerun-live, --foxglove-live (features rerun, foxglove-live; sim and QEMU)"
# Its QEMU cases need the firmware (built by the firmware job's steps; a no-op after them).
bash ci/build-firmware.sh qemu-an505 > /dev/null
bash ci/viz-tests.sh
fi
