#!/usr/bin/env bash
# Keeps the declared minimum Rust versions true: computes the highest `rust-version` among the
# locked dependencies (cargo metadata on Cargo.lock, Linux x86_64) and fails unless
#   - `rust-version` in the root Cargo.toml ([workspace.package]) equals it for the default build
#     (every workspace crate, its dev-dependencies and the foxglove-live feature), and
#   - the README's "The `rerun` feature needs Rust X" equals it with the `rerun` feature on
#     (skipped with --no-rerun: resolving that feature downloads its ~400 crates once).
#
#   bash ci/check-rust-version.sh [--no-rerun]
set -euo pipefail
cd "$(dirname "$0")/.."

RERUN=1
case "${1:-}" in
  --no-rerun) RERUN=0 ;;
  "") ;;
  *) echo "check-rust-version: unknown argument '$1' (see the header)" >&2; exit 2 ;;
esac

# Highest rust_version of the non-workspace packages `cargo metadata` resolves with features "$@".
highest() {
  cargo metadata --format-version 1 --locked --filter-platform x86_64-unknown-linux-gnu "$@" \
    | python3 -c '
import json, sys
meta = json.load(sys.stdin)
members = set(meta["workspace_members"])
found = [(tuple(int(x) for x in p["rust_version"].split(".")), p["name"], p["version"])
         for p in meta["packages"] if p["id"] not in members and p.get("rust_version")]
version, name, at = max(found)
print(".".join(map(str, version[:2])), f"{name} {at}")'
}

fail=0
read -r needed by < <(highest --features stewart-runner/foxglove-live)
declared="$(sed -n '/^\[workspace.package\]/,/^\[/s/^rust-version = "\(.*\)"/\1/p' Cargo.toml)"
if [ "$declared" = "$needed" ]; then
  echo "check-rust-version: rust-version = \"$declared\" (highest locked dependency: $by)"
else
  echo "check-rust-version: Cargo.toml says rust-version = \"$declared\", but the locked dependencies need $needed ($by): set it to \"$needed\"" >&2
  fail=1
fi

if [ "$RERUN" = 1 ]; then
  read -r needed by < <(highest --features stewart-runner/rerun,stewart-runner/foxglove-live)
  stated="$(sed -n 's/.*The `rerun` feature needs Rust \([0-9.]*[0-9]\).*/\1/p' README.md | head -n 1)"
  if [ "$stated" = "$needed" ]; then
    echo "check-rust-version: the rerun feature needs Rust $stated, as the README says ($by)"
  else
    echo "check-rust-version: README.md says the rerun feature needs Rust '${stated:-(no such sentence)}', but its locked dependencies need $needed ($by): write \"The \`rerun\` feature needs Rust $needed\"" >&2
    fail=1
  fi
fi
exit "$fail"
