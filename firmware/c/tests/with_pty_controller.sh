#!/usr/bin/env bash
# with_pty_controller.sh <controller binary> <command> [args...]
#
# Starts a socat pty pair (`pty,raw,echo=0`), runs the C controller on one end, then runs
# <command> with every argument `@PLANT@` replaced by the other end's path (the plant side), and
# finally hangs up and checks that the controller exits cleanly (status 0). The exit status is the
# command's, or 1 when the controller did not exit cleanly.
set -euo pipefail
controller="$1"
shift
workdir="$(mktemp -d /tmp/stewart-pty.XXXXXX)"
socat_pid=""
controller_pid=""
cleanup() {
    [ -n "$controller_pid" ] && kill "$controller_pid" 2>/dev/null || true
    [ -n "$socat_pid" ] && kill "$socat_pid" 2>/dev/null || true
    rm -rf "$workdir"
}
trap cleanup EXIT

socat "pty,raw,echo=0,link=$workdir/plant" "pty,raw,echo=0,link=$workdir/controller" 2>/dev/null &
socat_pid=$!
for _ in $(seq 200); do
    [ -e "$workdir/plant" ] && [ -e "$workdir/controller" ] && break
    sleep 0.05
done
"$controller" --device "$workdir/controller" --baud 115200 --verbose 2>"$workdir/controller.log" &
controller_pid=$!
for _ in $(seq 500); do
    grep -q "waiting for a handshake" "$workdir/controller.log" 2>/dev/null && break
    sleep 0.02
done

args=()
for arg in "$@"; do
    args+=("${arg//@PLANT@/$workdir/plant}")
done
status=0
"${args[@]}" || status=$?

kill "$socat_pid"
wait "$socat_pid" 2>/dev/null || true
socat_pid=""
controller_status=0
for _ in $(seq 250); do
    kill -0 "$controller_pid" 2>/dev/null || break
    sleep 0.02
done
if kill -0 "$controller_pid" 2>/dev/null; then
    echo "with_pty_controller.sh: the controller did not exit within 5 s of the hangup" >&2
    controller_status=1
else
    wait "$controller_pid" || controller_status=$?
    controller_pid=""
    if [ "$controller_status" != 0 ]; then
        echo "with_pty_controller.sh: the controller exited with $controller_status" >&2
    fi
fi
if [ "$status" != 0 ] || [ "$controller_status" != 0 ]; then
    echo "controller log (last lines):" >&2
    tail -n 20 "$workdir/controller.log" >&2 || true
    [ "$status" != 0 ] && exit "$status"
    exit 1
fi
echo "with_pty_controller.sh: controller exited cleanly on hangup"
