#!/usr/bin/env python3
"""Writes frames.json: named protocol messages and their exact frame bytes.

An independent implementation of PROTOCOL.md in plain Python (no shared code with the Rust
crate): the Rust test `tests/vectors.rs` checks that stewart-protocol encodes every message to
exactly these bytes and decodes these bytes back to the message. A C implementation is checked
against the same file. Run: python3 make_vectors.py > frames.json
"""
import json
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


def pid_config(c: dict) -> bytes:
    body = b"".join(f32(c[k]) for k in
                    ("kp", "ki", "kd", "period_s", "output_limit_v", "derivative_filter_tau_s"))
    body += bytes([{"eq21": 0, "algorithm1": 1}[c["form"]],
                   {"error": 0, "measurement": 1}[c["derivative"]]])
    aw = c["anti_windup"]
    if isinstance(aw, dict):
        body += bytes([2]) + f32(aw["back_calculation"]["gain"])
    else:
        body += bytes([{"off": 0, "clamp": 1}[aw]]) + f32(0.0)
    return body


def open_loop_config(c: dict) -> bytes:
    def six(v):
        v = v if isinstance(v, list) else [v] * 6
        return b"".join(f32(x) for x in v)
    if c["source"] == "constant":
        return bytes([0]) + six(c["voltage_v"])
    if c["source"] == "step":
        return bytes([1]) + f32(c["time_s"]) + six(c["before_v"]) + six(c["after_v"])
    body = bytes([2, {"hold": 0, "linear": 1}[c.get("interpolation", "hold")]])
    for leg in c["legs"]:
        body += bytes([len(leg)]) + b"".join(f32(p["t_s"]) + f32(p["voltage_v"]) for p in leg)
    return body


def encode(message: dict) -> bytes:
    kind = message["type"]
    if kind == "handshake":
        controller = message["controller"]
        code, body = {"pid": (1, pid_config), "open_loop": (2, open_loop_config)}[controller["kind"]]
        payload = bytes([HANDSHAKE, PROTOCOL_VERSION, int(message["pose_stream"]),
                         {"lockstep": 0, "real_time": 1}[message["pacing"]]])
        payload += struct.pack("<I", message["period_us"]) + bytes([code]) + body(controller)
    elif kind == "handshake_ack":
        payload = bytes([HANDSHAKE_ACK, PROTOCOL_VERSION,
                         {"pid": 1, "open_loop": 2}[message["controller_kind"]]])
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
    ("handshake_ack_pid", {"type": "handshake_ack", "controller_kind": "pid"}),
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

if __name__ == "__main__":
    for name, message in VECTORS:
        check(name, encode(message))
    print(json.dumps({
        "protocol_version": PROTOCOL_VERSION,
        "crc": {"name": "CRC-16/CCITT-FALSE", "check_123456789": "%04x" % crc16_ccitt_false(b"123456789")},
        "vectors": [{"name": name, "message": message, "frame_hex": encode(message).hex()}
                    for name, message in VECTORS],
    }, indent=1))
