#!/usr/bin/env python3
"""Writes the Rerun blueprint of stewart-run recordings: `runs/<scenario>.rbl` beside each
`runs/<scenario>.mcap` given, for `rerun runs/<scenario>.mcap runs/<scenario>.rbl`.

Needs only the viewer's own Python package (`pip install rerun-sdk==0.36.3`), no build of
stewart-run. Rerun opens an MCAP as the application named after the file's stem
(`circle_xy.mcap` -> `circle_xy`) and applies a blueprint only to its own application, so
each recording gets a blueprint carrying its stem.

The layout: the platform in 3D (the URDF from `/robot_description`, placed by `/tf`) beside
a grid of the plots of `/pose`, `/legs` and `/motors` (sensor_msgs/JointState, see README
"Viewing a run"), on the `message_log_time` timeline (simulation time).

    python3 runner/assets/rerun_blueprint.py runs/*.mcap
"""

import sys
from pathlib import Path

# (entity path, title): the views Rerun makes of the JointState topics.
PLOTS = [
    ("/pose/position", "pose and reference (m, rad)"),
    ("/pose/effort", "tracking error, reference − pose (m, rad)"),
    ("/pose/velocity", "pose rate (m/s, rad/s)"),
    ("/legs/position", "leg length and reference (m)"),
    ("/legs/effort", "leg length error, reference − measured (m)"),
    ("/legs/velocity", "leg rate (m/s)"),
    ("/motors/position", "current (A)"),
    ("/motors/velocity", "voltage (V)"),
    ("/motors/effort", "force on the leg (N)"),
]

# The URDF's robot name (runner/src/record/robot.rs): Rerun puts its geometry under it.
ROBOT_ENTITY = "/stewart_platform"
TIMELINE = "message_log_time"


def blueprint():
    import rerun.blueprint as rrb

    scene = rrb.Spatial3DView(
        name="platform",
        origin="/",
        contents=[f"{ROBOT_ENTITY}/**", "/tf"],
        # From the front right, above the platform's height, looking at mid-leg (base frame, m).
        eye_controls=rrb.EyeControls3D(
            position=(0.75, -0.65, 0.55), look_target=(0.0, 0.0, 0.12), eye_up=(0.0, 0.0, 1.0)
        ),
    )
    plots = [rrb.TimeSeriesView(name=title, origin=path) for path, title in PLOTS]
    return rrb.Blueprint(
        rrb.Horizontal(scene, rrb.Grid(*plots, grid_columns=3), column_shares=[2, 3]),
        rrb.TimePanel(timeline=TIMELINE),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        auto_views=False,
    )


def main(argv):
    if len(argv) < 2 or argv[1] in ("-h", "--help"):
        print(__doc__.strip())
        return 0 if len(argv) >= 2 else 2
    try:
        import rerun  # noqa: F401
    except ImportError:
        print(
            "rerun_blueprint.py: the rerun package is missing; install the viewer: "
            "pip install rerun-sdk==0.36.3",
            file=sys.stderr,
        )
        return 2
    for name in argv[1:]:
        recording = Path(name)
        if recording.suffix != ".mcap":
            print(
                f"{recording}: not an MCAP recording; give runs/<scenario>.mcap",
                file=sys.stderr,
            )
            return 2
        out = recording.with_suffix(".rbl")
        partial = recording.with_suffix(".rbl.partial")
        blueprint().save(recording.stem, partial)
        partial.replace(out)  # atomically: a viewer never reads half a blueprint
        print(f"{out}: blueprint for application id {recording.stem}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
