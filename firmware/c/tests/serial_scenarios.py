#!/usr/bin/env python3
"""Runs scenarios against the C controller through the runner's serial target and compares them
with the in-process `sim` target.

A socat pty pair stands in for the USB-serial cable: the C controller opens one end, `stewart-run
--target serial:<other end>` the other. The same scenarios then run with `--target sim` (the Rust
controller in-process). In lockstep both see bit-identical quantised inputs (PROTOCOL.md §4) and
the C law reproduces the Rust one, so every verdict, bound value and metric must agree within
`--tolerance` (default 0: exactly). Timing figures (round trip, compute time) are not compared.

Run: python3 tests/serial_scenarios.py --stewart-run <path> \
         --controller build/host/stewart_c_controller --out build/serial-runs scenarios/pid_*.yaml
Exit code 0 when every scenario agrees, 1 otherwise, 2 when a tool cannot be run.
"""
import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time

TIMING_KEYS = ("round_trip", "compute", "jitter", "latency", "wall")


def numbers(prefix, value):
    """Flattens JSON into (path, number-or-None) pairs, skipping timing figures."""
    if any(key in prefix for key in TIMING_KEYS):
        return
    if isinstance(value, dict):
        for key in sorted(value):
            yield from numbers(f"{prefix}.{key}", value[key])
    elif isinstance(value, list):
        for index, item in enumerate(value):
            yield from numbers(f"{prefix}[{index}]", item)
    elif isinstance(value, bool) or value is None or isinstance(value, str):
        yield prefix, value
    elif isinstance(value, (int, float)):
        yield prefix, float(value)


def without_timing(report):
    """The report without its target name and without bounds on timing signals."""
    kept = {k: v for k, v in report.items() if k not in ("target", "error", "bounds", "timing")}
    kept["bounds"] = {b.get("name", str(i)): b for i, b in enumerate(report.get("bounds") or [])
                      if not any(key in b.get("name", "") for key in TIMING_KEYS)}
    return kept


def compare(serial, sim, tolerance):
    """Differences between two scenario reports (all fields but target and timing)."""
    differences = []
    a = dict(numbers("", without_timing(serial)))
    b = dict(numbers("", without_timing(sim)))
    for path in sorted(set(a) | set(b)):
        x, y = a.get(path, "<missing>"), b.get(path, "<missing>")
        if isinstance(x, float) and isinstance(y, float):
            if not (x == y or (math.isnan(x) and math.isnan(y)) or abs(x - y) <= tolerance):
                differences.append(f"{path}: serial {x!r}, sim {y!r} (|Δ| = {abs(x - y):.3g})")
        elif x != y:
            differences.append(f"{path}: serial {x!r}, sim {y!r}")
    return differences


def run(command):
    print("  $", " ".join(command), flush=True)
    return subprocess.run(command).returncode


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stewart-run", required=True, help="path of the stewart-run binary")
    parser.add_argument("--controller", required=True, help="path of stewart_c_controller")
    parser.add_argument("--out", required=True, help="output directory (serial/ and sim/)")
    parser.add_argument("--baud", default="115200")
    parser.add_argument("--tolerance", type=float, default=0.0,
                        help="largest accepted |serial − sim| of any number (default 0)")
    parser.add_argument("scenarios", nargs="+")
    args = parser.parse_args()
    for tool in ("socat", args.stewart_run, args.controller):
        if shutil.which(tool) is None:
            print(f"serial_scenarios.py: cannot run `{tool}`", file=sys.stderr)
            return 2

    workdir = tempfile.mkdtemp(prefix="stewart-serial-")
    plant_end = os.path.join(workdir, "plant")
    controller_end = os.path.join(workdir, "controller")
    socat = subprocess.Popen(["socat", f"pty,raw,echo=0,link={plant_end}",
                              f"pty,raw,echo=0,link={controller_end}"], stderr=subprocess.DEVNULL)
    controller = None
    try:
        for _ in range(200):
            if os.path.exists(plant_end) and os.path.exists(controller_end):
                break
            time.sleep(0.05)
        log_path = os.path.join(workdir, "controller.log")
        with open(log_path, "w") as log:
            controller = subprocess.Popen([args.controller, "--device", controller_end,
                                           "--baud", args.baud, "--verbose"], stderr=log)
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            with open(log_path) as f:
                if "waiting for a handshake" in f.read():
                    break
            time.sleep(0.02)
        serial_out = os.path.join(args.out, "serial")
        sim_out = os.path.join(args.out, "sim")
        serial_code = run([args.stewart_run, "--quiet", "--target", f"serial:{plant_end}",
                           "--baud", args.baud, "--out", serial_out, *args.scenarios])
        sim_code = run([args.stewart_run, "--quiet", "--target", "sim", "--out", sim_out,
                        *args.scenarios])
    finally:
        socat.terminate()
        if controller is not None:
            try:
                controller.wait(timeout=5)
            except subprocess.TimeoutExpired:
                controller.kill()
        shutil.rmtree(workdir, ignore_errors=True)

    try:
        with open(os.path.join(serial_out, "summary.json")) as f:
            serial = {s["name"]: s for s in json.load(f)["scenarios"]}
        with open(os.path.join(sim_out, "summary.json")) as f:
            sim = {s["name"]: s for s in json.load(f)["scenarios"]}
    except (OSError, ValueError, KeyError) as error:
        print(f"serial_scenarios.py: no summary.json to compare ({error})", file=sys.stderr)
        return 2
    failed = serial_code != sim_code
    if failed:
        print(f"exit codes differ: serial {serial_code}, sim {sim_code}", file=sys.stderr)
    for name in sorted(set(serial) | set(sim)):
        if name not in serial or name not in sim:
            print(f"{name}: only in {'sim' if name in sim else 'serial'}", file=sys.stderr)
            failed = True
            continue
        differences = compare(serial[name], sim[name], args.tolerance)
        verdict = serial[name].get("verdict")
        if differences:
            failed = True
            print(f"{name}: {len(differences)} differences (serial verdict {verdict})",
                  file=sys.stderr)
            for line in differences[:10]:
                print("   ", line, file=sys.stderr)
        else:
            print(f"{name}: serial (C controller) = sim, verdict {verdict}, "
                  f"{serial[name].get('samples')} samples")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
