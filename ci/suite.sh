#!/usr/bin/env bash
# The regression gate: runs every scenario (release build, target sim) against the committed
# baseline and writes the reports to runs/sim (report.md, report.html, plots/, junit.xml,
# summary.json and one MCAP per scenario). Exit 0 when every scenario passed its bounds and
# nothing drifted from reports/baseline.json; 1 on a failed bound or a drift (each named on
# stdout and in junit.xml); 2 on bad input.
#
#   bash ci/suite.sh                 # the gate (called by ci/test.sh and the GitHub workflow)
#   bash ci/suite.sh --update        # rewrite reports/baseline.json and reports/traces/ on purpose
#
# Extra arguments after the optional --update go to stewart-run (e.g. --jobs 2).
set -euo pipefail
cd "$(dirname "$0")/.."

mode=(--baseline reports/baseline.json)
if [ "${1:-}" = "--update" ]; then
  shift
  mode+=(--update-baseline)
fi

# The selection of ci/test.sh's `cargo test --workspace --release`: the same features, so its build is
# reused (with `-p stewart-runner`, dev-dependencies' features differ and the runner, clap and rayon
# compile again).
cargo build --release --locked --workspace --bins --tests
run="${CARGO_TARGET_DIR:-target}/release/stewart-run"
out=runs/sim
rm -rf "$out"
"$run" scenarios/*.yaml "${mode[@]}" --out "$out" --quiet "$@"

# The control-law comparison set (scenarios/laws): every law on the same references, each with
# bounds it must meet and a deliberately broken gain set that must fail.
"$run" scenarios/laws/*.yaml --out runs/laws --quiet "$@"

# A parameter sweep with seeded sensor noise (scenarios/sweeps): variants, pass rate, worst case.
"$run" scenarios/sweeps/*.yaml --out runs/sweeps --quiet "$@"
