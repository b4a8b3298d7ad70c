#!/usr/bin/env bash
# Installs every system package stewart-hil needs on a fresh Debian machine (run as root).
# Called first by ci/test.sh (the test command) and by .ci/run; a second call installs nothing.
#   rustc-web cargo-web rust-web-src rust-web-clippy lld-22 : Debian's Rust toolchain with core sources, used to
#                                             build the firmware for thumbv8m.main-none-eabihf when
#                                             rustup's target cannot be installed (see ci/build-firmware.sh)
#   qemu-system-arm                        : QEMU's mps2-an505 Cortex-M33 board for --target qemu
#   socat                                  : pseudo-terminal pairs for the serial-path tests
#   chromium                               : headless rendering check of report.html
#   gcc-arm-none-eabi                      : cross-build of the C protocol library
#   slurm-wlm munge                        : a single-node Slurm cluster for the job-array test
#                                             (ci/slurm-cluster.sh, ci/slurm-test.sh)
#   shellcheck                             : lint of the shipped Slurm script (ci/validate-shard-examples.sh)
#   nodejs npm (only when npm is missing)  : actionlint from npm (ci/validate-shard-examples.sh)
#   xvfb mesa-vulkan-drivers libgl1-mesa-dri libvulkan1 libegl1 libxkbcommon-x11-0 libxcursor1
#   libxi6 libxrandr2                      : the Rerun viewer on a virtual display with Mesa's
#                                             software renderer (ci/rerun-native.sh's screenshot)
set -euo pipefail
SUDO=""
if [ "$(id -u)" != 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
PACKAGES=(
  rustc-web cargo-web rust-web-src rust-web-clippy lld-22
  qemu-system-arm socat chromium gcc-arm-none-eabi pkg-config libudev-dev python3 python3-venv python3-yaml time bc
  slurm-wlm munge shellcheck
  xvfb mesa-vulkan-drivers libgl1-mesa-dri libvulkan1 libegl1 libxkbcommon-x11-0 libxcursor1
  libxi6 libxrandr2
)
# Already installed (a second call, e.g. from ci/test.sh after .ci/run): nothing to do, no network.
if dpkg-query -W -f='${Status}\n' "${PACKAGES[@]}" 2>/dev/null | grep -vq '^install ok installed$' ||
  [ "$(dpkg-query -W -f='${Status}\n' "${PACKAGES[@]}" 2>/dev/null | wc -l)" != "${#PACKAGES[@]}" ]; then
  $SUDO apt-get update
  $SUDO apt-get install -y --no-install-recommends "${PACKAGES[@]}"
else
  echo "install-system-packages: all ${#PACKAGES[@]} packages already installed"
fi
# Node.js and npm (actionlint's npm package, ci/validate-shard-examples.sh): these machines have
# Node.js 20 with npm from NodeSource already; a plain Debian gets its own nodejs and npm.
if ! command -v npm >/dev/null; then
  $SUDO apt-get update
  $SUDO apt-get install -y --no-install-recommends nodejs npm
fi
