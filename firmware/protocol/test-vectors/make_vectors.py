#!/usr/bin/env python3
"""Writes frames.json: named protocol messages and their exact frame bytes.

An independent implementation of PROTOCOL.md in plain Python (no shared code with the Rust
crate): the Rust test `tests/vectors.rs` checks that stewart-protocol encodes every message to
exactly these bytes and decodes these bytes back to the message. A C implementation is checked
against the same file. Run: python3 make_vectors.py > frames.json
"""
import json
import math
import struct

PROTOCOL_VERSION = 1
HANDSHAKE, HANDSHAKE_ACK, PLANT_SAMPLE, PLANT_POSE, COMMAND, ERROR, RESET = (
    0x01, 0x02, 0x10, 0x11, 0x20, 0x7E, 0x7F)


def crc16_ccitt_false(data: bytes) -> int:
    crc = 0xFFFF
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else (crc << 1)
            crc &= 0xFFFF
    return crc


def cobs_encode(data: bytes) -> bytes:
    out = bytearray()
    block = bytearray()
    for index, byte in enumerate(data):
        if byte == 0:
            out += bytes([len(block) + 1]) + block
            block = bytearray()
        else:
            block.append(byte)
            if len(block) == 254 and index + 1 < len(data):
                out += bytes([255]) + block
                block = bytearray()
    out += bytes([len(block) + 1]) + block
    return bytes(out)


def frame(payload: bytes) -> bytes:
    payload += struct.pack("<H", crc16_ccitt_false(payload))
    return cobs_encode(payload) + b"\x00"


def i24(value: int) -> bytes:
    assert -(1 << 23) <= value < (1 << 23)
    return struct.pack("<i", value)[:3]


def f32(value: float) -> bytes:
    return struct.pack("<f", value)


def six(v) -> bytes:
    v = v if isinstance(v, list) else [v] * 6
    assert len(v) == 6
    return b"".join(f32(x) for x in v)


def pid_options(c: dict) -> bytes:
    """Bytes 12-30 of the pid layout: everything but the three gains."""
    body = b"".join(f32(c[k]) for k in ("period_s", "output_limit_v", "derivative_filter_tau_s"))
    body += bytes([{"eq21": 0, "algorithm1": 1}[c["form"]],
                   {"error": 0, "measurement": 1}[c["derivative"]]])
    aw = c["anti_windup"]
    if isinstance(aw, dict):
        body += bytes([2]) + f32(aw["back_calculation"]["gain"])
    else:
        body += bytes([{"off": 0, "clamp": 1}[aw]]) + f32(0.0)
    return body


def pid_config(c: dict) -> bytes:
    return f32(c["kp"]) + f32(c["ki"]) + f32(c["kd"]) + pid_options(c)


def geometry(g: dict) -> bytes:
    joints = g["base_joints_m"] + g["platform_joints_m"]
    assert len(joints) == 12 and all(len(j) == 3 for j in joints)
    return b"".join(f32(x) for joint in joints for x in joint)


def leg_pid_ff_config(c: dict) -> bytes:
    return (pid_config(c) + f32(c["back_emf_v_s_per_m"]) + f32(c["rate_filter_hz"])
            + six(c["hold_v"]))


def pose_pid_config(c: dict) -> bytes:
    return six(c["kp"]) + six(c["ki"]) + six(c["kd"]) + pid_options(c) + geometry(c["geometry"])


ACTUATOR_FIELDS = ("resistance_ohm", "torque_constant_nm_per_a", "back_emf_constant_v_s_per_rad",
                   "gear_ratio", "screw_lead_m", "rotor_inertia_kg_m2", "screw_inertia_kg_m2",
                   "motor_viscous_friction_nm_s_per_rad", "screw_viscous_friction_nm_s_per_rad")


def computed_torque_config(c: dict) -> bytes:
    body = pid_config(c) + b"".join(f32(c["actuator"][k]) for k in ACTUATOR_FIELDS)
    body += f32(c["payload_mass_kg"]) + b"".join(f32(x) for x in c["platform_inertia_kg_m2"])
    body += f32(c["gravity_m_s2"]) + f32(c["rate_filter_hz"]) + geometry(c["geometry"])
    return body


def open_loop_config(c: dict) -> bytes:
    if c["source"] == "constant":
        return bytes([0]) + six(c["voltage_v"])
    if c["source"] == "step":
        return bytes([1]) + f32(c["time_s"]) + six(c["before_v"]) + six(c["after_v"])
    body = bytes([2, {"hold": 0, "linear": 1}[c.get("interpolation", "hold")]])
    for leg in c["legs"]:
        body += bytes([len(leg)]) + b"".join(f32(p["t_s"]) + f32(p["voltage_v"]) for p in leg)
    return body


KINDS = {"pid": (1, pid_config), "open_loop": (2, open_loop_config),
         "leg_pid_ff": (3, leg_pid_ff_config), "pose_pid": (4, pose_pid_config),
         "computed_torque": (5, computed_torque_config)}


