//! The plant side of the wire protocol against a controller written to PROTOCOL.md and
//! misbehaving on purpose: the test plays the controller (the reference `ControllerSession`
//! behind a socat pseudo-terminal pair, `--target serial:<pty>`), so these tests need socat but
//! no firmware. Each checks a rule of §5.2–§5.4 from the plant's side.

mod common;
use common::*;
use std::fs::OpenOptions;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use stewart_control::ControllerKind;
use stewart_protocol::{
    encode_frame, ControllerSession, ErrorCode, ErrorReport, FrameDecoder, HandshakeAck, Message,
    MAX_FRAME_BYTES,
};

struct KillOnDrop(Child);

impl Drop for KillOnDrop {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// `socat` pseudo-terminal pair: the runner's end and the controller's end (symlinks).
fn pty_pair(dir: &Path) -> (KillOnDrop, PathBuf, PathBuf) {
    let (a, b) = (dir.join("pty-runner"), dir.join("pty-controller"));
    let child = Command::new("socat")
        .arg(format!("pty,raw,echo=0,link={}", a.display()))
        .arg(format!("pty,raw,echo=0,link={}", b.display()))
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("socat (apt-get install socat, or bash ci/install-system-packages.sh)");
    let child = KillOnDrop(child);
    let started = Instant::now();
    while !(a.exists() && b.exists()) {
        assert!(
            started.elapsed() < Duration::from_secs(10),
            "socat made no ptys"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    (child, a, b)
}

/// How the test's controller departs from the reference session.
#[derive(Clone, Copy)]
struct Misbehaviour {
    /// Send an undecodable frame (bad CRC) just before every reply.
    garbage_before_replies: bool,
    /// Implement kinds 1 and 2 only: decline the others with Error 2 (PROTOCOL.md §5.2).
    pid_and_open_loop_only: bool,
    /// Stop answering after this many PlantSamples.
    silent_after_samples: usize,
    /// Acknowledge every handshake with kind 2 (open_loop), whatever was asked.
    wrong_ack_kind: bool,
    /// Forget the session after this many PlantSamples (as a board that rebooted): the next
    /// sample gets Error 4 (not_ready).
    reboot_after_samples: usize,
    /// Ignore this many handshakes (a board still booting).
    ignore_handshakes: usize,
}

const WELL_BEHAVED: Misbehaviour = Misbehaviour {
    garbage_before_replies: false,
    pid_and_open_loop_only: false,
    silent_after_samples: usize::MAX,
    wrong_ack_kind: false,
    reboot_after_samples: usize::MAX,
    ignore_handshakes: 0,
};

/// Runs the controller on `pty` on a thread until the runner closes its end; the type byte of
/// every frame it decodes is pushed to the returned list.
fn spawn_controller(pty: &Path, misbehaviour: Misbehaviour) -> Arc<Mutex<Vec<u8>>> {
    let seen = Arc::new(Mutex::new(Vec::new()));
    let seen_by_thread = Arc::clone(&seen);
    let port = OpenOptions::new().read(true).write(true).open(pty).unwrap();
    std::thread::spawn(move || {
        let mut input = port.try_clone().unwrap();
        let mut output = port;
        let mut session = ControllerSession::new();
        let mut decoder = FrameDecoder::new();
        let mut frame = [0u8; MAX_FRAME_BYTES];
        let mut buffer = [0u8; 512];
        let mut samples = 0usize;
        let mut handshakes = 0usize;
        loop {
            let n = match input.read(&mut buffer) {
                Ok(0) | Err(_) => return,
                Ok(n) => n,
            };
            for &byte in &buffer[..n] {
                let Some(result) = decoder.feed(byte) else {
                    continue;
                };
                if let Ok(message) = &result {
                    seen_by_thread.lock().unwrap().push(message.type_byte());
                }
                let reply = match &result {
                    Ok(Message::PlantSample(_)) => {
                        samples += 1;
                        if samples > misbehaviour.silent_after_samples {
                            continue;
                        }
                        if samples == misbehaviour.reboot_after_samples.saturating_add(1) {
                            session = ControllerSession::new();
                        }
                        session.handle(result.as_ref().unwrap(), || 0)
                    }
                    Ok(Message::Handshake(_)) if handshakes < misbehaviour.ignore_handshakes => {
                        handshakes += 1;
                        continue;
                    }
                    Ok(Message::Handshake(_)) if misbehaviour.wrong_ack_kind => {
                        Some(Message::HandshakeAck(HandshakeAck {
                            controller_kind: ControllerKind::OpenLoop,
                        }))
                    }
                    Ok(Message::Handshake(handshake))
                        if misbehaviour.pid_and_open_loop_only
                            && handshake.controller.kind() as u8 > 2 =>
                    {
                        Some(Message::Error(ErrorReport::new(
                            ErrorCode::UNKNOWN_CONTROLLER,
                            u32::from(handshake.controller.kind() as u8),
                        )))
                    }
                    Ok(message) => session.handle(message, || 0),
                    Err(error) => session.handle_decode_error(error),
                };
                let Some(reply) = reply else { continue };
                let mut bytes = Vec::new();
                if misbehaviour.garbage_before_replies {
                    // COBS-valid, 4 payload bytes whose CRC is wrong: a Crc decode error.
                    bytes.extend_from_slice(&[0x05, 0x20, 0x11, 0x22, 0x33, 0x00]);
                }
                let len = encode_frame(&reply, &mut frame).unwrap();
                bytes.extend_from_slice(&frame[..len]);
                if output
                    .write_all(&bytes)
                    .and_then(|_| output.flush())
                    .is_err()
                {
                    return;
                }
            }
        }
    });
    seen
}

fn summary(out: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(out.join("summary.json")).expect("summary.json");
    serde_json::from_str(&text).unwrap()
}

fn scenario_error(out: &Path) -> String {
    summary(out)["scenarios"][0]["error"]
        .as_str()
        .unwrap_or_default()
        .to_string()
}

/// A PID heave step at 1 kHz (the suite's gains).
fn pid_scenario(dir: &Path, duration_s: f64) -> PathBuf {
    let text = format!(
        "name: spec_pid\nduration_s: {duration_s}\ncontroller:\n  kind: pid\n  period_s: 0.001\n  \
                kp: 20000\n  ki: 200000\n  kd: 40\n  anti_windup: clamp\nreference:\n  add:\n    \
                - step: {{axis: z, amplitude: 0.01, at_s: 0.05}}\nbounds:\n  - leg_stroke: {{}}\n"
    );
    write_file(dir, "spec_pid.yaml", &text)
}

fn run_on(pty: &Path, out: &Path, extra: &[&str], scenario: &Path) -> std::process::Output {
    let target = format!("serial:{}", pty.display());
    let mut args = vec![
        "--quiet",
        "--target",
        &target,
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    args.push(scenario.to_str().unwrap());
    run(&args)
}

/// §5.4: a corrupted frame costs only itself. One garbage frame before every reply is counted
/// and dropped; the valid Command behind it is taken, nothing is retransmitted, and the run
/// records exactly what `sim` records.
#[test]
fn a_garbage_frame_before_every_reply_costs_only_itself() {
    let dir = scratch_dir("spec-garbage");
    let scenario = pid_scenario(&dir, 0.2);
    let (_socat, runner_pty, controller_pty) = pty_pair(&dir);
    spawn_controller(
        &controller_pty,
        Misbehaviour {
            garbage_before_replies: true,
            ..WELL_BEHAVED
        },
    );
    let out = dir.join("serial");
    let output = run_on(&runner_pty, &out, &[], &scenario);
    assert_eq!(
        output.status.code(),
        Some(0),
        "{}{}",
        stdout(&output),
        scenario_error(&out)
    );
    let serial = summary(&out);
    let timing = &serial["scenarios"][0]["timing"];
    assert_eq!(timing["retransmissions"], 0, "{timing}");

    let sim = dir.join("sim");
    run_passing(&sim, &scenario);
    let sim = summary(&sim);
    assert_eq!(
        serial["scenarios"][0]["metrics"], sim["scenarios"][0]["metrics"],
        "serial and sim differ"
    );
}

/// §5.2/§6: kinds 3–5 are optional. A controller declines one with Error 2 (detail = the kind),
/// and the runner says which kind is missing and where it runs, as a target error (exit 2).
#[test]
fn a_controller_that_declines_a_kind_is_reported_by_name() {
    let dir = scratch_dir("spec-decline");
    let (_socat, runner_pty, controller_pty) = pty_pair(&dir);
    spawn_controller(
        &controller_pty,
        Misbehaviour {
            pid_and_open_loop_only: true,
            ..WELL_BEHAVED
        },
    );
    let out = dir.join("out");
    let scenario = repo_root().join("scenarios/laws/heave_step_leg_pid_ff.yaml");
    let output = run_on(&runner_pty, &out, &[], &scenario);
    assert_eq!(output.status.code(), Some(2), "{}", stdout(&output));
    let error = scenario_error(&out);
    assert!(
        error.contains("does not implement controller kind 3 (leg_pid_ff)"),
        "{error}"
    );
    assert!(error.contains("optional (PROTOCOL.md §6)"), "{error}");
    assert_eq!(summary(&out)["scenarios"][0]["verdict"], "error");
}

/// §5.3: in real time a controller that stops answering fails the run once it has been silent
/// for the lockstep timeout, max(200 ms, 20 · period), instead of holding its last command to
/// the end.
#[test]
fn a_controller_that_stops_answering_in_real_time_fails_the_run() {
    let dir = scratch_dir("spec-silent-rt");
    let scenario = pid_scenario(&dir, 1.0);
    let (_socat, runner_pty, controller_pty) = pty_pair(&dir);
    spawn_controller(
        &controller_pty,
        Misbehaviour {
            silent_after_samples: 20,
            ..WELL_BEHAVED
        },
    );
    let out = dir.join("out");
    // A pty is not paced at the baud rate; --allow-overrun lets the 1 kHz period past the
    // wire check, which is not what this test is about.
    let output = run_on(
        &runner_pty,
        &out,
        &["--pacing", "realtime", "--allow-overrun"],
        &scenario,
    );
    assert_eq!(output.status.code(), Some(2), "{}", stdout(&output));
    let error = scenario_error(&out);
    assert!(
        error.contains("the controller stopped answering in real time: no Command for 200 ms"),
        "{error}"
    );
    // The time of the cut to the millisecond, not `0.21900000000000017`.
    let t = error
        .split("target error at t = ")
        .nth(1)
        .and_then(|rest| rest.split(" s:").next())
        .unwrap_or_default();
    assert!(
        t.len() == 5 && t.starts_with("0.") && t[2..].bytes().all(|b| b.is_ascii_digit()),
        "{error}"
    );
}

/// §5.4: every handshake attempt is Reset, then Handshake (each after a 0x00); a board that
/// ignores the first one is retried, and the run then goes on.
#[test]
fn each_handshake_attempt_is_reset_then_handshake() {
    let dir = scratch_dir("spec-attempts");
    let scenario = pid_scenario(&dir, 0.05);
    let (_socat, runner_pty, controller_pty) = pty_pair(&dir);
    let seen = spawn_controller(
        &controller_pty,
        Misbehaviour {
            ignore_handshakes: 1,
            ..WELL_BEHAVED
        },
    );
    let out = dir.join("out");
    let output = run_on(&runner_pty, &out, &[], &scenario);
    assert_eq!(output.status.code(), Some(0), "{}", scenario_error(&out));
    let seen = seen.lock().unwrap().clone();
    let (reset, handshake, sample) = (0x7f, 0x01, 0x10);
    assert_eq!(
        seen[..5],
        [reset, handshake, reset, handshake, sample],
        "{seen:x?}"
    );
    assert_eq!(seen[4..].len(), 51, "one sample per period: {seen:x?}");
    assert!(seen[4..].iter().all(|&t| t == sample), "{seen:x?}");
}

/// §5.4: a HandshakeAck of another kind fails the run at once, without a second attempt.
#[test]
fn an_ack_of_the_wrong_kind_fails_at_once() {
    let dir = scratch_dir("spec-wrong-ack");
    let scenario = pid_scenario(&dir, 0.05);
    let (_socat, runner_pty, controller_pty) = pty_pair(&dir);
    let seen = spawn_controller(
        &controller_pty,
        Misbehaviour {
            wrong_ack_kind: true,
            ..WELL_BEHAVED
        },
    );
    let out = dir.join("out");
    let output = run_on(&runner_pty, &out, &[], &scenario);
    assert_eq!(output.status.code(), Some(2));
    let error = scenario_error(&out);
    assert!(
        error.contains("acknowledged the handshake with controller kind"),
        "{error}"
    );
    assert_eq!(*seen.lock().unwrap(), [0x7f, 0x01], "one attempt only");
}

/// §5.4: Error 4 (the controller lost its session) in reply to a sample fails the run at once,
/// naming it, with no retransmission.
#[test]
fn error_4_mid_run_fails_at_once_without_retransmission() {
    let dir = scratch_dir("spec-error-4");
    let scenario = pid_scenario(&dir, 0.05);
    let (_socat, runner_pty, controller_pty) = pty_pair(&dir);
    let seen = spawn_controller(
        &controller_pty,
        Misbehaviour {
            reboot_after_samples: 10,
            ..WELL_BEHAVED
        },
    );
    let out = dir.join("out");
    let output = run_on(&runner_pty, &out, &[], &scenario);
    assert_eq!(output.status.code(), Some(2));
    let error = scenario_error(&out);
    assert!(
        error.contains("the controller answered sample 10 with error not_ready (detail 10)"),
        "{error}"
    );
    // Reset, Handshake, samples 0…10, and nothing sent again.
    let samples = seen.lock().unwrap().iter().filter(|&&t| t == 0x10).count();
    assert_eq!(samples, 11);
}

/// The link-fault layer models the same §5.4 recovery on `sim`: a Command corrupted on the way
/// is dropped and the plant waits out the timeout (200 ms at 1 kHz) before it retransmits, so
/// that sample's latency is the timeout.
#[test]
fn a_corrupted_command_costs_the_timeout_in_the_fault_model() {
    let dir = scratch_dir("spec-fault-corrupt");
    let text = "name: corrupt\nduration_s: 0.05\ncontroller: {kind: pid, period_s: 0.001, \
                kp: 20000, ki: 0, kd: 40}\nfaults:\n  link:\n    corrupt: {at_samples: [30], \
                bits: 2, direction: to_plant}\n";
    let scenario = write_file(&dir, "corrupt.yaml", text);
    let out = dir.join("out");
    let output = run(&[
        "--quiet",
        "--no-record",
        "--out",
        out.to_str().unwrap(),
        scenario.to_str().unwrap(),
    ]);
    assert_eq!(output.status.code(), Some(0), "{}", stdout(&output));
    let entry = &summary(&out)["scenarios"][0];
    assert_eq!(entry["faults"]["corrupted_frames"], 1, "{entry}");
    assert_eq!(entry["faults"]["retransmissions"], 1, "{entry}");
    assert_eq!(
        entry["timing"]["latency_s"]["max"], 0.2,
        "{}",
        entry["timing"]
    );
}
