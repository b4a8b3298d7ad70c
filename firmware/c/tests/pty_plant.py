#!/usr/bin/env python3
"""End-to-end test of the C controller over a real pseudo-terminal pair.

socat creates two linked ptys (`pty,raw,echo=0`); the C controller opens one as its serial
device, this script plays the plant on the other. Frames are built with the independent Python
encoder `firmware/protocol/test-vectors/make_vectors.py` (and the exact bytes of `frames.json`),
replies are decoded here, and every Command is checked bit for bit against a reference PID
computed in this file from the paper's formula (Algorithm 1 / eq. 21, binary32 arithmetic
emulated by rounding after every operation) in closed loop with a simple leg model.

Run: python3 tests/pty_plant.py --controller build/host/stewart_c_controller \
         --vectors ../protocol/test-vectors/frames.json
Exit code 0 when every check passes, 1 otherwise (each failure is printed).
"""
import argparse
import json
import os
import select
import shutil
import struct
import subprocess
import sys
import tempfile
import time
import tty

HERE = os.path.dirname(os.path.abspath(__file__))

FAILURES = []


def check(condition, what):
    if not condition:
        FAILURES.append(what)
        print("FAIL:", what, file=sys.stderr)
    return condition


def f32(x):
    """Rounds a Python float (binary64) to the nearest binary32: one IEEE rounding per call."""
    return struct.unpack("<f", struct.pack("<f", x))[0]


def round_saturating(value, lo, hi):
    """PROTOCOL.md §4: half away from zero, saturated, NaN → 0."""
    if value != value:
        return 0
    if value >= hi:
        return hi
    if value <= lo:
        return lo
    t = int(value)
    frac = value - t
    if frac >= 0.5:
        t += 1
    elif frac <= -0.5:
        t -= 1
    return max(lo, min(hi, t))


def cobs_decode(data):
    out = bytearray()
    i = 0
    while i < len(data):
        code = data[i]
        if code == 0 or i + code > len(data):
            raise ValueError("bad COBS")
        out += data[i + 1:i + code]
        i += code
        if code < 0xFF and i < len(data):
            out.append(0)
    return bytes(out)


class ReferencePid:
    """The paper's PID per leg, binary32 arithmetic in the same order as stewart_pid.c/pid.rs."""

    def __init__(self, c):
        self.kp, self.ki, self.kd = f32(c["kp"]), f32(c["ki"]), f32(c["kd"])
        self.T = f32(c["period_s"])
        self.limit = f32(c["output_limit_v"])
        self.tau = f32(c["derivative_filter_tau_s"])
        self.form = c["form"]
        self.derivative = c["derivative"]
        aw = c["anti_windup"]
        self.anti_windup = "back_calculation" if isinstance(aw, dict) else aw
        self.gain = f32(aw["back_calculation"]["gain"]) if isinstance(aw, dict) else 0.0
        self.legs = [dict(e=0.0, y=0.0, i=0.0, d=0.0) for _ in range(6)]
        self.started = False

    def clamp(self, u):
        return -self.limit if u < -self.limit else (self.limit if u > self.limit else u)

    def update(self, measured_m, reference_m):
        out = []
        for leg, y, r in zip(self.legs, measured_m, reference_m):
            e = f32(r - y)                                      # Algorithm 1 line 5
            p = f32(self.kp * e)                                # line 7
            ie = leg["e"] if self.form == "algorithm1" else e   # line 9 / eq. 21
            cand = f32(leg["i"] + f32(f32(self.ki * self.T) * ie))
            if self.derivative == "measurement":
                change = f32(-f32(y - leg["y"])) if self.started else 0.0
            else:
                change = f32(e - leg["e"])                      # line 11
            rate = f32(f32(f32(self.tau * leg["d"]) + change) / f32(self.tau + self.T))
            d = f32(self.kd * rate)
            unsat = f32(f32(p + cand) + d)                      # eq. 22
            u = self.clamp(unsat)
            if self.anti_windup == "clamp":
                inc = f32(cand - leg["i"])
                if (unsat > self.limit and inc > 0) or (unsat < -self.limit and inc < 0):
                    u = self.clamp(f32(f32(p + leg["i"]) + d))
                else:
                    leg["i"] = cand
            elif self.anti_windup == "back_calculation":
                leg["i"] = f32(cand + f32(f32(self.gain * self.T) * f32(u - unsat)))
            else:
                leg["i"] = cand
            leg["e"], leg["y"], leg["d"] = e, y, rate
            out.append(u)
        self.started = True
        return out