def encode(message: dict) -> bytes:
    kind = message["type"]
    if kind == "handshake":
        controller = message["controller"]
        code, body = KINDS[controller["kind"]]
        payload = bytes([HANDSHAKE, PROTOCOL_VERSION, int(message["pose_stream"]),
                         {"lockstep": 0, "real_time": 1}[message["pacing"]]])
        payload += struct.pack("<I", message["period_us"]) + bytes([code]) + body(controller)
    elif kind == "handshake_ack":
        payload = bytes([HANDSHAKE_ACK, PROTOCOL_VERSION,
                         KINDS[message["controller_kind"]][0]])
    elif kind == "plant_sample":
        payload = bytes([PLANT_SAMPLE]) + struct.pack("<HI", message["sequence"], message["time_us"])
        payload += b"".join(i24(v) for v in message["measured_leg_um"] + message["reference_leg_um"])
    elif kind == "plant_pose":
        payload = bytes([PLANT_POSE]) + struct.pack("<H", message["sequence"])
        payload += b"".join(i24(v) for v in message["position_um"] + message["orientation_urad"])
    elif kind == "command":
        payload = bytes([COMMAND]) + struct.pack("<H6hH", message["sequence"],
                                                 *message["voltage_mv"], message["compute_time_us"])
    elif kind == "error":
        payload = bytes([ERROR, message["code"]]) + struct.pack("<I", message["detail"])
        payload += message["text"].encode("utf-8")
    elif kind == "reset":
        payload = bytes([RESET])
    else:
        raise ValueError(kind)
    return frame(payload)


def check(name: str, wire: bytes) -> None:
    assert wire[-1] == 0 and 0 not in wire[:-1], name
    if name.endswith("no_zero_bytes"):
        assert wire[0] == 0xFF and len(wire) == 403 + 2 + 1, (name, len(wire))


PID = {"kind": "pid", "kp": 250.0, "ki": 40.0, "kd": 1.5, "period_s": 0.0078125,
       "form": "eq21", "anti_windup": "clamp", "derivative": "error",
       "derivative_filter_tau_s": 0.0, "output_limit_v": 12.0}

