//! The controller-side state machine (PROTOCOL.md §5.2).

use stewart_control::pid::PidConfig;
use stewart_control::{AnyController, Controller, ControllerConfig, ControllerKind};
use stewart_protocol::{
    decode_frame_in_place, Command, ControllerSession, DecodeError, ErrorCode, Handshake,
    HandshakeAck, Message, Pacing, PlantPose, PlantSample,
};

fn pid() -> ControllerConfig {
    ControllerConfig::Pid(PidConfig::new(250.0, 40.0, 1.5, 0.005))
}

fn handshake(controller: ControllerConfig, pose_stream: bool) -> Message {
    Message::Handshake(Handshake {
        period_us: 5000,
        pacing: Pacing::Lockstep,
        pose_stream,
        controller,
    })
}

fn sample(sequence: u16) -> PlantSample {
    let y = 0.25 + f64::from(sequence) * 1e-4;
    PlantSample::from_si(sequence, f64::from(sequence) * 0.005, &[y; 6], &[0.26; 6])
}

fn clock() -> impl FnMut() -> u32 {
    let mut now_us = 1000u32;
    move || {
        now_us += 7;
        now_us
    }
}

fn error_code(reply: Option<Message>) -> (ErrorCode, u32) {
    match reply {
        Some(Message::Error(report)) => (report.code, report.detail),
        other => panic!("expected an error, got {other:?}"),
    }
}

#[test]
fn handshake_then_commands_equal_the_controller_run_directly() {
    let mut session = ControllerSession::new();
    assert_eq!(
        session.handle(&handshake(pid(), false), clock()),
        Some(Message::HandshakeAck(HandshakeAck {
            controller_kind: ControllerKind::Pid
        }))
    );
    assert!(session.is_running());
    assert_eq!(session.period_us(), Some(5000));
    let mut direct = AnyController::new(&pid()).unwrap();
    for k in 0..50 {
        let s = sample(k);
        let reply = session.handle(&Message::PlantSample(s), clock());
        let expected = Command::from_voltages(k, &direct.update(&s.to_control_input(None)), 7);
        assert_eq!(reply, Some(Message::Command(expected)));
    }
}

#[test]
fn samples_before_the_handshake_are_refused() {
    let mut session = ControllerSession::new();
    let reply = session.handle(&Message::PlantSample(sample(3)), clock());
    assert_eq!(error_code(reply), (ErrorCode::NOT_READY, 3));
}

#[test]
fn a_retransmitted_sample_gets_the_same_command_without_stepping_again() {
    let mut session = ControllerSession::new();
    session.handle(&handshake(pid(), false), clock());
    let mut direct = AnyController::new(&pid()).unwrap();
    for k in 0..3 {
        let s = sample(k);
        let first = session.handle(&Message::PlantSample(s), clock());
        let again = session.handle(&Message::PlantSample(s), clock());
        assert_eq!(first, again);
        let expected = Command::from_voltages(k, &direct.update(&s.to_control_input(None)), 7);
        assert_eq!(first, Some(Message::Command(expected)));
    }
    let stale = session.handle(&Message::PlantSample(sample(1)), clock());
    assert_eq!(error_code(stale), (ErrorCode::STALE_SEQUENCE, 1));
    // A gap is accepted: the law runs on the newer sample.
    assert!(matches!(
        session.handle(&Message::PlantSample(sample(9)), clock()),
        Some(Message::Command(Command { sequence: 9, .. }))
    ));
}

#[test]
fn reset_returns_to_awaiting_handshake_and_rehandshake_starts_fresh() {
    let mut session = ControllerSession::new();
    session.handle(&handshake(pid(), false), clock());
    let first = session.handle(&Message::PlantSample(sample(0)), clock());
    session.handle(&Message::PlantSample(sample(1)), clock());
    assert_eq!(session.handle(&Message::Reset, clock()), None);
    assert!(!session.is_running());
    assert_eq!(
        error_code(session.handle(&Message::PlantSample(sample(0)), clock())).0,
        ErrorCode::NOT_READY
    );
    session.handle(&handshake(pid(), false), clock());
    assert_eq!(
        session.handle(&Message::PlantSample(sample(0)), clock()),
        first
    );
}

#[test]
fn invalid_configurations_are_reported_with_the_field() {
    let mut session = ControllerSession::new();
    let bad = ControllerConfig::Pid(PidConfig::new(1.0, 1.0, 1.0, 0.0));
    match session.handle(&handshake(bad, false), clock()) {
        Some(Message::Error(report)) => {
            assert_eq!(report.code, ErrorCode::INVALID_CONFIG);
            assert!(report.text().contains("period_s"), "{}", report.text());
        }
        other => panic!("{other:?}"),
    }
    assert!(!session.is_running());
}

