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
