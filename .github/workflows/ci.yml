# CI on GitHub Actions: the same commands as .ci/run (ci/install-system-packages.sh, then
# ci/test.sh, which runs fmt, clippy, every test and the scenario suite gate ci/suite.sh), then
# the suite's outputs as artifacts and its junit.xml as a test report.
#
# Why a debian:bookworm container rather than ubuntu-latest directly: ci/install-system-packages.sh
# installs Debian bookworm packages (rustc-web, cargo-web, rust-web-src and lld-22 from
# bookworm-security, used for the thumbv8m firmware build), which Ubuntu does not have under
# those names. Running the job in the same Debian release as the development machines keeps one
# install script and the same Chromium/QEMU versions everywhere.
name: ci

on:
  push:
    branches: [main]
  pull_request:
  workflow_dispatch:

permissions:
  contents: read
  checks: write          # the JUnit test report publishes a check run
  pull-requests: write   # ... and comments on pull requests

jobs:
  test:
    runs-on: ubuntu-latest
    container: debian:bookworm
    timeout-minutes: 90
    env:
      CARGO_TERM_COLOR: always
      CI: "true"
    steps:
      - name: Base tools for checkout and rustup
        run: |
          apt-get update
          apt-get install -y --no-install-recommends ca-certificates curl git build-essential
      - uses: actions/checkout@v4
      - name: System packages (QEMU, Chromium, arm toolchain, Debian Rust for thumbv8m)
        run: bash ci/install-system-packages.sh
      - name: Rust toolchain (rustup, with rustfmt and clippy)
        run: |
          curl --proto '=https' --tlsv1.2 -sSf https://sh.rustup.rs | sh -s -- -y --profile minimal --component rustfmt,clippy
          echo "$HOME/.cargo/bin" >> "$GITHUB_PATH"
      - uses: actions/cache@v4
        with:
          path: |
            ~/.cargo/registry
            ~/.cargo/git
            target
          key: cargo-${{ hashFiles('Cargo.lock') }}
          restore-keys: cargo-
      - name: Test (fmt, clippy, cargo test, scenario suite against reports/baseline.json)
        run: bash ci/test.sh
      - name: Upload the suite outputs (report.md/html, plots, MCAPs, junit.xml, summary.json)
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: runs
          path: runs/
          if-no-files-found: warn
      - name: Scenario test report
        if: always()
        uses: mikepenz/action-junit-report@v5
        with:
          report_paths: runs/sim/junit.xml
          check_name: stewart-run scenarios
          require_tests: true
          detailed_summary: true
          include_passed: true
