#!/usr/bin/env python3
"""Checks what a stock Rerun viewer makes of a stewart-run recording (ci/rerun-native.sh), with
Rerun's own reader (the `rerun-sdk` package, run with the viewer's Python):

  data RRD        `rerun mcap convert` output: the URDF visuals (from /robot_description) are
                  there with the URDF's shapes; /tf places all 13 moving links at every display
                  instant of the whole run where the telemetry says (the platform at the pose,
                  each leg's lower part at its base joint and its upper part at R*p_i + P, one
                  recorded leg length up the leg axis); the plot series carry the telemetry's
                  values under the expected names.
  blueprint RBL APP_ID   the blueprint file is for application APP_ID.
  screenshot PNG  the 3D view of a natively opened recording (the top-left view of Rerun
                  0.36.3's default layout at --window-size 1400x900) shows the URDF's legs.

Exit 0 when every check passes, 1 with the failures listed, 2 on bad arguments.
"""

import math
import sys
import xml.etree.ElementTree as ET
from collections import defaultdict

DISPLAY_PERIOD_NS = 40_000_000  # runner/record/src/sample_messages.rs: DISPLAY_PERIOD_S
ROBOT = "/stewart_platform"
AXES = ["x", "y", "z", "roll", "pitch", "yaw"]
LEGS = [str(n) for n in range(1, 7)]
LINKS = ["platform"] + [f"leg{n}_lower" for n in LEGS] + [f"leg{n}_upper" for n in LEGS]

failures = []


def check(condition, message):
    if not condition:
        failures.append(message)
    return condition


def fields(prefix, parts):
    return [f"{prefix}_{p}" for p in parts]


# entity -> (series names, telemetry fields of each value)
PLOTS = {
    "/pose/position": (AXES + [f"{a}_ref" for a in AXES], fields("pose", AXES) + fields("reference", AXES)),
    "/pose/velocity": (AXES + [f"{a}_ref" for a in AXES], fields("pose_rate", AXES)),
    "/pose/effort": (AXES + [f"{a}_ref" for a in AXES], fields("error", AXES)),
    "/legs/position": (
        [f"leg{n}" for n in LEGS] + [f"leg{n}_ref" for n in LEGS],
        fields("leg_length", LEGS) + fields("reference_leg", LEGS),
    ),
    "/legs/velocity": ([f"leg{n}" for n in LEGS] + [f"leg{n}_ref" for n in LEGS], fields("leg_rate", LEGS)),
    "/legs/effort": ([f"leg{n}" for n in LEGS] + [f"leg{n}_ref" for n in LEGS], fields("leg_error", LEGS)),
    "/motors/position": ([f"leg{n}" for n in LEGS], fields("current", LEGS)),
    "/motors/velocity": ([f"leg{n}" for n in LEGS], fields("voltage", LEGS)),
    "/motors/effort": ([f"leg{n}" for n in LEGS], fields("force", LEGS)),
}


def read_entities(path):
    """entity -> {"static": {component: value}, "rows": [{column: value, "t_ns": int}]}."""
    import pyarrow as pa
    from rerun.experimental import RrdReader

    entities = defaultdict(lambda: {"static": {}, "rows": []})
    for chunk in RrdReader(path).stream().to_chunks():
        batch = chunk.to_record_batch()
        entity = entities[chunk.entity_path]
        names = [f.name for f in batch.schema if f.name != "rerun.controls.RowId"]
        if chunk.is_static:
            for name in names:
                entity["static"][name] = batch.column(name)[0].as_py()
            continue
        times = batch.column("message_log_time").cast(pa.int64()).to_pylist()
        columns = {n: batch.column(n).to_pylist() for n in names if not n.startswith("message_")}
        if "timestamp" in columns:
            columns["timestamp"] = batch.column("timestamp").cast(pa.int64()).to_pylist()
        for i, t_ns in enumerate(times):
            row = {n: values[i] for n, values in columns.items()}
            row["t_ns"] = t_ns
            entity["rows"].append(row)
    return entities


def matrix_of_quaternion(q):
    x, y, z, w = q
    return [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]


def matrix_of_euler(roll, pitch, yaw):
    """R = Rz(yaw) Ry(pitch) Rx(roll) (the platform's and URDF's rpy convention)."""
    sr, cr = math.sin(roll), math.cos(roll)
    sp, cp = math.sin(pitch), math.cos(pitch)
    sy, cy = math.sin(yaw), math.cos(yaw)
    return [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]