def circular_geometry(base_r, platform_r, base_sep_deg, platform_sep_deg) -> dict:
    """Joints in pairs (PROTOCOL.md 6.4), rounded to 1 um: any 12 points would do."""
    base, platform = [], []
    for leg in range(6):
        centre = 120.0 * (leg // 2)
        sign = -1 if leg % 2 == 0 else 1
        b = math.radians(centre + sign * base_sep_deg / 2)
        p = math.radians(centre + sign * (60.0 - platform_sep_deg / 2))
        base.append([round(base_r * math.cos(b), 6), round(base_r * math.sin(b), 6), 0.0])
        platform.append([round(platform_r * math.cos(p), 6), round(platform_r * math.sin(p), 6), 0.0])
    return {"base_joints_m": base, "platform_joints_m": platform}


GEOMETRY = circular_geometry(0.2, 0.12, 20.0, 20.0)

ACTUATOR = {"resistance_ohm": 2.18, "torque_constant_nm_per_a": 0.0234,
            "back_emf_constant_v_s_per_rad": 0.023462645, "gear_ratio": 5.0, "screw_lead_m": 0.004,
            "rotor_inertia_kg_m2": 1.03e-6, "screw_inertia_kg_m2": 2.4e-6,
            "motor_viscous_friction_nm_s_per_rad": 1.0e-6,
            "screw_viscous_friction_nm_s_per_rad": 1.0e-5}

VECTORS = [
    ("handshake_pid_lockstep", {"type": "handshake", "period_us": 7813, "pacing": "lockstep",
                                "pose_stream": False, "controller": PID}),
    ("handshake_pid_algorithm1_back_calculation",
     {"type": "handshake", "period_us": 5000, "pacing": "real_time", "pose_stream": True,
      "controller": dict(PID, form="algorithm1", derivative="measurement",
                         anti_windup={"back_calculation": {"gain": 20.0}},
                         derivative_filter_tau_s=0.001, period_s=0.005)}),
    ("handshake_open_loop_constant", {"type": "handshake", "period_us": 6667,
                                      "pacing": "lockstep", "pose_stream": False,
                                      "controller": {"kind": "open_loop", "source": "constant",
                                                     "voltage_v": [1.0] * 6}}),
    ("handshake_open_loop_step", {"type": "handshake", "period_us": 6667, "pacing": "lockstep",
                                  "pose_stream": False,
                                  "controller": {"kind": "open_loop", "source": "step",
                                                 "time_s": 0.5, "before_v": [0.0] * 6,
                                                 "after_v": [1.0, 1.0, 1.0, -1.0, -1.0, 2.5]}}),
    ("handshake_open_loop_schedule_full",
     {"type": "handshake", "period_us": 6667, "pacing": "lockstep", "pose_stream": False,
      "controller": {"kind": "open_loop", "source": "schedule", "interpolation": "linear",
                     "legs": [[{"t_s": 0.25 * j, "voltage_v": 0.5 * (j + leg) - 1.0}
                               for j in range(8)] for leg in range(6)]}}),
    # No zero byte anywhere in the 403-byte payload: exercises COBS 0xFF blocks (254 data bytes).
    ("handshake_open_loop_schedule_no_zero_bytes",
     {"type": "handshake", "period_us": 16909060, "pacing": "real_time", "pose_stream": True,
      "controller": {"kind": "open_loop", "source": "schedule", "interpolation": "linear",
                     "legs": [[{"t_s": round(0.101 + 0.3 * j + 0.017 * leg, 6),
                                "voltage_v": round(1.171 + 0.71 * j - 0.23 * leg, 6)}
                               for j in range(8)] for leg in range(6)]}}),
    ("handshake_leg_pid_ff", {"type": "handshake", "period_us": 1000, "pacing": "lockstep",
                              "pose_stream": False,
                              "controller": dict(PID, kind="leg_pid_ff", period_s=0.001,
                                                 back_emf_v_s_per_m=184.275, rate_filter_hz=25.0,
                                                 hold_v=[0.12, 0.12, 0.13, 0.13, 0.11, -0.5])}),
    ("handshake_pose_pid", {"type": "handshake", "period_us": 1000, "pacing": "lockstep",
                            "pose_stream": True,
                            "controller": {"kind": "pose_pid", "period_s": 0.001,
                                           "kp": [20000.0, 20000.0, 20000.0, 40000.0, 40000.0, 30000.0],
                                           "ki": [200000.0] * 6, "kd": [40.0] * 3 + [60.0] * 3,
                                           "form": "eq21", "anti_windup": "clamp",
                                           "derivative": "measurement",
                                           "derivative_filter_tau_s": 0.0005,
                                           "output_limit_v": 12.0, "geometry": GEOMETRY}}),
    ("handshake_computed_torque", {"type": "handshake", "period_us": 1000, "pacing": "real_time",
                                   "pose_stream": False,
                                   "controller": dict(PID, kind="computed_torque", period_s=0.001,
                                                      kp=10000.0, ki=50000.0, kd=20.0,
                                                      anti_windup={"back_calculation": {"gain": 200.0}},
                                                      actuator=ACTUATOR, payload_mass_kg=5.6,
                                                      platform_inertia_kg_m2=[0.0225, 0.0225, 0.045],
                                                      gravity_m_s2=9.80665, rate_filter_hz=25.0,
                                                      geometry=GEOMETRY)}),
    ("handshake_ack_pid", {"type": "handshake_ack", "controller_kind": "pid"}),
    ("handshake_ack_computed_torque", {"type": "handshake_ack",
                                       "controller_kind": "computed_torque"}),
    ("plant_sample_home", {"type": "plant_sample", "sequence": 1, "time_us": 6667,
                           "measured_leg_um": [251234, 250000, 300000, 199999, 450000, 1],
                           "reference_leg_um": [250000, 250000, 250000, 250000, 250000, -1]}),
    ("plant_sample_extremes", {"type": "plant_sample", "sequence": 65535, "time_us": 4294967295,
                               "measured_leg_um": [8388607, -8388608, 0, 0, 0, 0],
                               "reference_leg_um": [0, 0, 0, 0, 8388607, -8388608]}),
    ("plant_pose_tilted", {"type": "plant_pose", "sequence": 1,
                           "position_um": [1000, -2000, 250000],
                           "orientation_urad": [17453, -34907, 3141593]}),
    ("command_mixed", {"type": "command", "sequence": 1,
                       "voltage_mv": [1000, -1000, 500, 12000, -12000, 0],
                       "compute_time_us": 42}),
    ("command_all_zero", {"type": "command", "sequence": 0, "voltage_mv": [0] * 6,
                          "compute_time_us": 0}),
    ("error_invalid_config", {"type": "error", "code": 3, "detail": 0,
                              "text": "`period_s`: must be a finite period > 0 s"}),
    ("error_decode_failed", {"type": "error", "code": 6, "detail": 4, "text": ""}),
    ("reset", {"type": "reset"}),
]

# --- decode errors (PROTOCOL.md 2.5: the order of the checks decides the code) -----------------

def raw_frame(payload: bytes) -> bytes:
    """A frame around arbitrary payload bytes (type byte and fields), with a correct CRC."""
    return frame(payload)


def handshake_payload(message: dict) -> bytes:
    """The payload of a valid handshake, without the CRC (to be edited into invalid ones)."""
    wire = encode(message)
    return cobs_decode(wire[:-1])[:-2]


def cobs_decode(data: bytes) -> bytes:
    out, read = bytearray(), 0
    while read < len(data):
        code = data[read]
        assert code != 0 and read + code <= len(data)
        out += data[read + 1:read + code]
        read += code
        if code < 0xFF and read < len(data):
            out.append(0)
    return bytes(out)


HANDSHAKE_PID = {"type": "handshake", "period_us": 5000, "pacing": "lockstep",
                 "pose_stream": False, "controller": dict(PID, period_s=0.005)}
HS = handshake_payload(HANDSHAKE_PID)
SAMPLE_PAYLOAD = cobs_decode(encode({"type": "plant_sample", "sequence": 7, "time_us": 0,
                                     "measured_leg_um": [250000] * 6,
                                     "reference_leg_um": [250000] * 6})[:-1])


def with_byte(payload: bytes, offset: int, value: int) -> bytes:
    return payload[:offset] + bytes([value]) + payload[offset + 1:]


# (name, frame bytes, decode error code of PROTOCOL.md 7, its "received" value for codes 7 and 9)
DECODE_ERRORS = [
    ("oversized_406_bytes", bytes([0x55] * 406) + b"\x00", 1, None),
    ("cobs_block_past_the_end", bytes([0x05, 0x10, 0x01, 0x00]), 2, None),
    ("too_short_two_bytes", cobs_encode(b"\x7f\xff") + b"\x00", 3, None),
    ("crc_mismatch", cobs_encode(SAMPLE_PAYLOAD[:-1] + bytes([SAMPLE_PAYLOAD[-1] ^ 1])) + b"\x00",
     4, None),
    # CRC before type: an unknown type with a wrong CRC is a CRC error.
    ("crc_before_type", cobs_encode(b"\x33\x00\x00") + b"\x00", 4, None),
    ("unknown_type", raw_frame(b"\x33"), 5, None),
    ("plant_sample_one_byte_short", raw_frame(SAMPLE_PAYLOAD[:-3]), 6, None),
    ("reset_with_a_field", raw_frame(b"\x7f\x00"), 6, None),
    # Length before version: a 10-byte handshake with version 2 is BadLength, not version 2.
    ("handshake_short_with_version_2", raw_frame(bytes([0x01, 2, 0, 0, 0, 0, 0, 0])), 6, None),
    ("handshake_version_3", raw_frame(with_byte(HS, 1, 3)), 7, 3),
    # Version before flags, pacing and kind.
    ("handshake_version_0_bad_flags_unknown_kind",
     raw_frame(with_byte(with_byte(with_byte(HS, 1, 0), 2, 0x80), 8, 9)), 7, 0),
    ("handshake_flags_bit_1", raw_frame(with_byte(HS, 2, 0x02)), 8, None),
    ("handshake_pacing_2", raw_frame(with_byte(HS, 3, 2)), 8, None),
    # Flags and pacing before the kind.
    ("handshake_pacing_2_unknown_kind", raw_frame(with_byte(with_byte(HS, 3, 2), 8, 6)), 8, None),
    ("handshake_unknown_kind_6", raw_frame(with_byte(HS, 8, 6)), 9, 6),
    # The kind before its body: an unknown kind with no body at all.
    ("handshake_unknown_kind_0_no_body", raw_frame(HS[:8] + bytes([0])), 9, 0),
    ("handshake_pid_body_one_byte_short", raw_frame(HS[:-1]), 10, None),
    ("handshake_pid_trailing_byte", raw_frame(HS + b"\x00"), 10, None),
    ("handshake_pid_form_2", raw_frame(with_byte(HS, 9 + 24, 2)), 10, None),
    ("handshake_pid_anti_windup_3", raw_frame(with_byte(HS, 9 + 26, 3)), 10, None),
    ("handshake_open_loop_source_3", raw_frame(HS[:8] + bytes([2, 3])), 10, None),
    ("handshake_open_loop_schedule_count_9",
     raw_frame(HS[:8] + bytes([2, 2, 0, 9]) + f32(0.0) * 18), 10, None),
    ("handshake_ack_version_3", raw_frame(bytes([0x02, 3, 1])), 7, 3),
    ("handshake_ack_unknown_kind", raw_frame(bytes([0x02, 1, 6])), 9, 6),
    ("handshake_ack_long", raw_frame(bytes([0x02, 1, 1, 0])), 6, None),
    ("error_text_65_bytes", raw_frame(bytes([0x7E, 3, 0, 0, 0, 0]) + b"x" * 65), 6, None),
    ("error_text_not_utf8", raw_frame(bytes([0x7E, 3, 0, 0, 0, 0, 0xC3])), 6, None),
    ("error_without_detail", raw_frame(bytes([0x7E, 3, 0, 0, 0])), 6, None),
]


# --- the controller (PROTOCOL.md 4, 5.2, 6.1, 6.2, 6.6), as an independent model ----------------

def r32(x: float) -> float:
    """Rounds a double to binary32. For +, -, *, / of binary32 operands, the double result
    rounded to binary32 is the correctly rounded binary32 result (53 >= 2*24 + 2)."""
    return struct.unpack("<f", struct.pack("<f", x))[0]


def mv_from_v(v: float) -> int:
    x = v * 1000.0
    if math.isnan(x):
        return 0
    if x >= 32767:
        return 32767
    if x <= -32767:
        return -32767
    t = math.trunc(x)
    frac = x - t
    return t + 1 if frac >= 0.5 else t - 1 if frac <= -0.5 else t


class ConfigInvalid(Exception):
    pass


def require(ok: bool, text: str) -> None:
    if not ok:
        raise ConfigInvalid(text)


def entry(text: str, index: int) -> str:
    """`field`: requirement -> `field` (entry N): requirement (PROTOCOL.md 6.6)."""
    field, requirement = text.split(": ", 1)
    return "%s (entry %d): %s" % (field, index, requirement)


def finite(x: float) -> bool:
    return math.isfinite(x)


def validate_pid(c: dict) -> None:
    """PROTOCOL.md 6.6, kind 1, in the order of the rules."""
    for k in ("kp", "ki", "kd"):
        require(finite(r32(c[k])), "`%s`: must be a finite number" % k)
    T = r32(c["period_s"])
    require(finite(T) and T > 0, "`period_s`: must be a finite period > 0 s")
    tau = r32(c["derivative_filter_tau_s"])
    require(finite(tau) and tau >= 0, "`derivative_filter_tau_s`: must be a finite time "
            "constant >= 0 s (0 disables the filter)")
    L = r32(c["output_limit_v"])
    require(finite(L) and L > 0, "`output_limit_v`: must be a finite voltage > 0 V")
    if isinstance(c["anti_windup"], dict):
        g = r32(c["anti_windup"]["back_calculation"]["gain"])
        require(finite(g) and g > 0 and r32(g * T) <= 1.0,
                "`anti_windup.back_calculation.gain`: must satisfy 0 < gain <= 1/period_s (1/s)")


def validate_open_loop(c: dict) -> None:
    def legs_finite(values, field):
        values = values if isinstance(values, list) else [values] * 6
        for leg, v in enumerate(values):
            require(finite(r32(v)), "`%s` (entry %d): must be a finite voltage" % (field, leg))
    if c["source"] == "constant":
        legs_finite(c["voltage_v"], "voltage_v")
    elif c["source"] == "step":
        require(finite(r32(c["time_s"])), "`time_s`: must be a finite number")
        legs_finite(c["before_v"], "before_v")
        legs_finite(c["after_v"], "after_v")
    else:
        for leg, points in enumerate(c["legs"]):
            require(len(points) > 0, "`legs` (entry %d): needs at least one breakpoint" % leg)
            require(all(finite(r32(p["t_s"])) and finite(r32(p["voltage_v"])) for p in points),
                    "`legs` (entry %d): breakpoint times and voltages must be finite" % leg)
            require(all(r32(b["t_s"]) > r32(a["t_s"]) for a, b in zip(points, points[1:])),
                    "`legs` (entry %d): breakpoint times must increase strictly" % leg)


PI_F32 = r32(math.pi)  # 0x40490FDB


def validate_rate_filter(c: dict) -> None:
    f, T = r32(c["rate_filter_hz"]), r32(c["period_s"])
    require(finite(f) and f >= 0 and r32(r32(r32(2.0 * PI_F32) * f) * T) <= 0.5,
            "`rate_filter_hz`: must be >= 0 Hz (0 = raw differences) and at most "
            "0.5/(2π·period_s)")


def validate_geometry(g: dict) -> None:
    for field in ("base_joints_m", "platform_joints_m"):
        joints = [[r32(x) for x in joint] for joint in g[field]]
        for i, joint in enumerate(joints):
            require(all(finite(x) for x in joint),
                    "`geometry.%s` (entry %d): coordinates must be finite (m)" % (field, i))
            require(joint not in joints[:i],
                    "`geometry.%s` (entry %d): coincides with another joint" % (field, i))


def validate_leg_pid_ff(c: dict) -> None:
    validate_pid(c)
    b = r32(c["back_emf_v_s_per_m"])
    require(finite(b) and b >= 0, "`back_emf_v_s_per_m`: must be a finite gain >= 0 "
            "V·s/m (K_b·2πn/p)")
    validate_rate_filter(c)
    hold = c["hold_v"] if isinstance(c["hold_v"], list) else [c["hold_v"]] * 6
    for leg, v in enumerate(hold):
        require(finite(r32(v)), "`hold_v` (entry %d): must be a finite voltage" % leg)


def validate_pose_pid(c: dict) -> None:
    def per_axis(v, axis):
        return v[axis] if isinstance(v, list) else v
    for axis in range(6):
        try:
            validate_pid(dict(c, kp=per_axis(c["kp"], axis), ki=per_axis(c["ki"], axis),
                              kd=per_axis(c["kd"], axis)))
        except ConfigInvalid as invalid:
            raise ConfigInvalid(entry(str(invalid), axis))
    validate_geometry(c["geometry"])


def validate_computed_torque(c: dict) -> None:
    validate_pid(c)
    a = c["actuator"]
    for k in ACTUATOR_FIELDS[:5]:
        require(finite(r32(a[k])) and r32(a[k]) > 0, "`actuator.%s`: must be a finite number > 0" % k)
    for k in ACTUATOR_FIELDS[5:]:
        require(finite(r32(a[k])) and r32(a[k]) >= 0,
                "`actuator.%s`: must be a finite number >= 0" % k)
    m = r32(c["payload_mass_kg"])
    require(finite(m) and m >= 0, "`payload_mass_kg`: must be a finite mass >= 0 kg")
    for axis, inertia in enumerate(c["platform_inertia_kg_m2"]):
        require(finite(r32(inertia)) and r32(inertia) >= 0, "`platform_inertia_kg_m2` (entry %d): "
                "must be a finite inertia >= 0 kg·m²" % axis)
    require(finite(r32(c["gravity_m_s2"])), "`gravity_m_s2`: must be a finite number")
    validate_rate_filter(c)
    validate_geometry(c["geometry"])


class NotModelled:
    """Kinds 3-5: validated here, but their laws are the Rust modules' (PROTOCOL.md 6.3-6.5)."""

    def update(self, t, measured_m, reference_m):
        raise ValueError("the session vectors send no samples to kinds 3-5")


class PidModel:
    """PROTOCOL.md 6.1: six legs, binary32, every operation rounded on its own."""

    def __init__(self, c: dict):
        self.c = c
        self.legs = [{"e": 0.0, "y": 0.0, "i": 0.0, "d": 0.0} for _ in range(6)]
        self.started = False

    def update(self, t_s, measured_m, reference_m):
        c = self.c
        kp, ki, kd = r32(c["kp"]), r32(c["ki"]), r32(c["kd"])
        T, L = r32(c["period_s"]), r32(c["output_limit_v"])
        tau = r32(c["derivative_filter_tau_s"])

        def clamp(x):
            return -L if x < -L else L if x > L else x
        out = []
        for leg, y, r in zip(self.legs, measured_m, reference_m):
            e = r32(r - y)
            p = r32(kp * e)
            integrated = e if c["form"] == "eq21" else leg["e"]
            candidate = r32(leg["i"] + r32(r32(ki * T) * integrated))
            if c["derivative"] == "error":
                change = r32(e - leg["e"])
            else:
                change = -r32(y - leg["y"]) if self.started else 0.0
            rate = r32(r32(r32(tau * leg["d"]) + change) / r32(tau + T))
            d = r32(kd * rate)
            u = r32(r32(p + candidate) + d)
            v = clamp(u)
            aw = c["anti_windup"]
            if aw == "off":
                integral = candidate
            elif aw == "clamp":
                increment = r32(candidate - leg["i"])
                if (u > L and increment > 0) or (u < -L and increment < 0):
                    v = clamp(r32(r32(p + leg["i"]) + d))
                    integral = leg["i"]
                else:
                    integral = candidate
            else:
                g = r32(aw["back_calculation"]["gain"])
                integral = r32(candidate + r32(r32(g * T) * r32(v - u)))
            leg.update(e=e, y=y, i=integral, d=rate)
            out.append(v)
        self.started = True
        return out


class OpenLoopModel:
    """PROTOCOL.md 6.2: stateless, a function of the sample time."""

    def __init__(self, c: dict):
        self.c = c

    def update(self, t, measured_m, reference_m):
        c = self.c
        six_values = lambda v: [r32(x) for x in (v if isinstance(v, list) else [v] * 6)]
        if c["source"] == "constant":
            return six_values(c["voltage_v"])
        if c["source"] == "step":
            return six_values(c["before_v"] if t < r32(c["time_s"]) else c["after_v"])
        out = []
        for points in c["legs"]:
            pts = [(r32(p["t_s"]), r32(p["voltage_v"])) for p in points]
            if t < pts[0][0]:
                out.append(pts[0][1])
                continue
            j = max(i for i, (tj, _) in enumerate(pts) if tj <= t)
            tj, vj = pts[j]
            if c.get("interpolation", "hold") == "linear" and j + 1 < len(pts):
                tn, vn = pts[j + 1]
                out.append(r32(vj + r32(r32(r32(vn - vj) * r32(t - tj)) / r32(tn - tj))))
            else:
                out.append(vj)
        return out


def build(c: dict):
    if c["kind"] == "pid":
        validate_pid(c)
        return PidModel(c)
    if c["kind"] == "open_loop":
        validate_open_loop(c)
        return OpenLoopModel(c)
    {"leg_pid_ff": validate_leg_pid_ff, "pose_pid": validate_pose_pid,
     "computed_torque": validate_computed_torque}[c["kind"]](c)
    return NotModelled()


class SessionModel:
    """PROTOCOL.md 5.2, the controller state machine: replies as message dicts (a command
    without its compute time, an error with code and detail, and the text of Error 3)."""

    def __init__(self):
        self.running = None

    def on_message(self, m: dict) -> list:
        kind = m["type"]
        if kind == "handshake":
            self.running = None
            try:
                controller = build(m["controller"])
            except ConfigInvalid as invalid:
                text = str(invalid).encode("utf-8")[:64].decode("utf-8", "ignore")
                return [{"type": "error", "code": 3, "detail": 0, "text": text}]
            self.running = {"controller": controller, "pose_stream": m["pose_stream"],
                            "last": None, "command": None}
            return [{"type": "handshake_ack", "controller_kind": m["controller"]["kind"]}]
        if kind == "reset":
            self.running = None
            return []
        if kind in ("plant_pose", "error"):
            return []
        if kind in ("handshake_ack", "command"):
            type_byte = HANDSHAKE_ACK if kind == "handshake_ack" else COMMAND
            return [{"type": "error", "code": 7, "detail": type_byte}]
        assert kind == "plant_sample"
        k = m["sequence"]
        s = self.running
        if s is None:
            return [{"type": "error", "code": 4, "detail": k}]
        if s["last"] is not None:
            if k == s["last"]:
                return [s["command"]]
            if (k - s["last"] - 1) % 65536 >= 32768:
                return [{"type": "error", "code": 5, "detail": k}]
        s["last"] = k
        t = r32(m["time_us"] / 1e6)
        y = [r32(n / 1e6) for n in m["measured_leg_um"]]
        r = [r32(n / 1e6) for n in m["reference_leg_um"]]
        volts = s["controller"].update(t, y, r)
        s["command"] = {"type": "command", "sequence": k, "voltage_mv": [mv_from_v(v) for v in volts]}
        return [s["command"]]

    def on_decode_error(self, code: int, received) -> list:
        if code == 7:
            return [{"type": "error", "code": 1, "detail": received}]
        if code == 9:
            return [{"type": "error", "code": 2, "detail": received}]
        if self.running is None:
            return []
        return [{"type": "error", "code": 6, "detail": code}]


def sample(k: int, time_us: int, measured_um, reference_um) -> dict:
    return {"type": "plant_sample", "sequence": k, "time_us": time_us,
            "measured_leg_um": list(measured_um), "reference_leg_um": list(reference_um)}


def approach(k: int, sequence: int, period_us: int) -> dict:
    """Sample k of six legs approaching their references at different speeds, some far enough
    to saturate a 12 V output."""
    reference = [250000, 251000, 249000, 260000, 240000, 250500]
    start = [200000, 250000, 252000, 250000, 250000, 250700]
    measured = [r0 + (s0 - r0) * (40 - k) // 40 + ((k * 37 + leg * 11) % 23 - 11)
                for leg, (r0, s0) in enumerate(zip(reference, start))]
    return sample(sequence, k * period_us, measured, reference)


def message_step(session: SessionModel, message: dict) -> dict:
    return {"send_hex": encode(message).hex(), "what": message["type"],
            "expect": session.on_message(message)}


def error_step(session: SessionModel, name: str) -> dict:
    [(wire, code, received)] = [(w, c, r) for n, w, c, r in DECODE_ERRORS if n == name]
    return {"send_hex": wire.hex(), "what": "decode error %d (%s)" % (code, name),
            "expect": session.on_decode_error(code, received)}


def pid_session(name: str, controller: dict, first_sequence: int, extra) -> dict:
    session = SessionModel()
    period_us = round(controller["period_s"] * 1e6)
    steps = [message_step(session, {"type": "handshake", "period_us": period_us,
                                    "pacing": "lockstep", "pose_stream": False,
                                    "controller": controller})]
    for k in range(40):
        steps.append(message_step(session, approach(k, (first_sequence + k) % 65536, period_us)))
    steps += extra(session, period_us)
    return {"name": name, "steps": steps}


def retransmission_gap_stale(session: SessionModel, period_us: int) -> list:
    last = approach(39, 39, period_us)
    return [message_step(session, last),                              # retransmission
            message_step(session, approach(41, 41, period_us)),       # gap: 40 missing
            message_step(session, approach(40, 40, period_us)),       # older: Error 5
            message_step(session, approach(42, 42, period_us)),
            message_step(session, {"type": "reset"}),
            message_step(session, approach(43, 43, period_us))]      # Error 4


def schedule_session() -> dict:
    session = SessionModel()
    legs = [[{"t_s": 0.1, "voltage_v": 1.0}, {"t_s": 0.3, "voltage_v": -2.0},
             {"t_s": 0.35, "voltage_v": 0.7}],
            [{"t_s": 0.0, "voltage_v": 0.5}],
            [{"t_s": 0.05, "voltage_v": 3.3}, {"t_s": 0.4, "voltage_v": 3.0}],
            [{"t_s": 0.2, "voltage_v": -1.0}, {"t_s": 0.2001, "voltage_v": 1.0}],
            [{"t_s": -1.0, "voltage_v": 0.1}, {"t_s": 1.0, "voltage_v": 0.2}],
            [{"t_s": 0.123456, "voltage_v": 11.9}, {"t_s": 0.2, "voltage_v": -11.9},
             {"t_s": 0.3, "voltage_v": 0.0}]]
    steps = []
    times_us = [0, 50000, 99999, 100000, 150001, 200000, 200050, 200100, 299999, 300000, 325000,
                349999, 350000, 399999, 400000, 1000000, 4294967295]
    for interpolation in ("linear", "hold"):
        controller = {"kind": "open_loop", "source": "schedule", "interpolation": interpolation,
                      "legs": legs}
        steps.append(message_step(session, {"type": "handshake", "period_us": 1000,
                                            "pacing": "lockstep", "pose_stream": False,
                                            "controller": controller}))
        for k, t in enumerate(times_us):
            steps.append(message_step(session, sample(k, t, [0] * 6, [0] * 6)))
    step = {"kind": "open_loop", "source": "step", "time_s": 0.25, "before_v": [0.0] * 6,
            "after_v": [1.0, -1.0, 2.5, 12.0, -12.0, 40.0]}
    steps.append(message_step(session, {"type": "handshake", "period_us": 1000,
                                        "pacing": "lockstep", "pose_stream": False,
                                        "controller": step}))
    for k, t in enumerate([249999, 250000, 250001]):
        steps.append(message_step(session, sample(k, t, [0] * 6, [0] * 6)))
    return {"name": "open_loop_schedule_and_step", "steps": steps}


def state_machine_session() -> dict:
    """Every cell of the PROTOCOL.md 5.2 table, in both states."""
    session = SessionModel()
    valid = dict(HANDSHAKE_PID)
    invalid = dict(HANDSHAKE_PID, controller=dict(PID, period_s=-1.0))
    bad_gain = dict(HANDSHAKE_PID, controller=dict(PID, period_s=0.005,
                                                   anti_windup={"back_calculation": {"gain": 201.0}}))
    ignored_gain = dict(HANDSHAKE_PID, controller=dict(PID, period_s=0.005, anti_windup="clamp"))
    bad_leg = dict(HANDSHAKE_PID, controller={
        "kind": "open_loop", "source": "schedule", "interpolation": "hold",
        "legs": [[{"t_s": 0.0, "voltage_v": 1.0}]] * 2
        + [[{"t_s": 0.5, "voltage_v": 1.0}, {"t_s": 0.5, "voltage_v": 2.0}]]
        + [[{"t_s": 0.0, "voltage_v": 1.0}]] * 3})
    pose = {"type": "plant_pose", "sequence": 0, "position_um": [0, 0, 250000],
            "orientation_urad": [0, 0, 0]}
    command = {"type": "command", "sequence": 0, "voltage_mv": [0] * 6, "compute_time_us": 0}
    ack = {"type": "handshake_ack", "controller_kind": "pid"}
    plant_error = {"type": "error", "code": 8, "detail": 3, "text": "timeout"}
    s = lambda k: approach(k, k, 5000)
    steps = []
    # AWAITING_HANDSHAKE
    for message in (s(0), pose, command, ack, plant_error, {"type": "reset"}):
        steps.append(message_step(session, message))
    for name in ("crc_mismatch", "handshake_flags_bit_1", "handshake_pid_form_2",
                 "handshake_version_3", "handshake_unknown_kind_6", "handshake_ack_version_3"):
        steps.append(error_step(session, name))
    steps.append(message_step(session, invalid))
    steps.append(message_step(session, bad_leg))
    steps.append(message_step(session, bad_gain))
    # A gain that would be invalid is ignored when anti_windup is not back_calculation.
    wire_ignored = bytearray(handshake_payload(ignored_gain))
    wire_ignored[9 + 27:9 + 31] = f32(float("nan"))
    steps.append({"send_hex": raw_frame(bytes(wire_ignored)).hex(),
                  "what": "handshake, clamp with a NaN back_calculation_gain (ignored)",
                  "expect": session.on_message(ignored_gain)})
    steps.append(message_step(session, {"type": "reset"}))
    # RUNNING: the first sample may carry any sequence number.
    steps.append(message_step(session, valid))
    steps.append(message_step(session, s(500)))
    for message in (pose, command, ack, plant_error):
        steps.append(message_step(session, message))
    for name in ("crc_mismatch", "unknown_type", "plant_sample_one_byte_short",
                 "handshake_flags_bit_1", "handshake_pid_form_2", "error_text_65_bytes",
                 "handshake_version_3", "handshake_unknown_kind_6", "handshake_ack_unknown_kind",
                 "too_short_two_bytes", "cobs_block_past_the_end", "oversized_406_bytes"):
        steps.append(error_step(session, name))
    steps.append(message_step(session, s(501)))       # still running after all of those
    steps.append(message_step(session, valid))        # a new handshake: fresh controller state
    steps.append(message_step(session, s(0)))
    steps.append(message_step(session, invalid))      # refused while running: session dropped
    steps.append(message_step(session, s(1)))
    return {"name": "state_machine", "steps": steps}


def validation_session() -> dict:
    """PROTOCOL.md 6.6 for kinds 3-5 (the C library implements kinds 1-2 only): each invalid
    configuration gets Error 3 with the text of the first failing rule; each valid one an ack."""
    session = SessionModel()
    controllers = {name: message["controller"] for name, message in VECTORS
                   if name in ("handshake_leg_pid_ff", "handshake_pose_pid",
                               "handshake_computed_torque")}
    ff = controllers["handshake_leg_pid_ff"]
    pose = controllers["handshake_pose_pid"]
    ct = controllers["handshake_computed_torque"]
    nan, inf = float("nan"), float("inf")

    def with_joint(plate, index, joint):
        g = dict(pose["geometry"])
        g[plate] = [list(j) for j in g[plate]]
        g[plate][index] = joint
        return dict(pose, geometry=g)
    base = pose["geometry"]["base_joints_m"]
    platform = pose["geometry"]["platform_joints_m"]
    cases = [
        ff,
        dict(ff, kd=nan),
        dict(ff, back_emf_v_s_per_m=-1.0),
        dict(ff, rate_filter_hz=79.5774),     # 0.5/(2 pi T) = 79.577 at T = 1 ms: both sides
        dict(ff, rate_filter_hz=79.5776),
        dict(ff, hold_v=[0.0, 0.0, 0.0, inf, 0.0, 0.0]),
        pose,
        dict(pose, period_s=0.0),
        dict(pose, ki=[200000.0] * 4 + [nan, 200000.0]),
        with_joint("platform_joints_m", 5, platform[2]),
        with_joint("base_joints_m", 1, [base[1][0], nan, 0.0]),
        with_joint("base_joints_m", 3, [base[0][0], base[0][1], -0.0]),
        ct,
        dict(ct, anti_windup={"back_calculation": {"gain": 2000.0}}),
        dict(ct, actuator=dict(ct["actuator"], gear_ratio=0.0)),
        dict(ct, actuator=dict(ct["actuator"], screw_inertia_kg_m2=-1e-9)),
        dict(ct, payload_mass_kg=-1.0),
        dict(ct, platform_inertia_kg_m2=[0.0225, 0.0225, -0.1]),
        dict(ct, gravity_m_s2=inf),
        dict(ct, rate_filter_hz=1e9),
    ]
    steps = []
    for controller in cases:
        handshake = {"type": "handshake", "period_us": 1000, "pacing": "lockstep",
                     "pose_stream": False, "controller": controller}
        steps.append(message_step(session, handshake))
    # The handshake's own period_us is not validated.
    steps.append(message_step(session, dict(HANDSHAKE_PID, period_us=0)))
    return {"name": "validation_kinds_3_to_5", "steps": steps}


def sessions() -> list:
    eq21_clamp = dict(PID, period_s=0.005)
    algorithm1 = dict(PID, period_s=0.005, form="algorithm1", derivative="measurement",
                      derivative_filter_tau_s=0.002, anti_windup={"back_calculation": {"gain": 50.0}})
    off = dict(PID, kp=900.0, ki=3000.0, kd=4.0, period_s=0.001, anti_windup="off",
               output_limit_v=24.0)
    return [
        pid_session("pid_eq21_clamp", eq21_clamp, 0, retransmission_gap_stale),
        pid_session("pid_algorithm1_back_calculation_filtered_measurement_wrap", algorithm1,
                    65520, lambda session, period_us: []),
        pid_session("pid_anti_windup_off_error_derivative", off, 0, lambda session, period_us: []),
        schedule_session(),
        state_machine_session(),
        validation_session(),
    ]


def kinds_used(session: dict) -> list:
    names = {code: name for name, (code, _) in KINDS.items()}
    kinds = set()
    for step in session["steps"]:
        if step["what"] == "handshake":   # a well-formed handshake (message_step)
            kinds.add(names[cobs_decode(bytes.fromhex(step["send_hex"])[:-1])[8]])
    return sorted(kinds)


if __name__ == "__main__":
    for name, message in VECTORS:
        check(name, encode(message))
    print(json.dumps({
        "protocol_version": PROTOCOL_VERSION,
        "crc": {"name": "CRC-16/CCITT-FALSE", "check_123456789": "%04x" % crc16_ccitt_false(b"123456789")},
        "vectors": [{"name": name, "message": message, "frame_hex": encode(message).hex()}
                    for name, message in VECTORS],
        "decode_errors": [{"name": name, "frame_hex": wire.hex(), "decode_error": code}
                          for name, wire, code, _ in DECODE_ERRORS],
        "sessions": [dict(session, controller_kinds=kinds_used(session)) for session in sessions()],
    }, indent=1))
