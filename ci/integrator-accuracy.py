#!/usr/bin/env python3
"""Accuracy of the default plant step against the continuous-time reference (rk4 at h = 10 us).

Runs each scenario of SCENARIOS with its integrator/plant step replaced by every entry of
VARIANTS (the `model:` block is rewritten, everything else is kept), then prints a Markdown table
of the metrics the suite judges (overshoot, rise, settling, RMS error, final z, energy in) and
their deviation from the reference. Used for the table in model/README.md.

    python3 ci/integrator-accuracy.py [--binary target/release/stewart-run] [--jobs 2]
        [--variant exponential:0.001 ...]
"""
import argparse
import json
import pathlib
import subprocess
import sys
import tempfile

import yaml

SCENARIOS = [
    "scenarios/pid_step_heave.yaml",
    "scenarios/pid_step_pitch.yaml",
    "scenarios/pid_step_roll.yaml",
    "scenarios/pid_step_yaw.yaml",
    "scenarios/sine_heave.yaml",
    "scenarios/circle_xy.yaml",
    "scenarios/combined_6dof.yaml",
    "scenarios/saturation_heave.yaml",
    "scenarios/fig4_constant_voltage.yaml",
    "scenarios/fig5_zero_voltage_continuous.yaml",
]
REFERENCE = ("rk4", 1e-5)


def variant_text(path, integrator, step_s, name):
    doc = yaml.safe_load(pathlib.Path(path).read_text())
    doc["name"] = name
    model = dict(doc.get("model") or {})
    model["integrator"] = integrator
    model["plant_step_s"] = step_s
    doc["model"] = model
    return yaml.safe_dump(doc, sort_keys=False)


def rise_time_s(report):
    for bound in report["bounds"]:
        if bound["name"].startswith("rise_time"):
            return bound["actual"]
    return None


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--binary", default="target/release/stewart-run")
    parser.add_argument("--jobs", default="2")
    parser.add_argument(
        "--variant",
        action="append",
        default=[],
        help="integrator:plant_step_s to compare (default exponential:0.00025 and exponential:0.001)",
    )
    args = parser.parse_args()
    variants = [(v.split(":")[0], float(v.split(":")[1])) for v in args.variant] or [
        ("exponential", 0.25e-3),
        ("exponential", 1e-3),
    ]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        files = []
        for path in SCENARIOS:
            base = pathlib.Path(path).stem
            for integrator, step in [REFERENCE] + variants:
                name = f"{base}__{integrator}_{step * 1e6:.0f}us"
                f = tmp / f"{name}.yaml"
                f.write_text(variant_text(path, integrator, step, name))
                files.append(str(f))
        out = tmp / "out"
        subprocess.run(
            [args.binary, "--no-record", "--quiet", "--jobs", args.jobs, "--out", str(out)]
            + files,
            check=False,
            stdout=subprocess.DEVNULL,
        )
        summary = json.loads((out / "summary.json").read_text())
    reports = {r["name"]: r for r in summary["scenarios"]}
    print(
        "| scenario | integrator, h | overshoot z % | rise s | settling s (axis) | RMS error (axis) | "
        "final z mm | peak current A | energy in J | verdict |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for path in SCENARIOS:
        base = pathlib.Path(path).stem
        for integrator, step in [REFERENCE] + variants:
            r = reports[f"{base}__{integrator}_{step * 1e6:.0f}us"]
            m = r.get("metrics") or {}
            over = m.get("overshoot_percent", {})
            settle = m.get("settling_time_s", {})
            rms = m.get("rms_error_pose") or [float("nan")] * 6
            axis = max(range(6), key=lambda i: abs(rms[i]))
            names = ["x", "y", "z", "roll", "pitch", "yaw"]
            final_z = (m.get("final_pose") or [0, 0, float("nan")])[2]
            rise = rise_time_s(r)
            row = [
                base,
                f"{integrator} {step * 1e3:g} ms",
                ", ".join(f"{k} {v:.4f}" for k, v in over.items()) or "—",
                f"{rise:.4f}" if rise is not None else "—",
                ", ".join(f"{v:.4f} ({k})" for k, v in settle.items()) or "—",
                f"{rms[axis]:.4e} ({names[axis]})",
                f"{final_z * 1e3:.4f}",
                f"{m.get('peak_current_a', float('nan')):.4f}",
                f"{m.get('energy_in_j', float('nan')):.5f}",
                r["verdict"],
            ]
            print("| " + " | ".join(row) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
