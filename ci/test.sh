#!/usr/bin/env bash
# The project's test command (README "Test"): formatting, lints, every crate's tests, the firmware
# builds, and the scenario suite. Run from anywhere; needs ci/install-system-packages.sh once.
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s\n' "$*"; }

step "cargo fmt --check"
cargo fmt --all -- --check

step "cargo clippy (host crates)"
cargo clippy --workspace --all-targets -- -D warnings

step "cargo test (host crates and end-to-end tests)"
cargo test --workspace --release

step "shared no_std crates build for thumbv8m.main-none-eabihf"
bash firmware/check-thumb.sh

step "firmware: qemu-an505 and frdm-mcxn947 (fmt, clippy, build)"
bash ci/build-firmware.sh --lint

step "firmware in QEMU: handshake, lockstep bit-exactness, reset, panic exit code"
bash ci/qemu-smoke.sh

step "scenario suite against the committed baseline (report in runs/sim)"
bash ci/suite.sh

step "C99 protocol + PID library: host and Cortex-M33 builds, vectors, sanitizers, pty tests"
bash ci/build-c.sh

step "the C controller on a pty against stewart-run --target serial equals --target sim"
python3 firmware/c/tests/serial_scenarios.py --stewart-run target/release/stewart-run \
  --controller firmware/c/build/host/stewart_c_controller --out runs/c-serial scenarios/pid_*.yaml

step "serial timing at 115200 baud through the link emulator with the C controller (the Rust controller's ran in cargo test)"
cargo test --release --quiet -p stewart-runner --test link_timing -- --ignored

step "HIL suite: paper and PID scenarios on the firmware in QEMU against sim, serial-path tests"
HIL_OUT="$PWD/runs/hil" bash ci/hil-suite.sh   # runs/hil/{sim,qemu}: keeps the suite report in runs/sim

step "control laws and lab 4 part B on the firmware in QEMU: compute-time column, verdicts as sim"
QEMU_LAWS_OUT="$PWD/runs/qemu-laws" bash ci/qemu-laws.sh

step "viewers: replay, --rerun-live, --foxglove-live (features rerun, foxglove-live; sim and QEMU)"
bash ci/viz-tests.sh
