#!/usr/bin/env bash
# The project's test command (README "Test"): formatting, lints, every crate's tests, the firmware
# builds, and the scenario suite. Run from anywhere; it installs the system packages it needs first
# (as root, or with sudo).
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s\n' "$*"; }

step "system packages (ci/install-system-packages.sh; nothing to do when they are installed)"
bash ci/install-system-packages.sh

step "cargo fmt --check"
cargo fmt --all -- --check

step "rust-version in Cargo.toml and the README = what the locked dependencies need"
bash ci/check-rust-version.sh

step "cargo clippy (host crates)"
cargo clippy --workspace --all-targets -- -D warnings

step "cargo test (host crates and end-to-end tests)"
cargo test --workspace --release

step "shared no_std crates build for thumbv8m.main-none-eabihf"
bash firmware/check-thumb.sh

step "firmware: qemu-an505 and frdm-mcxn947 (fmt, clippy, build)"
bash ci/build-firmware.sh --lint
# A CARGO_TARGET_DIR set elsewhere must not move the ELFs (the build is a no-op here).
CARGO_TARGET_DIR="$(mktemp -d)" bash ci/build-firmware.sh qemu-an505 > /dev/null

step "firmware in QEMU: handshake, lockstep bit-exactness, reset, panic exit code"
bash ci/qemu-smoke.sh

step "scenario suite against the committed baseline (report in runs/sim)"
bash ci/suite.sh

step "Slurm: the shipped job array on a single-node cluster equals one machine; lost, requeued, foreign shards refused"
bash ci/slurm-test.sh

step "shard examples: the GitHub matrix with actionlint, the Kubernetes Indexed Job with its schema"
bash ci/validate-shard-examples.sh

step "C99 protocol + PID library: host and Cortex-M33 builds, vectors, sanitizers, pty tests"
bash ci/build-c.sh

step "the C controller on a pty against stewart-run --target serial equals --target sim"
python3 firmware/c/tests/serial_scenarios.py --stewart-run "${CARGO_TARGET_DIR:-target}/release/stewart-run" \
  --controller firmware/c/build/host/stewart_c_controller --out runs/c-serial scenarios/pid_*.yaml

step "serial timing at 115200 baud through the link emulator with the C controller (the Rust controller's ran in cargo test)"
cargo test --release --quiet -p stewart-runner --test link_timing -- --ignored

step "HIL suite: paper and PID scenarios on the firmware in QEMU against sim, serial-path tests"
HIL_OUT="$PWD/runs/hil" bash ci/hil-suite.sh   # runs/hil/{sim,qemu}: keeps the suite report in runs/sim

step "control laws and lab 4 part B on the firmware in QEMU: compute-time column, verdicts as sim"
QEMU_LAWS_OUT="$PWD/runs/qemu-laws" bash ci/qemu-laws.sh

step "recordings in the stock Rerun viewer (pip rerun-sdk, no rerun feature): URDF, /tf, plots, screenshot"
bash ci/rerun-native.sh

step "viewers: replay, --rerun-live, --foxglove-live (features rerun, foxglove-live; sim and QEMU)"
bash ci/viz-tests.sh
