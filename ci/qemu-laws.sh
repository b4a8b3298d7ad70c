#!/usr/bin/env bash
# The control laws and lab 4 on the firmware in QEMU: the heave- and roll-step tasks of
# scenarios/laws/ (four laws each) and scenarios/labs/04-latency-qemu/ run on --target sim and
# --target qemu (lockstep; outputs in $QEMU_LAWS_OUT/{laws,lab4}/{sim,qemu}); then
# tests/law_comparison.rs checks that the qemu law-comparison tables carry the firmware's
# compute time per update, ordered as the M33 instruction counts of firmware/control/m33-count
# (pid, leg_pid_ff well below pose_pid, computed_torque), with every other column equal to sim's,
# and tests/labs.rs checks lab 4 part B (same verdicts and step responses as sim, timing measured).
# Prints the compute-time medians.
#
#   ci/qemu-laws.sh [--jobs N]          (QEMU_LAWS_OUT defaults to runs/qemu-laws)
#
# Needs qemu-system-arm (ci/install-system-packages.sh); builds the firmware with
# ci/build-firmware.sh. Exits non-zero if anything fails.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
OUT="${QEMU_LAWS_OUT:-$ROOT/runs/qemu-laws}"
JOBS=()
while [ $# -gt 0 ]; do
  case "$1" in
    --jobs) JOBS=(--jobs "${2:?--jobs needs a number}"); shift ;;
    -h | --help) sed -n '2,14p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "qemu-laws: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
  shift
done
command -v qemu-system-arm >/dev/null \
  || { echo "qemu-laws: qemu-system-arm not found (run ci/install-system-packages.sh)" >&2; exit 2; }

cd "$ROOT"
mkdir -p "$OUT"
bash ci/build-firmware.sh qemu-an505 > /dev/null
# The selection of ci/test.sh's `cargo test --workspace --release`: the same features, so its build is
# reused (with `-p stewart-runner`, dev-dependencies' features differ and the runner, clap and rayon
# compile again).
cargo build --release --quiet --workspace --bins --tests
RUN="$(cd "$ROOT" && realpath -m "${CARGO_TARGET_DIR:-target}")/release/stewart-run"
LAWS=(scenarios/laws/heave_step_*.yaml scenarios/laws/roll_step_*.yaml)
LAB4=(scenarios/labs/04-latency-qemu/*.yaml)

for target in sim qemu; do
  echo "qemu-laws: ${#LAWS[@]} law scenarios and ${#LAB4[@]} lab-4 scenarios on $target"
  "$RUN" --quiet --no-record --target "$target" "${JOBS[@]}" --out "$OUT/laws/$target" "${LAWS[@]}" \
    > "$OUT/laws-$target.stdout.txt" 2>&1 || { cat "$OUT/laws-$target.stdout.txt"; exit 1; }
  "$RUN" --quiet --no-record --target "$target" "${JOBS[@]}" --out "$OUT/lab4/$target" "${LAB4[@]}" \
    > "$OUT/lab4-$target.stdout.txt" 2>&1 || { cat "$OUT/lab4-$target.stdout.txt"; exit 1; }
done

python3 - "$OUT/laws/qemu/summary.json" <<'PY'
import json, sys
summary = json.load(open(sys.argv[1]))
for task in summary["law_comparison"]:
    cells = ", ".join(f"{r['law']} {r['compute_time_s']['median'] * 1e6:.0f}" for r in task["rows"])
    print(f"qemu-laws: {task['task']}: compute median per update [µs, QEMU host time]: {cells}")
PY
echo "qemu-laws: load average $(cut -d' ' -f1-3 /proc/loadavg)"
STEWART_QEMU_LAWS_RUNS="$OUT" cargo test --release --quiet --workspace \
  --test law_comparison --test labs -- --ignored qemu
echo "qemu-laws: passed"