def apply(m, v):
    return [sum(m[r][c] * v[c] for c in range(3)) for r in range(3)]


def transpose(m):
    return [[m[c][r] for c in range(3)] for r in range(3)]


def close(a, b, tolerance):
    return all(abs(x - y) <= tolerance for x, y in zip(a, b))


# Rerun stores transforms and shapes as f32: about 7 significant digits.
F32 = 2e-6


def numbers(text):
    return [float(v) for v in text.split()]


def check_data(path):
    entities = read_entities(path)
    # The URDF as Rerun's text view of /robot_description shows it.
    texts = [r["TextDocument:text"][0] for r in entities["/robot_description"]["rows"]]
    if not check(len(texts) == 1, f"/robot_description: {len(texts)} messages, expected 1"):
        return
    robot = ET.fromstring(texts[0])
    links = {link.get("name"): link for link in robot.iter("link")}
    joints = {j.find("child").get("link"): j for j in robot.iter("joint")}
    check(sorted(joints) == sorted(LINKS), f"URDF joints move {sorted(joints)}")
    check(
        entities[ROBOT]["static"].get("CoordinateFrame:frame") == ["base"],
        f"{ROBOT}: root frame {entities[ROBOT]['static'].get('CoordinateFrame:frame')}",
    )

    # The visuals: one cylinder per link in the link's frame, with the URDF's size and offset.
    for name, link in links.items():
        entity = f"{ROBOT}/visual_geometries/{name}/visual_0"
        static = entities[entity]["static"] if entity in entities else {}
        cylinder = link.find("visual/geometry/cylinder")
        offset = numbers(link.find("visual/origin").get("xyz"))
        check(static.get("CoordinateFrame:frame") == [name], f"{entity}: frame {static.get('CoordinateFrame:frame')}")
        check(
            static.get("Cylinders3D:lengths") is not None
            and close(static["Cylinders3D:lengths"], [float(cylinder.get("length"))], F32)
            and close(static["Cylinders3D:radii"], [float(cylinder.get("radius"))], F32),
            f"{entity}: cylinder {static.get('Cylinders3D:lengths')} x {static.get('Cylinders3D:radii')}",
        )
        check(
            static.get("InstancePoses3D:translations") is not None
            and close(static["InstancePoses3D:translations"][0], offset, F32),
            f"{entity}: offset {static.get('InstancePoses3D:translations')} vs {offset}",
        )

    # The joints as the URDF's home pose gives them (fixed in the platform and base frames).
    def origin(link):
        o = joints[link].find("origin")
        return numbers(o.get("xyz")), numbers(o.get("rpy"))

    home_p, home_rpy = origin("platform")
    home_r = matrix_of_euler(*home_rpy)
    base_joint = {n: origin(f"leg{n}_lower")[0] for n in LEGS}
    # p_i in the platform frame from the upper part's home position R_home p_i + P_home.
    platform_joint = {
        n: apply(transpose(home_r), [u - p for u, p in zip(origin(f"leg{n}_upper")[0], home_p)]) for n in LEGS
    }

    telemetry = {r["t_ns"]: r["stewart.Telemetry:message"][0] for r in entities["/telemetry"]["rows"]}
    check(len(telemetry) > 0, "no /telemetry rows")
    end_ns = max(telemetry)
    expected_times = list(range(0, end_ns + 1, DISPLAY_PERIOD_NS))

    # /tf: every link at every display instant.
    by_time = defaultdict(dict)
    for row in entities["/tf"]["rows"]:
        child = row["Transform3D:child_frame"][0]
        check(row["Transform3D:parent_frame"] == ["base"], f"/tf {child}: parent {row['Transform3D:parent_frame']}")
        check(row["timestamp"] == row["t_ns"], f"/tf {child} at {row['t_ns']} ns: timestamp {row['timestamp']}")
        by_time[row["t_ns"]][child] = (row["Transform3D:translation"][0], row["Transform3D:quaternion"][0])
    check(sorted(by_time) == expected_times, f"/tf at {len(by_time)} instants, expected {len(expected_times)}")
    for t_ns, frames in sorted(by_time.items()):
        if not check(sorted(frames) == sorted(LINKS), f"/tf at {t_ns} ns moves {sorted(frames)}"):
            continue
        sample = telemetry[t_ns]
        pose = [sample[f"pose_{a}"] for a in AXES]
        r = matrix_of_euler(*pose[3:])
        translation, q = frames["platform"]
        check(close(translation, pose[:3], F32), f"platform at {t_ns} ns: {translation} vs pose {pose[:3]}")
        check(
            all(close(a, b, F32) for a, b in zip(matrix_of_quaternion(q), r)),
            f"platform at {t_ns} ns: rotation {q} vs pose {pose[3:]}",
        )
        for n in LEGS:
            lower, q_lower = frames[f"leg{n}_lower"]
            upper, q_upper = frames[f"leg{n}_upper"]
            top = [a + b for a, b in zip(apply(r, platform_joint[n]), pose[:3])]
            check(close(lower, base_joint[n], F32), f"leg{n}_lower at {t_ns} ns: {lower} vs b_{n} {base_joint[n]}")
            check(close(upper, top, F32), f"leg{n}_upper at {t_ns} ns: {upper} vs R p_{n} + P {top}")
            length = sample[f"leg_length_{n}"]
            for part, q_part in (("lower", q_lower), ("upper", q_upper)):
                axis = [row[2] for row in matrix_of_quaternion(q_part)]
                reached = [b + length * a for b, a in zip(lower, axis)]
                check(
                    close(reached, upper, 1e-5),
                    f"leg{n}_{part} at {t_ns} ns: one leg length ({length}) up its z axis is {reached}, not {upper}",
                )

    # The plots.
    for entity, (names, telemetry_fields) in PLOTS.items():
        rows = entities[entity]["rows"] if entity in entities else []
        check([r["t_ns"] for r in rows] == expected_times, f"{entity}: {len(rows)} rows, expected {len(expected_times)}")
        for row in rows:
            check(row["SeriesLines:names"] == names, f"{entity}: series {row['SeriesLines:names']}")
            expected = [telemetry[row["t_ns"]][f] for f in telemetry_fields]
            check(row["Scalars:scalars"] == expected, f"{entity} at {row['t_ns']} ns: {row['Scalars:scalars']} vs {expected}")
    print(
        f"{path}: URDF of {len(links)} links, /tf of {len(LINKS)} links at {len(by_time)} instants "
        f"(0..{end_ns / 1e9:.3f} s), {len(PLOTS)} plots checked against {len(telemetry)} telemetry samples"
    )