#[test]
fn decode_errors_are_reported_only_while_running() {
    let mut session = ControllerSession::new();
    let crc = DecodeError::Crc {
        received: 1,
        computed: 2,
    };
    assert_eq!(session.handle_decode_error(&crc), None);
    let version = DecodeError::UnsupportedVersion { received: 9 };
    assert_eq!(
        error_code(session.handle_decode_error(&version)),
        (ErrorCode::UNSUPPORTED_VERSION, 9)
    );
    session.handle(&handshake(pid(), false), clock());
    assert_eq!(
        error_code(session.handle_decode_error(&crc)),
        (ErrorCode::DECODE_FAILED, 4)
    );
    let unexpected = session.handle(
        &Message::Command(Command::from_voltages(0, &[0.0; 6], 0)),
        clock(),
    );
    assert_eq!(
        error_code(unexpected),
        (ErrorCode::UNEXPECTED_MESSAGE, 0x20)
    );
    // The garbage frame [0x05, 0x11] decodes to a COBS error, reported with its code.
    let error = decode_frame_in_place(&mut [0x05, 0x11]).unwrap_err();
    assert_eq!(
        error_code(session.handle_decode_error(&error)),
        (ErrorCode::DECODE_FAILED, 2)
    );
}

/// A law that needs the pose sees the `PlantPose` with the sample's sequence number.
#[test]
fn the_pose_stream_reaches_the_controller_input() {
    let pose = PlantPose::from_si(4, &[0.001, -0.002, 0.25, 0.01, -0.02, 0.03]);
    let input = sample(4).to_control_input(Some(&pose));
    let expected = [0.001f32, -0.002, 0.25, 0.01, -0.02, 0.03];
    let got = input.measured_pose.expect("pose");
    for (g, e) in got.iter().zip(expected) {
        assert!((g - e).abs() < 1e-6, "{got:?}");
    }
    let mut session = ControllerSession::new();
    session.handle(&handshake(pid(), true), clock());
    assert_eq!(session.handle(&Message::PlantPose(pose), clock()), None);
    assert!(matches!(
        session.handle(&Message::PlantSample(sample(4)), clock()),
        Some(Message::Command(Command { sequence: 4, .. }))
    ));
}

/// PROTOCOL.md §5.2: a new Handshake (valid or not) and a Reset clear the stored PlantPose. The
/// pose_pid law takes the pose from the stream when it has one, and otherwise from forward
/// kinematics of the legs, so a stale pose would change its command.
#[test]
fn a_new_handshake_or_a_reset_clears_the_stored_pose() {
    use stewart_control::pose_pid::PosePidConfig;
    let law = || ControllerConfig::PosePid(PosePidConfig::new(2000.0, 0.0, 0.0, 0.005));
    // Far from the pose the legs of sample(0) give (z = 0.25 m, level).
    let pose = PlantPose::from_si(0, &[0.01, -0.02, 0.26, 0.05, -0.04, 0.03]);
    let command = |session: &mut ControllerSession| match session
        .handle(&Message::PlantSample(sample(0)), clock())
    {
        Some(Message::Command(c)) => c.voltage_mv,
        other => panic!("no command: {other:?}"),
    };
    let mut fresh = ControllerSession::new();
    fresh.handle(&handshake(law(), true), clock());
    let without_pose = command(&mut fresh);
    let mut with_pose = ControllerSession::new();
    with_pose.handle(&handshake(law(), true), clock());
    with_pose.handle(&Message::PlantPose(pose), clock());
    assert_ne!(command(&mut with_pose), without_pose, "the pose matters");

    // Pose, then a new handshake: the pose is gone.
    let mut session = ControllerSession::new();
    session.handle(&handshake(law(), true), clock());
    session.handle(&Message::PlantPose(pose), clock());
    session.handle(&handshake(law(), true), clock());
    assert_eq!(command(&mut session), without_pose);
    // Pose, then an invalid handshake and a valid one.
    let mut bad = PidConfig::new(250.0, 40.0, 1.5, 0.005);
    bad.period_s = -1.0;
    let mut session = ControllerSession::new();
    session.handle(&handshake(law(), true), clock());
    session.handle(&Message::PlantPose(pose), clock());
    let (code, _) =
        error_code(session.handle(&handshake(ControllerConfig::Pid(bad), true), clock()));
    assert_eq!(code, ErrorCode::INVALID_CONFIG);
    session.handle(&handshake(law(), true), clock());
    assert_eq!(command(&mut session), without_pose);
    // Pose, then Reset and a handshake.
    let mut session = ControllerSession::new();
    session.handle(&handshake(law(), true), clock());
    session.handle(&Message::PlantPose(pose), clock());
    assert_eq!(session.handle(&Message::Reset, clock()), None);
    session.handle(&handshake(law(), true), clock());
    assert_eq!(command(&mut session), without_pose);
}
