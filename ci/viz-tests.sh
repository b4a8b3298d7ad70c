#!/usr/bin/env bash
# The viewer features (README "Viewing a run"): builds stewart-run with `--features
# rerun,foxglove-live` in the profile `viewer-tests` (the dev profile without debug info, root
# Cargo.toml; target/viewer-tests), lints it with clippy in that same build, and runs
# stewart-viz's unit tests of those features, tests/replay.rs and tests/foxglove_live.rs,
# including their QEMU cases (the firmware must be built: ci/build-firmware.sh). The Rerun tests
# talk to the real viewer: `rerun` 0.36.3 from PATH, or else one installed here with pip into
# target/rerun-viewer (PyPI: rerun-sdk==0.36.3). Prints each part's wall time.
#
#   ci/viz-tests.sh
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
RERUN_VERSION=0.36.3   # = the rerun crate in runner/Cargo.toml
FEATURES=rerun,foxglove-live

timed() {
  local start=$SECONDS
  "$@"
  echo "viz-tests: $(( SECONDS - start )) s: $*"
}

if ! rerun --version 2>/dev/null | grep " $RERUN_VERSION " >/dev/null; then
  VIEWER="$ROOT/target/rerun-viewer"
  if ! "$VIEWER/bin/rerun" --version 2>/dev/null | grep " $RERUN_VERSION " >/dev/null; then
    command -v python3 >/dev/null \
      || { echo "viz-tests: python3 not found (run ci/install-system-packages.sh)" >&2; exit 2; }
    timed python3 -m venv "$VIEWER"
    timed "$VIEWER/bin/pip" install --quiet "rerun-sdk==$RERUN_VERSION"
  fi
  export PATH="$VIEWER/bin:$PATH"
fi
# One build lints and tests: clippy-driver wraps rustc for the workspace's crates, as `cargo clippy
# -- -D warnings` does, but compiles them too, so the features' ~450 dependencies compile once
# (not once checked for clippy and once built for the tests). Unoptimised: the tests' runs are
# short, and the dependencies build in a fraction of the release time.
CLIPPY_DRIVER="$(dirname "$(command -v cargo)")/clippy-driver"
[ -x "$CLIPPY_DRIVER" ] \
  || { echo "viz-tests: no clippy-driver beside $(command -v cargo) (rustup component add clippy)" >&2; exit 2; }
export RUSTC_WORKSPACE_WRAPPER="$CLIPPY_DRIVER" CLIPPY_ARGS="-D__CLIPPY_HACKERY__warnings__CLIPPY_HACKERY__"
timed cargo test --profile viewer-tests -p stewart-runner -p stewart-viz --all-targets --features "$FEATURES" --no-run
# With stewart-viz's own tests of its feature-gated modules (the Rerun scene, the run file, the
# blueprint). The same package selection as the build: `-p stewart-viz` alone resolves other
# features and compiles ~25 crates again.
timed cargo test --profile viewer-tests -p stewart-runner -p stewart-viz --features "$FEATURES" --lib \
  --test replay --test foxglove_live -- --include-ignored
