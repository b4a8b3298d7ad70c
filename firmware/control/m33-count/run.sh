#!/usr/bin/env bash
# Builds m33-count and runs it in QEMU with -icount shift=0 (1 ns of virtual time per instruction).
# Toolchain: rustup's thumbv8m target if installed, else Debian's rustc with build-std (as
# ci/build-firmware.sh does).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"
if rustup target list --installed 2>/dev/null | grep -q thumbv8m.main-none-eabihf; then
  cargo build --release
else
  LLD=$(command -v ld.lld || command -v ld.lld-22 || command -v rust-lld || true)
  RUSTC=/usr/bin/rustc RUSTC_BOOTSTRAP=1 \
    CARGO_TARGET_THUMBV8M_MAIN_NONE_EABIHF_LINKER="${LLD:-rust-lld}" \
    /usr/bin/cargo build --release -Z build-std=core
fi
exec qemu-system-arm -machine mps2-an505 -cpu cortex-m33 -display none -monitor none \
  -icount shift=0 -semihosting-config enable=on,target=native \
  -kernel target/thumbv8m.main-none-eabihf/release/m33-count
