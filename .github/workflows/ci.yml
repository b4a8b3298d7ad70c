# CI on GitHub Actions: the same commands as .ci/run (ci/install-system-packages.sh, then
# ci/test.sh), split into ci/test.sh's five jobs, which run in parallel, each on its own runner
# with its own cache: lint (fmt, rust-version, clippy, the shard examples' validators), host
# (cargo test, the suite gate ci/suite.sh, Slurm, the stock Rerun viewer), firmware (thumbv8m
# builds, QEMU smoke, HIL suite, laws on QEMU), c (the C kit, its serial and timing tests) and
# viewers (the rerun and foxglove-live features). The host job uploads the suite's outputs as
# artifacts and its junit.xml as a test report; every job uploads its runs/.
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
    name: ${{ matrix.job }}
    runs-on: ubuntu-latest
    container: debian:bookworm
    timeout-minutes: 90
    strategy:
      fail-fast: false
      matrix:
        job: [lint, host, firmware, c, viewers]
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
      # One cache per job: each builds its own profiles and feature sets.
      - uses: actions/cache@v4
        with:
          path: |
            ~/.cargo/registry
            ~/.cargo/git
            target
            firmware/qemu-an505/target
            firmware/frdm-mcxn947/target
          key: cargo-${{ matrix.job }}-${{ hashFiles('Cargo.lock', 'firmware/*/Cargo.lock') }}
          restore-keys: cargo-${{ matrix.job }}-
      - name: Test (ci/test.sh ${{ matrix.job }})
        run: bash ci/test.sh ${{ matrix.job }}
      - name: Upload the job's outputs (runs/; the host job's has the suite's reports, MCAPs, junit.xml)
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: runs-${{ matrix.job }}
          path: runs/
          if-no-files-found: ignore
      - name: Scenario test report
        if: always() && matrix.job == 'host'
        uses: mikepenz/action-junit-report@v5
        with:
          report_paths: runs/sim/junit.xml
          check_name: stewart-run scenarios
          require_tests: true
          detailed_summary: true
          include_passed: true
