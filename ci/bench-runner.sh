#!/usr/bin/env bash
# The runner's performance figures of README "Benchmarks", reproducibly:
#   1. real-time factor per core of a 1 kHz PID run (100 s, default plant step, no recording),
#   2. the recording overhead (that run and the whole suite, recorded vs not),
#   3. the suite's parallel speed-up (batch wall time --jobs 1 over --jobs 2),
# each the median of N runs (default 5), with the load average before and after. On a shared
# machine, read the figures together with the load average: CPU-time figures (1, 2) are robust
# to other processes, wall-time figures (2, 3) are not.
#
#   bash ci/bench-runner.sh            # N = 5
#   bash ci/bench-runner.sh 9          # N = 9
#   bash ci/bench-runner.sh --accuracy # the default plant step against rk4 (model/README.md)
set -euo pipefail
cd "$(dirname "$0")/.."

cargo build --release --locked -p stewart-runner
run="${CARGO_TARGET_DIR:-target}/release/stewart-run"
if [ "${1:-}" = "--accuracy" ]; then
  exec python3 ci/integrator-accuracy.py --binary "$run"
fi
"$run" bench --runs "${1:-5}"
