#!/usr/bin/env bash
# Builds and tests the portable C implementation (firmware/c):
#   1. library + host controller with the system gcc (-std=c99 -pedantic -Wall -Wextra -Werror),
#   2. library for the Cortex-M33 with arm-none-eabi-gcc (hard float, fpv5-sp-d16, freestanding),
#   3. C unit tests under AddressSanitizer + UBSan (shared test vectors, PID sequences, decoder
#      robustness, session state machine),
#   4. the differential test: random plant streams through the Rust ControllerSession and the C
#      session must give the same replies (a small Rust generator, tests/differential),
#   5. the end-to-end test: the C controller on a socat pty pair against a Python plant,
#   6. the digital twin (stewart-model) in closed loop with the C controller over a pty, against
#      the same loop with the Rust session in-process.
# Needs: gcc, make, python3, socat, gcc-arm-none-eabi (ci/install-system-packages.sh), cargo.
set -euo pipefail
cd "$(dirname "$0")/../firmware/c"
JOBS="${JOBS:-2}"
# The Rust host tools (tests/differential, in the root workspace) build with the selection of
# ci/test.sh's `cargo test --workspace --release`, so they reuse its build of serde and the model
# instead of compiling them again with other features.
export CARGO_FLAGS="${CARGO_FLAGS:---workspace --bins --tests}"

echo "== host build (gcc)"
make -j"$JOBS" host
echo "== Cortex-M33 build (arm-none-eabi-gcc)"
make -j"$JOBS" arm
arm-none-eabi-size -t build/arm/libstewart.a | tail -1
echo "== C unit tests (ASan + UBSan)"
make -j"$JOBS" unit-test
echo "== differential test against the Rust session"
make differential-test
echo "== end-to-end over a pty (socat)"
make e2e-test
echo "== the twin in closed loop with the C controller over a pty"
make twin-test
echo "== firmware/c: all builds and tests passed"
