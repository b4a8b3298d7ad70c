#!/usr/bin/env bash
# Smoke test of the QEMU controller firmware, without the runner:
#   1. boots firmware/qemu-an505 in qemu-system-arm (mps2-an505) with its UART on a local TCP socket
#      (nodelay), then on a Unix socket, and runs fw-probe against it each time: handshake, lockstep
#      commands compared bit for bit with the host build of the session, reset, refusals, the pose
#      stream, the lockstep round-trip rate, real-time samples;
#   2. boots a deliberate-panic build and checks that qemu-system-arm exits non-zero.
# Logs (defmt, decoded when defmt-print is installed) go to $QEMU_SMOKE_OUT (default
# runs/qemu-smoke). Ends with 'qemu-smoke: N passed, M failed' and exits non-zero on any failure.
#
#   ci/qemu-smoke.sh [--round-trips N]
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
OUT="${QEMU_SMOKE_OUT:-$ROOT/runs/qemu-smoke}"
ROUND_TRIPS=2000
while [ $# -gt 0 ]; do
  case "$1" in
    --round-trips) ROUND_TRIPS="${2:?--round-trips needs a number}"; shift ;;
    -h | --help) sed -n '2,11p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "qemu-smoke: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
  shift
done
mkdir -p "$OUT"

FW_DIR="$ROOT/firmware/qemu-an505"
ELF="$FW_DIR/target/thumbv8m.main-none-eabihf/release/stewart-fw-qemu-an505"
PANIC_ELF="$OUT/stewart-fw-qemu-an505-deliberate-panic.elf"
PROBE="$(cd "$ROOT" && realpath -m "${CARGO_TARGET_DIR:-target}")/release/fw-probe"
QEMU=(qemu-system-arm -machine mps2-an505 -cpu cortex-m33 -display none -monitor none
      -semihosting-config enable=on,target=native)

command -v qemu-system-arm >/dev/null || { echo "qemu-smoke: qemu-system-arm not found (apt-get install qemu-system-arm)" >&2; exit 2; }

# Deliberate-panic variant first, copied aside, then the normal build (which stays in target/).
bash "$ROOT/ci/build-firmware.sh" qemu-an505 -- --features deliberate-panic
cp "$ELF" "$PANIC_ELF"
bash "$ROOT/ci/build-firmware.sh" qemu-an505
# The probe is a host program of the root workspace: build it from the repository root so that the
# firmware's .cargo/config.toml (target thumbv8m) does not apply. The selection of ci/test.sh's
# `cargo test --workspace --release`: the same features, so its build is reused.
(cd "$ROOT" && cargo build --release --quiet --locked --workspace --bins --tests)

decode_log() { # raw defmt stream, ELF, text output
  if command -v defmt-print >/dev/null 2>&1; then
    defmt-print -e "$2" < "$1" > "$3" 2>&1 || true
  else
    echo "(defmt-print not installed: cargo install defmt-print; raw log in $1)" > "$3"
  fi
}

PASSED=0
FAILED=0
QEMU_PID=""
cleanup() { if [ -n "$QEMU_PID" ]; then kill "$QEMU_PID" 2>/dev/null || true; fi; }
trap cleanup EXIT

# --- 1. handshake, lockstep, reset, rate, real time: over a TCP and over a Unix socket -------------
probe_firmware() { # name, chardev options, fw-probe address
  local name="$1" chardev="$2" address="$3"
  "${QEMU[@]}" -chardev "socket,id=plant,$chardev,server=on,wait=on" -serial chardev:plant \
    -kernel "$ELF" > "$OUT/firmware-$name.defmt" 2> "$OUT/qemu-stderr-$name.txt" &
  QEMU_PID=$!
  echo "qemu-smoke: fw-probe over $name ($address)"
  if timeout 300 "$PROBE" --connect "$address" --round-trips "$ROUND_TRIPS" | tee "$OUT/probe-$name.txt"; then
    PASSED=$((PASSED + 1))
  else
    echo "qemu-smoke: FAILED: fw-probe over $name (QEMU stderr: $OUT/qemu-stderr-$name.txt)" >&2
    FAILED=$((FAILED + 1))
  fi
  kill "$QEMU_PID" 2>/dev/null || true
  wait "$QEMU_PID" 2>/dev/null || true
  QEMU_PID=""
  decode_log "$OUT/firmware-$name.defmt" "$ELF" "$OUT/firmware-$name.log"
  echo "qemu-smoke: firmware log ($OUT/firmware-$name.log), last lines:"
  tail -n 3 "$OUT/firmware-$name.log" | sed 's/^/  /'
}
PORT="$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
# nodelay=on: without it every small frame waits for Nagle's algorithm.
probe_firmware tcp "host=127.0.0.1,port=$PORT,nodelay=on" "127.0.0.1:$PORT"
SOCKET="$OUT/plant.sock"
rm -f "$SOCKET"
probe_firmware unix "path=$SOCKET" "unix:$SOCKET"
rm -f "$SOCKET"

# --- 2. a panic ends QEMU with a non-zero exit status -----------------------------------------------
set +e
timeout 30 "${QEMU[@]}" -serial null -kernel "$PANIC_ELF" > "$OUT/panic.defmt" 2> "$OUT/panic-stderr.txt"
PANIC_STATUS=$?
set -e
decode_log "$OUT/panic.defmt" "$PANIC_ELF" "$OUT/panic.log"
if [ "$PANIC_STATUS" -ne 0 ] && [ "$PANIC_STATUS" -ne 124 ]; then
  echo "qemu-smoke: deliberate panic: qemu-system-arm exited with status $PANIC_STATUS"
  PASSED=$((PASSED + 1))
else
  echo "qemu-smoke: FAILED: the deliberate-panic build ended with status $PANIC_STATUS (0 = semihosting exit lost, 124 = hung)" >&2
  FAILED=$((FAILED + 1))
fi
grep -h "panic" "$OUT/panic.log" | sed 's/^/  /' || true

echo "qemu-smoke: $PASSED passed, $FAILED failed"
[ "$FAILED" -eq 0 ]
