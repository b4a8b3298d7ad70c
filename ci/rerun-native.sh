#!/usr/bin/env bash
# Recordings in a stock Rerun viewer, no `rerun` cargo feature (README "Viewing a run"): the
# viewer `rerun` 0.36.3 installed with pip into target/rerun-viewer (PyPI: rerun-sdk==0.36.3, as
# ci/viz-tests.sh does), two suite scenarios recorded by the release stewart-run, then
#   1. the recordings are byte-identical across two runs;
#   2. `rerun mcap convert` of combined_6dof, read back with Rerun's own reader: the URDF visuals,
#      /tf placing all 13 links over the whole run, the plot series, against the telemetry;
#   3. runner/assets/rerun_blueprint.py writes each recording's blueprint for its application id;
#   4. `rerun runs/…/pid_step_heave.mcap`, opened as a user opens it, on Xvfb with Mesa's software
#      renderer, screenshots a 3D view that shows the platform (the README's picture,
#      runner/assets/rerun-pid_step_heave.png, is this screenshot).
# The checks are ci/rerun-native-check.py. Prints each part's wall time.
#
#   ci/rerun-native.sh            # outputs in runs/rerun-native
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
RERUN_VERSION=0.36.3
VIEWER="$ROOT/target/rerun-viewer"
OUT="$ROOT/runs/rerun-native"
SCENARIOS=(scenarios/pid_step_heave.yaml scenarios/combined_6dof.yaml)

timed() {
  local start=$SECONDS
  "$@"
  echo "rerun-native: $(( SECONDS - start )) s: $*"
}

for tool in python3 Xvfb; do
  command -v "$tool" >/dev/null \
    || { echo "rerun-native: $tool not found (run ci/install-system-packages.sh)" >&2; exit 2; }
done
if ! "$VIEWER/bin/rerun" --version 2>/dev/null | grep " $RERUN_VERSION " >/dev/null; then
  timed python3 -m venv "$VIEWER"
  timed "$VIEWER/bin/pip" install --quiet "rerun-sdk==$RERUN_VERSION"
fi
PYTHON="$VIEWER/bin/python"
# The viewer binary itself (bin/rerun is a Python launcher that leaves it running when killed).
RERUN="$("$PYTHON" -c 'import pathlib, rerun_cli; print(pathlib.Path(rerun_cli.__file__).with_name("rerun"))')"

# The selection of ci/test.sh's `cargo test --workspace --release`: the same features, so its build is
# reused (with `-p stewart-runner`, dev-dependencies' features differ and the runner, clap and rayon
# compile again).
timed cargo build --release --locked --workspace --bins --tests
rm -rf "$OUT" "$OUT-again"
RUN="${CARGO_TARGET_DIR:-target}/release/stewart-run"
timed "$RUN" --quiet --out "$OUT" "${SCENARIOS[@]}"
timed "$RUN" --quiet --out "$OUT-again" "${SCENARIOS[@]}"
for mcap in "$OUT"/*.mcap; do
  cmp "$mcap" "$OUT-again/$(basename "$mcap")" \
    || { echo "rerun-native: $mcap differs between two runs" >&2; exit 1; }
done
echo "rerun-native: the recordings are byte-identical across runs"

timed "$RERUN" mcap convert "$OUT/combined_6dof.mcap" -o "$OUT/combined_6dof.rrd"
timed "$PYTHON" ci/rerun-native-check.py data "$OUT/combined_6dof.rrd"

timed "$PYTHON" runner/assets/rerun_blueprint.py "$OUT"/*.mcap
for mcap in "$OUT"/*.mcap; do
  stem="$(basename "$mcap" .mcap)"
  "$PYTHON" ci/rerun-native-check.py blueprint "$OUT/$stem.rbl" "$stem"
done

# A display of our own: Xvfb picks a free number and writes it to fd 3.
Xvfb -displayfd 3 -screen 0 1600x1000x24 -nolisten tcp 3>"$OUT/xvfb.display" 2>"$OUT/xvfb.log" &
XVFB_PID=$!
trap 'kill "$XVFB_PID" 2>/dev/null || true' EXIT
for _ in $(seq 50); do [ -s "$OUT/xvfb.display" ] && break; sleep 0.1; done
[ -s "$OUT/xvfb.display" ] || { echo "rerun-native: Xvfb did not start: $(cat "$OUT/xvfb.log")" >&2; exit 1; }
# The viewer saves the screenshot and quits; 0.36.3 then panics on its way out ("Failed to take
# store hub"), so its exit code is not the verdict: the fresh PNG and its check are.
SHOT="$OUT/pid_step_heave.png"
start=$SECONDS
DISPLAY=":$(cat "$OUT/xvfb.display")" timeout 300 "$RERUN" --port auto \
  --window-size 1400x900 --screenshot-to "$SHOT" "$OUT/pid_step_heave.mcap" \
  >"$OUT/viewer.log" 2>&1 || true
echo "rerun-native: $(( SECONDS - start )) s: the viewer's screenshot"
[ -s "$SHOT" ] || { echo "rerun-native: no screenshot; viewer log: $OUT/viewer.log" >&2; exit 1; }
"$PYTHON" ci/rerun-native-check.py screenshot "$SHOT"
# The README's picture is this screenshot in 256 colours (a fifth of the bytes):
#   cp runs/rerun-native/pid_step_heave-256.png runner/assets/rerun-pid_step_heave.png
"$PYTHON" -c 'import sys; from PIL import Image; Image.open(sys.argv[1]).convert("RGB").quantize(256).save(sys.argv[2], optimize=True)' \
  "$SHOT" "$OUT/pid_step_heave-256.png"
