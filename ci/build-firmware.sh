#!/usr/bin/env bash
# Builds the controller firmwares for thumbv8m.main-none-eabihf (Cortex-M33 with FPU) and prints
# each ELF's path and size.
#
#   ci/build-firmware.sh [--lint] [BOARD...] [-- CARGO_ARGS...]
#
#   BOARD       qemu-an505 and/or frdm-mcxn947 (default: both)
#   --lint      also run `cargo fmt --check` and `cargo clippy -- -D warnings` on each firmware
#               (and on qemu-an505's host tool, fw-probe, and on firmware/runtime's Cortex-M parts)
#   CARGO_ARGS  passed to `cargo build`, e.g. `-- --features deliberate-panic`
#
# Toolchain: rustup's target when `rustup target list --installed` lists it (install it with
# `rustup target add thumbv8m.main-none-eabihf`); otherwise Debian's toolchain (apt packages
# rustc-web cargo-web rust-web-src lld-22, see ci/install-system-packages.sh): /usr/bin/cargo with
# RUSTC_BOOTSTRAP=1 and `-Z build-std=core`, linked by ld.lld. Exits non-zero on any failure.
#
# Each firmware builds into its own firmware/<board>/target/, whatever CARGO_TARGET_DIR says: that
# is where `stewart-run --target qemu` and the tests look for the ELF.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
TARGET=thumbv8m.main-none-eabihf
PROFILE=release

LINT=0
BOARDS=()
CARGO_ARGS=()
while [ $# -gt 0 ]; do
  case "$1" in
    --lint) LINT=1 ;;
    qemu-an505 | frdm-mcxn947) BOARDS+=("$1") ;;
    --) shift; CARGO_ARGS=("$@"); break ;;
    -h | --help) sed -n '2,15p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "build-firmware: unknown argument '$1' (boards: qemu-an505 frdm-mcxn947; see --help)" >&2; exit 2 ;;
  esac
  shift
done
if [ ${#BOARDS[@]} -eq 0 ]; then BOARDS=(qemu-an505 frdm-mcxn947); fi

fail() { echo "build-firmware: $*" >&2; exit 1; }

# rustfmt needs no target: any cargo with the fmt component will do (rustup's, usually). The host
# tool is built by that host toolchain too, without the Debian settings made below.
FMT_CARGO="$(command -v cargo || true)"
HOST_PATH="$PATH"
host_cargo() { env -u RUSTC -u RUSTC_BOOTSTRAP -u CARGO_TARGET_THUMBV8M_MAIN_NONE_EABIHF_LINKER PATH="$HOST_PATH" "$FMT_CARGO" "$@"; }

# --- choose the toolchain -------------------------------------------------------------------------
BUILD_STD=()
if command -v rustup >/dev/null 2>&1 && rustup target list --installed 2>/dev/null | grep -qx "$TARGET"; then
  CARGO=(cargo)
  TOOLCHAIN="rustup ($(rustc --version))"
else
  [ -x /usr/bin/cargo ] && [ -x /usr/bin/rustc ] \
    || fail "no $TARGET toolchain: run 'rustup target add $TARGET', or install Debian's rustc-web cargo-web rust-web-src lld-22 (ci/install-system-packages.sh)"
  SYSROOT="$(/usr/bin/rustc --print sysroot)"
  [ -f "$SYSROOT/lib/rustlib/src/rust/library/Cargo.lock" ] \
    || fail "Debian's rustc has no core sources at $SYSROOT/lib/rustlib/src/rust/library: install rust-web-src"
  LLD=""
  for candidate in ld.lld ld.lld-22 ld.lld-21 ld.lld-20 ld.lld-19; do
    if command -v "$candidate" >/dev/null 2>&1; then LLD="$(command -v "$candidate")"; break; fi
  done
  [ -n "$LLD" ] || fail "no ld.lld linker found: install lld-22"
  export RUSTC=/usr/bin/rustc RUSTC_BOOTSTRAP=1
  export CARGO_TARGET_THUMBV8M_MAIN_NONE_EABIHF_LINKER="$LLD"
  # Debian's cargo-clippy (package rust-web-clippy) drives clippy-driver from /usr/bin.
  export PATH="/usr/bin:$PATH"
  CARGO=(/usr/bin/cargo)
  BUILD_STD=(-Z build-std=core)
  TOOLCHAIN="Debian ($(/usr/bin/rustc --version), build-std, $(basename "$LLD"))"
fi
echo "build-firmware: toolchain: $TOOLCHAIN"

SIZE=""
for candidate in llvm-size llvm-size-22 arm-none-eabi-size; do
  if command -v "$candidate" >/dev/null 2>&1; then SIZE="$candidate"; break; fi
done

# --- lint the shared runtime's Cortex-M parts --------------------------------------------------------
# The boards' clippy lints only their own crates; the workspace's host clippy builds stewart-runtime
# without its `cortex-m` and `defmt` features. Lint those on the host (nothing is linked).
if [ "$LINT" = 1 ]; then
  (cd "$ROOT" && host_cargo clippy --quiet -p stewart-runtime --all-targets --features cortex-m,defmt -- -D warnings) \
    || fail "firmware/runtime (features cortex-m, defmt) has clippy warnings"
fi

# --- build -----------------------------------------------------------------------------------------
for board in "${BOARDS[@]}"; do
  dir="$ROOT/firmware/$board"
  elf="$dir/target/$TARGET/$PROFILE/stewart-fw-$board"
  echo "build-firmware: building $board"
  (cd "$dir" && CARGO_TARGET_DIR="$dir/target" "${CARGO[@]}" build --release "${BUILD_STD[@]}" "${CARGO_ARGS[@]}") \
    || fail "$board failed to build"
  if [ "$LINT" = 1 ]; then
    [ -n "$FMT_CARGO" ] || fail "--lint needs a cargo with rustfmt on PATH"
    (cd "$dir" && host_cargo fmt --check) || fail "$board is not rustfmt-clean (run 'cargo fmt' in firmware/$board)"
    (cd "$dir" && CARGO_TARGET_DIR="$dir/target" "${CARGO[@]}" clippy --release "${BUILD_STD[@]}" "${CARGO_ARGS[@]}" -- -D warnings) \
      || fail "$board has clippy warnings"
  fi
  if [ "$LINT" = 1 ] && [ -f "$dir/host-tools/Cargo.toml" ]; then
    # The board's host tool (fw-probe) builds for the host: run from the repository root so that
    # the firmware's .cargo/config.toml (target thumbv8m) does not apply.
    (cd "$ROOT" && host_cargo fmt --check --manifest-path "firmware/$board/host-tools/Cargo.toml") \
      || fail "firmware/$board/host-tools is not rustfmt-clean"
    (cd "$ROOT" && host_cargo clippy --quiet --manifest-path "firmware/$board/host-tools/Cargo.toml" -- -D warnings) \
      || fail "firmware/$board/host-tools has clippy warnings"
  fi
  [ -f "$elf" ] || fail "$board built but $elf is missing"
  echo "build-firmware: $board ELF: $elf"
  if [ -n "$SIZE" ]; then "$SIZE" "$elf"; else echo "  $(stat -c %s "$elf") bytes (no llvm-size or arm-none-eabi-size for the section sizes)"; fi
done