class Link:
    """The plant's end of the pty pair."""

    def __init__(self, path):
        self.fd = os.open(path, os.O_RDWR | os.O_NOCTTY)
        tty.setraw(self.fd)
        self.pending = bytearray()

    def send(self, frame):
        os.write(self.fd, frame)

    def receive(self, timeout_s=3.0):
        """The next reply frame as (type, payload) or None on timeout; checks COBS and CRC."""
        deadline = time.monotonic() + timeout_s
        while 0 not in self.pending:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([self.fd], [], [], left)[0]:
                return None
            self.pending += os.read(self.fd, 4096)
        end = self.pending.index(0)
        raw = bytes(self.pending[:end])
        del self.pending[:end + 1]
        if not raw:
            return self.receive(timeout_s)
        payload = cobs_decode(raw)
        body, crc = payload[:-2], struct.unpack("<H", payload[-2:])[0]
        check(crc == mv.crc16_ccitt_false(body), "reply CRC valid")
        return body[0], body, raw + b"\x00"

    def close(self):
        os.close(self.fd)


def parse_command(body):
    sequence = struct.unpack_from("<H", body, 1)[0]
    mv_values = list(struct.unpack_from("<6h", body, 3))
    compute_us = struct.unpack_from("<H", body, 15)[0]
    return sequence, mv_values, compute_us


def parse_error(body):
    code, detail = struct.unpack_from("<BI", body, 1)
    return code, detail, body[6:].decode("utf-8")


def sample_frame(sequence, time_us, measured_um, reference_um):
    return mv.encode({"type": "plant_sample", "sequence": sequence, "time_us": time_us,
                      "measured_leg_um": measured_um, "reference_leg_um": reference_um})


def run_closed_loop(link, controller_cfg, steps, pose_stream, label, first_sequence=0):
    """Lockstep loop with a leg model ẏ = b·u per leg (zero-order hold over T); returns the
    reference PID so a test can continue the run."""
    reference = ReferencePid(controller_cfg)
    period_s = controller_cfg["period_s"]
    b_m_per_v_s = 0.1
    lengths_m = [0.25] * 6
    mismatches = 0
    saturated = 0
    compute_us = []
    t0 = time.monotonic()
    for k in range(steps):
        sequence = (first_sequence + k) & 0xFFFF
        time_us = round_saturating(k * period_s * 1e6, 0, 2**32 - 1)
        step = 0.0 if k < 5 else 1.0
        targets_m = [0.25 + step * d for d in (0.01, 0.02, -0.01, 0.005, 0.1, -0.03)]
        measured_um = [round_saturating(y * 1e6, -(1 << 23), (1 << 23) - 1) for y in lengths_m]
        reference_um = [round_saturating(r * 1e6, -(1 << 23), (1 << 23) - 1) for r in targets_m]
        if pose_stream:
            link.send(mv.encode({"type": "plant_pose", "sequence": sequence,
                                 "position_um": [0, 0, 250000], "orientation_urad": [0, 0, 0]}))
        link.send(sample_frame(sequence, time_us, measured_um, reference_um))
        reply = link.receive()
        if not check(reply is not None and reply[0] == 0x20, f"{label}: Command for sample {k}"):
            return reference
        got_sequence, got_mv, got_compute = parse_command(reply[1])
        compute_us.append(got_compute)
        expected_v = reference.update([f32(n / 1e6) for n in measured_um],
                                      [f32(n / 1e6) for n in reference_um])
        expected_mv = [round_saturating(u * 1e3, -32767, 32767) for u in expected_v]
        saturated += sum(1 for u in expected_v if abs(u) == reference.limit)
        check(got_sequence == sequence, f"{label}: sequence echoed at sample {k}")
        if got_mv != expected_mv:
            mismatches += 1
            if mismatches <= 3:
                print(f"{label}: sample {k}: got {got_mv}, expected {expected_mv}",
                      file=sys.stderr)
        # the plant applies the quantised voltages for one period (zero-order hold)
        lengths_m = [y + b_m_per_v_s * (m / 1000.0) * period_s for y, m in zip(lengths_m, got_mv)]
    elapsed_s = time.monotonic() - t0
    check(mismatches == 0, f"{label}: {mismatches} of {steps} commands differ from the reference")
    check(saturated > 0, f"{label}: the run reaches the saturation (anti-windup exercised)")
    compute_us.sort()
    print(f"  {label}: {steps - mismatches}/{steps} lockstep commands bit-exact, "
          f"{steps / elapsed_s:.0f} round trips/s over the pty, "
          f"median compute time {compute_us[len(compute_us) // 2]} µs, "
          f"{saturated} saturated leg-samples, final legs {[round(y, 4) for y in lengths_m]}")
    return reference


