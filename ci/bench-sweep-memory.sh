#!/usr/bin/env bash
# Peak RSS of `stewart-run --stream-summary` over sweeps of 100, 10 000 and 100 000 variants
# (0.1 s PID scenarios at 1 kHz, Monte Carlo draws of kd, one job, no recording).
# Usage: bash ci/bench-sweep-memory.sh [counts...]   (default: 100 10000 100000)
set -euo pipefail
cd "$(dirname "$0")/.."
counts=("$@")
[ ${#counts[@]} -gt 0 ] || counts=(100 10000 100000)
cargo build --release -q -p stewart-runner
bin="${CARGO_TARGET_DIR:-target}/release/stewart-run"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
printf '%10s  %14s  %12s  %12s\n' variants "peak RSS [MB]" "user CPU [s]" "wall [s]"
for n in "${counts[@]}"; do
  cat > "$work/mem.yaml" <<YAML
name: mem
duration_s: 0.1
controller: {kind: pid, period_s: 0.001, kp: 20000, ki: 0, kd: 40}
reference: {add: [{step: {axis: z, amplitude: 0.002, at_s: 0.02}}]}
sweep:
  random: {count: $n, seed: 1, params: {controller.kd: {uniform: [20, 60]}}}
YAML
  /usr/bin/time -v "$bin" -q --no-record --stream-summary --jobs 1 --out "$work/out" \
    "$work/mem.yaml" > "$work/stdout" 2> "$work/time" || true
  grep -q "\"scenarios\": $n," "$work/out/summary.json" || { echo "run of $n variants failed"; cat "$work/time"; exit 1; }
  rss_kb=$(awk -F: '/Maximum resident set size/ {gsub(/ /, "", $2); print $2}' "$work/time")
  user_s=$(awk -F: '/User time/ {gsub(/ /, "", $2); print $2}' "$work/time")
  wall=$(awk '/Elapsed \(wall clock\)/ {print $NF}' "$work/time")
  printf '%10s  %14.1f  %12s  %12s\n' "$n" "$(echo "$rss_kb / 1024" | bc -l)" "$user_s" "$wall"
done
