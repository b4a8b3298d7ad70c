#!/usr/bin/env bash
# Loop rates through the link emulator (ci/link-emulator) at 115200, 230400 and 921600 baud 8N1
# against the wire limits of PROTOCOL.md §8 (README "Targets"): for each baud and controller
# (the Rust controller loop on a tty, and the C controller when firmware/c is built),
#   1. lockstep: a 1 kHz PID scenario (the period only enters the arithmetic), round trips/s;
#   2. real time at 1.25 × one round trip on the wire (the fastest period stewart-run accepts,
#      with margin for the controller and the host), achieved rate and misses;
#   3. real time at 1 kHz with --allow-overrun: samples/s, misses and the largest backlog.
# Each figure is the median of N runs (default 3). Prints a markdown table, the load average
# and the CPU.
#
#   bash ci/bench-link.sh        # N = 3
#   bash ci/bench-link.sh 5
set -euo pipefail
cd "$(dirname "$0")/.."
RUNS="${1:-3}"

cargo build --release --locked --quiet -p stewart-runner -p stewart-link-emulator
BIN="$(realpath -m "${CARGO_TARGET_DIR:-target}")/release"
C_CONTROLLER="$PWD/firmware/c/build/host/stewart_c_controller"
WORK="$(mktemp -d /tmp/stewart-bench-link.XXXXXX)"
PIDS=()
cleanup() {
  for pid in "${PIDS[@]}"; do kill "$pid" 2>/dev/null || true; done
  rm -rf "$WORK"
}
trap cleanup EXIT

cat > "$WORK/lockstep.yaml" <<'EOF'
name: bench_lockstep
duration_s: 1.0
controller: {kind: pid, period_s: 0.001, kp: 20000, ki: 200000, kd: 40, anti_windup: clamp}
reference:
  add:
    - step: {axis: z, amplitude: 0.01, at_s: 0.05}
EOF
cat > "$WORK/overrun.yaml" <<'EOF'
name: bench_overrun
duration_s: 1.0
controller: {kind: pid, period_s: 0.001, kp: 20000, ki: 200000, kd: 40, anti_windup: clamp}
reference:
  add:
    - step: {axis: z, amplitude: 0.01, at_s: 0.05}
EOF

controllers=(rust)
[ -x "$C_CONTROLLER" ] && controllers+=(c)
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg); $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')"
echo "| baud | controller | wire limit | lockstep (rate over the run) | / limit | lockstep round trip, median (wire: 68 bytes) | real time at 1.25 round trips | misses of 1 s | real time at 1 kHz (--allow-overrun) | misses | largest backlog |"
echo "|---|---|---|---|---|---|---|---|---|---|---|"
for baud in 115200 230400 921600; do
  period_s="$(python3 -c "import math; print(math.ceil(680e6 * 1.25 / $baud) / 1e6)")"
  cat > "$WORK/realtime.yaml" <<EOF
name: bench_realtime
duration_s: 1.0
controller: {kind: open_loop, period_s: $period_s, source: constant, voltage_v: 1.0}
EOF
  for controller in "${controllers[@]}"; do
    for i in $(seq "$RUNS"); do
      "$BIN/link-emulator" --baud "$baud" --link-a "$WORK/plant" --link-b "$WORK/controller" > "$WORK/emulator.log" 2>/dev/null &
      emulator=$!
      PIDS+=("$emulator")
      for _ in $(seq 200); do grep -q ready "$WORK/emulator.log" 2>/dev/null && break; sleep 0.02; done
      if [ "$controller" = rust ]; then
        "$BIN/tty-controller" --device "$WORK/controller" &
      else
        "$C_CONTROLLER" --device "$WORK/controller" --baud "$baud" 2>/dev/null &
      fi
      PIDS+=("$!")
      target="serial:$WORK/plant"
      "$BIN/stewart-run" --quiet --no-record --target "$target" --baud "$baud" \
        --out "$WORK/l$i" "$WORK/lockstep.yaml" > /dev/null 2>&1 || true
      "$BIN/stewart-run" --quiet --no-record --target "$target" --baud "$baud" --pacing realtime \
        --out "$WORK/r$i" "$WORK/realtime.yaml" > /dev/null 2>&1 || true
      "$BIN/stewart-run" --quiet --no-record --target "$target" --baud "$baud" --pacing realtime \
        --allow-overrun --out "$WORK/o$i" "$WORK/overrun.yaml" > /dev/null 2>&1 || true
      kill "$emulator"
      wait "$emulator" 2>/dev/null || true
      wait 2>/dev/null || true
      PIDS=()
    done
    python3 - "$WORK" "$RUNS" "$baud" "$controller" "$period_s" <<'EOF'
import json, statistics, sys
work, runs, baud, controller, period_s = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4], float(sys.argv[5])
def timing(kind, i):
    try:
        return json.load(open(f"{work}/{kind}{i}/summary.json"))["scenarios"][0]["timing"]
    except (OSError, KeyError, IndexError, ValueError):
        return None
def median(kind, key):
    def value(t):
        v = t.get(key)
        return v["median"] if isinstance(v, dict) else v
    values = [value(t) for t in (timing(kind, i) for i in range(1, runs + 1)) if t and value(t) is not None]
    return statistics.median(values) if values else float("nan")
limit = timing("l", 1)["wire_limited_rate_hz"]
lock = median("l", "achieved_rate_hz")
backlog = statistics.median([t["backlog_bytes"]["max"] for t in (timing("o", i) for i in range(1, runs + 1)) if t])
rtt = median("l", "latency_s")
print(f"| {baud} | {controller} | {limit:.1f} Hz | {lock:.1f} Hz | {lock / limit * 100:.1f} % "
      f"| {rtt * 1e3:.3f} ms ({68 * 10 / int(baud) * 1e3:.3f} ms) "
      f"| {median('r', 'achieved_rate_hz'):.1f} Hz (period {period_s * 1e3:.3f} ms) | {median('r', 'misses'):.0f} "
      f"| {median('o', 'achieved_rate_hz'):.0f} samples/s | {median('o', 'misses'):.0f} of 1001 | {backlog:.0f} B |")
EOF
  done
done
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg); medians of $RUNS runs"