def wait_until_ready(log_path, controller, timeout_s=10.0):
    """Waits for the controller's `waiting for a handshake` line: it has opened and flushed the
    device, so nothing sent from now on is lost."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        with open(log_path) as f:
            if "waiting for a handshake" in f.read():
                return
        if controller.poll() is not None:
            raise SystemExit(f"pty_plant.py: the controller exited early ({controller.returncode})")
        time.sleep(0.02)
    raise SystemExit("pty_plant.py: the controller did not open its device within 10 s")


def main():
    global mv
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--controller", required=True, help="path of stewart_c_controller")
    parser.add_argument("--vectors", required=True, help="path of frames.json")
    parser.add_argument("--steps", type=int, default=300, help="lockstep samples per session")
    args = parser.parse_args()
    if shutil.which("socat") is None:
        print("pty_plant.py: socat is required (apt-get install socat)", file=sys.stderr)
        return 2
    sys.path.insert(0, os.path.dirname(os.path.abspath(args.vectors)))
    import make_vectors as mv_module
    mv = mv_module
    with open(args.vectors) as f:
        vectors = {v["name"]: v for v in json.load(f)["vectors"]}

    workdir = tempfile.mkdtemp(prefix="stewart-pty-")
    plant_path = os.path.join(workdir, "plant")
    controller_path = os.path.join(workdir, "controller")
    socat = subprocess.Popen(["socat", f"pty,raw,echo=0,link={plant_path}",
                              f"pty,raw,echo=0,link={controller_path}"],
                             stderr=subprocess.DEVNULL)
    controller = None
    log = None
    try:
        for _ in range(100):
            if os.path.exists(plant_path) and os.path.exists(controller_path):
                break
            time.sleep(0.05)
        link = Link(plant_path)
        log_path = os.path.join(workdir, "controller.log")
        log = open(log_path, "w")
        controller = subprocess.Popen([args.controller, "--device", controller_path,
                                       "--baud", "115200", "--verbose"], stderr=log)
        wait_until_ready(log_path, controller)

        # 1. A sample before any handshake: Error 4 (not ready), detail = sequence.
        link.send(sample_frame(7, 0, [250000] * 6, [250000] * 6))
        reply = link.receive()
        check(reply is not None and reply[0] == 0x7E and parse_error(reply[1])[:2] == (4, 7),
              "sample before handshake → Error 4 (not_ready, detail 7)")

        # 2. Invalid config (period_s = 0): Error 3, byte-identical to the shared vector.
        bad = dict(vectors["handshake_pid_lockstep"]["message"])
        bad["controller"] = dict(bad["controller"], period_s=0.0)
        link.send(b"\x00" + mv.encode(bad))
        reply = link.receive()
        check(reply is not None and reply[2].hex() == vectors["error_invalid_config"]["frame_hex"],
              "invalid config → the exact frame of vector error_invalid_config")

        # 3. The PID handshake of the vectors: HandshakeAck byte-identical to handshake_ack_pid.
        link.send(b"\x00" + bytes.fromhex(vectors["handshake_pid_lockstep"]["frame_hex"]))
        reply = link.receive()
        check(reply is not None and reply[2].hex() == vectors["handshake_ack_pid"]["frame_hex"],
              "handshake_pid_lockstep → the exact frame of vector handshake_ack_pid")
        cfg = vectors["handshake_pid_lockstep"]["message"]["controller"]
        reference = run_closed_loop(link, cfg, args.steps, False, "eq21+clamp")

        # 4. Retransmission: the same sample again gets the same Command; the law is not run.
        k = args.steps - 1
        link.send(sample_frame(k, 0, [250000] * 6, [250000] * 6))
        reply = link.receive()
        check(reply is not None and reply[0] == 0x20 and parse_command(reply[1])[0] == k,
              "retransmitted sample → the stored Command")

        # 5. A corrupted sample (payload changed, CRC kept): Error 6 with decode code 4 (CRC).
        good = cobs_decode(sample_frame(k + 1, 0, [250000] * 6, [250000] * 6)[:-1])
        corrupted = bytes([good[0], good[1] ^ 0x40]) + good[2:]
        link.send(mv.cobs_encode(corrupted) + b"\x00")
        reply = link.receive()
        check(reply is not None and reply[0] == 0x7E and parse_error(reply[1])[:2] == (6, 4),
              "corrupted sample → Error 6 (decode_failed, detail 4 = CRC)")

        # 6. Garbage without delimiter, then a 0x00: resynchronised, next sample answered.
        link.send(bytes(range(1, 200)) + b"\x00")
        reply = link.receive()
        check(reply is not None and reply[0] == 0x7E and parse_error(reply[1])[0] == 6,
              "garbage frame → Error 6")
        # 7. An older sample: Error 5 (stale), detail = its sequence.
        link.send(sample_frame(k - 10, 0, [250000] * 6, [250000] * 6))
        reply = link.receive()
        check(reply is not None and reply[0] == 0x7E and parse_error(reply[1])[:2] == (5, k - 10),
              "older sample → Error 5 (stale_sequence)")

        # 8. Reset: no reply; a sample now gets Error 4.
        link.send(bytes.fromhex(vectors["reset"]["frame_hex"]))
        link.send(sample_frame(k + 1, 0, [250000] * 6, [250000] * 6))
        reply = link.receive()
        check(reply is not None and reply[0] == 0x7E and parse_error(reply[1])[0] == 4,
              "after Reset → Error 4 (not ready)")

        # 9. New session: Algorithm 1, derivative on measurement with filter, back-calculation,
        #    pose stream (PlantPose before each PlantSample), sequence wrapping through 65535.
        link.send(b"\x00" + bytes.fromhex(
            vectors["handshake_pid_algorithm1_back_calculation"]["frame_hex"]))
        reply = link.receive()
        check(reply is not None and reply[0] == 0x02 and reply[1][2] == 1, "second handshake acked")
        cfg2 = vectors["handshake_pid_algorithm1_back_calculation"]["message"]["controller"]
        run_closed_loop(link, cfg2, args.steps, True, "algorithm1+back-calc+filter",
                        first_sequence=65536 - args.steps // 2)

        # 10. Open loop constant 1 V (a new handshake while running rebuilds the controller).
        link.send(b"\x00" + bytes.fromhex(vectors["handshake_open_loop_constant"]["frame_hex"]))
        reply = link.receive()
        check(reply is not None and reply[0] == 0x02 and reply[1][2] == 2, "open-loop handshake acked")
        link.send(sample_frame(0, 0, [250000] * 6, [250000] * 6))
        reply = link.receive()
        check(reply is not None and reply[0] == 0x20 and parse_command(reply[1])[1] == [1000] * 6,
              "open loop constant → 1000 mV on every leg")

        # 11. Unknown controller kind: Error 2 with the kind.
        raw = bytes([0x01, 1, 0, 0]) + struct.pack("<I", 5000) + bytes([9])
        link.send(b"\x00" + mv.cobs_encode(raw + struct.pack("<H", mv.crc16_ccitt_false(raw)))
                  + b"\x00")
        reply = link.receive()
        check(reply is not None and reply[0] == 0x7E and parse_error(reply[1])[:2] == (2, 9),
              "unknown controller kind → Error 2 (detail 9)")

        # 12. Hang up: the controller exits cleanly.
        link.close()
        socat.terminate()
        socat.wait(timeout=5)
        try:
            code = controller.wait(timeout=5)
            check(code == 0, f"controller exits 0 on hangup (got {code})")
        except subprocess.TimeoutExpired:
            check(False, "controller exits within 5 s of the hangup")
    finally:
        if controller is not None and controller.poll() is None:
            controller.kill()
        if socat.poll() is None:
            socat.kill()
        if log is not None:
            log.close()
            if FAILURES:
                with open(log.name) as f:
                    tail = f.read().splitlines()[-20:]
                print("controller log (last lines):", *tail, sep="\n  ", file=sys.stderr)
        shutil.rmtree(workdir, ignore_errors=True)
    if FAILURES:
        print(f"pty_plant.py: {len(FAILURES)} check(s) FAILED", file=sys.stderr)
        return 1
    print("pty_plant.py: all end-to-end checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
