#!/usr/bin/env bash
# Builds the no_std crates stewart-control, stewart-protocol and stewart-runtime (with its
# Cortex-M parts: SysTick clock, receive buffer, defmt log) for the firmware target (Cortex-M33,
# thumbv8m.main-none-eabihf): with rustup's target when it is installed, otherwise with Debian's
# toolchain (/usr/bin/cargo + rust-src) and -Z build-std=core.
set -euo pipefail
cd "$(dirname "$0")/.."
target=thumbv8m.main-none-eabihf
target_dir="${CARGO_TARGET_DIR_THUMB:-target/thumb-check}"
packages=(-p stewart-control -p stewart-protocol -p stewart-runtime
          --features stewart-runtime/cortex-m,stewart-runtime/defmt)

if command -v rustup >/dev/null 2>&1 && rustup target list --installed 2>/dev/null | grep -qx "$target"; then
    echo "check-thumb: rustup toolchain with installed target $target"
    cargo build --release --target "$target" --target-dir "$target_dir" "${packages[@]}"
elif [ -x /usr/bin/cargo ] && [ -x /usr/bin/rustc ]; then
    echo "check-thumb: Debian toolchain $(/usr/bin/rustc --version) with -Z build-std=core"
    # Debian's cargo must use Debian's rustc, not a rustup proxy earlier in PATH.
    RUSTC=/usr/bin/rustc RUSTC_BOOTSTRAP=1 /usr/bin/cargo build --release -Z build-std=core \
        --target "$target" --target-dir "$target_dir" "${packages[@]}"
else
    echo "check-thumb: no toolchain for $target: install rustup's target" \
        "(rustup target add $target) or Debian's rustc-web cargo-web rust-web-src" >&2
    exit 2
fi
echo "check-thumb: stewart-control, stewart-protocol and stewart-runtime build for $target"
