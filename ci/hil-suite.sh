#!/usr/bin/env bash
# The hardware-in-the-loop suite: the paper's figures (scenarios/fig*.yaml) and the PID scenarios
# (scenarios/pid_*.yaml) run by stewart-run against the in-process controller (--target sim,
# outputs in $HIL_OUT/sim) and against the real firmware in QEMU's Cortex-M33 (--target qemu,
# lockstep, outputs in $HIL_OUT/qemu); then tests/hil.rs checks that both recorded bit-identical
# voltages, poses, currents and energies, and runs the serial-path tests (a socat pty pair with a
# corrupting, disconnecting proxy in front of QEMU) and the target-error tests.
# Prints each target's wall time, the host load and the lockstep round-trip rates through QEMU.
#
#   ci/hil-suite.sh [--jobs N]          (HIL_OUT defaults to runs/)
#
# Needs qemu-system-arm and socat (ci/install-system-packages.sh) and builds the firmware with
# ci/build-firmware.sh. Exits non-zero if anything fails.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
OUT="${HIL_OUT:-$ROOT/runs}"
JOBS=()
while [ $# -gt 0 ]; do
  case "$1" in
    --jobs) JOBS=(--jobs "${2:?--jobs needs a number}"); shift ;;
    -h | --help) sed -n '2,13p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "hil-suite: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
  shift
done
for tool in qemu-system-arm socat python3; do
  command -v "$tool" >/dev/null \
    || { echo "hil-suite: $tool not found (run ci/install-system-packages.sh)" >&2; exit 2; }
done

cd "$ROOT"
bash ci/build-firmware.sh qemu-an505
# The selection of ci/test.sh's `cargo test --workspace --release`: the same features, so its build is
# reused (with `-p stewart-runner`, dev-dependencies' features differ and the runner, clap and rayon
# compile again).
cargo build --release --quiet --workspace --bins --tests
RUN="$(cd "$ROOT" && realpath -m "${CARGO_TARGET_DIR:-target}")/release/stewart-run"
SCENARIOS=(scenarios/fig*.yaml scenarios/pid_*.yaml)

wall() { # target, out dir: runs the suite and prints its wall time in seconds
  local started ended
  started="$(date +%s.%N)"
  "$RUN" --quiet --target "$1" "${JOBS[@]}" --out "$2" "${SCENARIOS[@]}" > "$2.stdout.txt"
  ended="$(date +%s.%N)"
  python3 -c "print(f'{$ended - $started:.2f}')"
}
mkdir -p "$OUT"
echo "hil-suite: ${#SCENARIOS[@]} scenarios on sim -> $OUT/sim"
SIM_S="$(wall sim "$OUT/sim")"
echo "hil-suite: the same on qemu (lockstep) -> $OUT/qemu"
QEMU_S="$(wall qemu "$OUT/qemu")"
LOAD="$(cut -d' ' -f1-3 /proc/loadavg)"

python3 - "$OUT/qemu/summary.json" <<'EOF'
import json, statistics, sys
summary = json.load(open(sys.argv[1]))
print(f"{'scenario':<30} {'round trips/s':>13} {'latency median':>15} {'p95':>9} {'compute median':>15} {'retx':>5}")
rates = []
for s in summary["scenarios"]:
    t = s["timing"]
    rates.append(t["achieved_rate_hz"])
    print(f"{s['name']:<30} {t['achieved_rate_hz']:>13.0f} {t['latency_s']['median']*1e3:>12.3f} ms"
          f" {t['latency_s']['p95']*1e3:>6.2f} ms {t['compute_s']['median']*1e6:>12.0f} µs {t['retransmissions']:>5}")
print(f"median lockstep rate through QEMU: {statistics.median(rates):.0f} round trips/s "
      f"(wire limit at {summary['scenarios'][0]['timing']['baud']} baud: "
      f"{summary['scenarios'][0]['timing']['wire_limited_rate_hz']:.1f}/s)")
EOF
echo "hil-suite: wall time sim ${SIM_S} s, qemu ${QEMU_S} s (load average ${LOAD})"

echo "hil-suite: comparing sim and qemu, serial-path tests"
STEWART_HIL_RUNS="$OUT" cargo test --release --quiet --workspace --test hil -- --include-ignored
echo "hil-suite: passed"