def check_blueprint(path, application_id):
    from rerun.experimental import RrdReader

    found = [b.application_id for b in RrdReader(path).blueprints()]
    check(found == [application_id], f"{path}: blueprint for {found}, expected [{application_id!r}]")
    print(f"{path}: blueprint for application id {found}")


# The top-left view of the default layout (the 3D view), as fractions of the window.
VIEW_3D = (0.145, 0.06, 0.30, 0.26)


def is_leg_orange(p):
    """The lower legs' URDF colour (0.9, 0.6, 0.1) as the viewer shades it."""
    r, g, b = p[:3]
    return r > 180 and g > 120 and b < 110 and r - b > 110


def check_screenshot(path):
    from PIL import Image

    image = Image.open(path).convert("RGB")
    w, h = image.size
    box = tuple(int(f * s) for f, s in zip(VIEW_3D, (w, h, w, h)))
    view = image.crop(box)
    pixels = view.load()
    orange = sum(is_leg_orange(pixels[x, y]) for x in range(view.size[0]) for y in range(view.size[1]))
    share = orange / (view.size[0] * view.size[1])
    check(share > 0.01, f"{path}: {100 * share:.2f} % of the 3D view {box} has the legs' colour, expected > 1 %")
    print(f"{path}: {w}x{h}, the 3D view {box} is {100 * share:.1f} % leg-coloured")


def main(argv):
    try:
        if argv[1] == "data" and len(argv) == 3:
            check_data(argv[2])
        elif argv[1] == "blueprint" and len(argv) == 4:
            check_blueprint(argv[2], argv[3])
        elif argv[1] == "screenshot" and len(argv) == 3:
            check_screenshot(argv[2])
        else:
            raise IndexError
    except IndexError:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    for failure in failures[:20]:
        print(f"FAIL {failure}", file=sys.stderr)
    if len(failures) > 20:
        print(f"... and {len(failures) - 20} more", file=sys.stderr)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
