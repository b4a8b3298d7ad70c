#!/usr/bin/env bash
# Installs every system package stewart-hil needs on a fresh Debian machine (run as root).
# Called first by .ci/run; run it by hand once on a new machine.
#   rustc-web cargo-web rust-web-src rust-web-clippy lld-22 : Debian's Rust toolchain with core sources, used to
#                                             build the firmware for thumbv8m.main-none-eabihf when
#                                             rustup's target cannot be installed (see ci/build-firmware.sh)
#   qemu-system-arm                        : QEMU's mps2-an505 Cortex-M33 board for --target qemu
#   socat                                  : pseudo-terminal pairs for the serial-path tests
#   chromium                               : headless rendering check of report.html
#   gcc-arm-none-eabi                      : cross-build of the C protocol library
#   xvfb mesa-vulkan-drivers libgl1-mesa-dri libvulkan1 libegl1 libxkbcommon-x11-0 libxcursor1
#   libxi6 libxrandr2                      : the Rerun viewer on a virtual display with Mesa's
#                                             software renderer (ci/rerun-native.sh's screenshot)
set -euo pipefail
SUDO=""
if [ "$(id -u)" != 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update
$SUDO apt-get install -y --no-install-recommends \
  rustc-web cargo-web rust-web-src rust-web-clippy lld-22 \
  qemu-system-arm socat chromium gcc-arm-none-eabi pkg-config libudev-dev python3 python3-venv python3-yaml time bc \
  xvfb mesa-vulkan-drivers libgl1-mesa-dri libvulkan1 libegl1 libxkbcommon-x11-0 libxcursor1 \
  libxi6 libxrandr2
