# GitHub Actions: run the suite (sweeps included) as 4 matrix jobs, then merge.
# Copy to .github/workflows/. Each job sets STEWART_SHARD=K/N and runs `--shard auto`.
name: sharded-scenarios
on: [push, pull_request]
jobs:
  shard:
    runs-on: ubuntu-latest
    strategy:
      fail-fast: false
      matrix:
        shard: [1, 2, 3, 4]
    env:
      STEWART_SHARD: ${{ matrix.shard }}/4
    steps:
      - uses: actions/checkout@v4
      - uses: dtolnay/rust-toolchain@stable
      - run: cargo build --release -p stewart-runner
      # Exit 1 (a failed bound) must not stop the upload; merge decides the verdict.
      - run: ./target/release/stewart-run --shard auto --no-record --out runs/shard-${{ matrix.shard }} 'scenarios/*.yaml' 'scenarios/sweeps/*.yaml' || [ $? -eq 1 ]
      - uses: actions/upload-artifact@v4
        with:
          name: shard-${{ matrix.shard }}
          path: runs/shard-${{ matrix.shard }}
  merge:
    needs: shard
    if: always()
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - uses: dtolnay/rust-toolchain@stable
      - uses: actions/download-artifact@v4
        with:
          path: shards
      - run: cargo build --release -p stewart-runner
      - run: ./target/release/stewart-run merge shards/shard-* --out runs/merged
      - uses: actions/upload-artifact@v4
        if: always()
        with:
          name: merged
          path: runs/merged
