//! The control laws beyond PID over the wire: handshake frames round-trip with their documented
//! sizes (PROTOCOL.md §6.3–6.5), the session builds them and answers like the law run directly,
//! truncated bodies and invalid values are typed errors.

use stewart_control::computed_torque::ComputedTorqueConfig;
use stewart_control::kinematics::{legs_and_jacobian, Geometry};
use stewart_control::leg_pid_ff::LegPidFfConfig;
use stewart_control::open_loop::LegValues;
use stewart_control::pid::{AntiWindup, DerivativeSource, PidConfig, PidForm};
use stewart_control::pose_pid::PosePidConfig;
use stewart_control::{AnyController, Controller, ControllerConfig, ControllerKind};
use stewart_protocol::{
    encode_frame, Command, ControllerSession, DecodeError, ErrorCode, FrameDecoder, Handshake,
    HandshakeAck, Message, Pacing, PlantPose, PlantSample, MAX_FRAME_BYTES,
};

fn pid() -> PidConfig {
    PidConfig {
        form: PidForm::Algorithm1,
        anti_windup: AntiWindup::BackCalculation { gain: 100.0 },
        derivative: DerivativeSource::Measurement,
        derivative_filter_tau_s: 0.0005,
        output_limit_v: 11.5,
        ..PidConfig::new(20000.0, 150000.0, 35.0, 0.001)
    }
}

/// Every new kind with non-default values in every field, and its body size in bytes.
fn laws() -> [(ControllerConfig, usize); 3] {
    let tilted_geometry = {
        let mut g = Geometry::circular(0.21, 0.11, 18.0, 24.0);
        g.platform_joints_m[3][2] = 0.004;
        g
    };
    [
        (
            ControllerConfig::LegPidFf(LegPidFfConfig {
                back_emf_v_s_per_m: 180.5,
                rate_filter_hz: 30.0,
                hold_v: LegValues([0.1, 0.2, 0.3, -0.1, -0.2, 0.05]),
                ..LegPidFfConfig::from_pid(&pid())
            }),
            63,
        ),
        (
            ControllerConfig::PosePid(PosePidConfig {
                pid: PidConfig {
                    kp: LegValues([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]),
                    ki: LegValues([7.0, 8.0, 9.0, 10.0, 11.0, 12.0]),
                    kd: LegValues([0.1, 0.2, 0.3, 0.4, 0.5, 0.6]),
                    form: PidForm::Algorithm1,
                    anti_windup: AntiWindup::Clamp,
                    derivative: DerivativeSource::Measurement,
                    derivative_filter_tau_s: 0.002,
                    output_limit_v: 10.0,
                    period_s: 0.002,
                },
                geometry: tilted_geometry,
            }),
            235,
        ),
        (
            ControllerConfig::ComputedTorque(ComputedTorqueConfig {
                payload_mass_kg: 7.5,
                platform_inertia_kg_m2: [0.03, 0.031, 0.06],
                gravity_m_s2: 9.81,
                rate_filter_hz: 40.0,
                geometry: tilted_geometry,
                ..ComputedTorqueConfig::from_pid(&pid())
            }),
            235,
        ),
    ]
}

fn handshake(controller: ControllerConfig, pose_stream: bool) -> Message {
    Message::Handshake(Handshake {
        period_us: 1000,
        pacing: Pacing::Lockstep,
        pose_stream,
        controller,
    })
}

fn decode_all(bytes: &[u8]) -> Vec<Result<Message, DecodeError>> {
    let mut decoder = FrameDecoder::new();
    bytes.iter().filter_map(|&b| decoder.feed(b)).collect()
}

#[test]
fn new_kinds_round_trip_through_a_handshake_frame_with_the_documented_sizes() {
    for (config, body_bytes) in laws() {
        let message = handshake(config.clone(), true);
        let mut frame = [0u8; MAX_FRAME_BYTES];
        let len = encode_frame(&message, &mut frame).unwrap();
        // Payload = 9 header bytes + body + 2 CRC; COBS adds 1 (< 254 bytes), plus the delimiter.
        assert_eq!(len, 9 + body_bytes + 2 + 1 + 1, "{:?}", config.kind());
        assert_eq!(decode_all(&frame[..len]), vec![Ok(message)]);
    }
}

#[test]
fn truncated_or_padded_bodies_are_config_errors() {
    for (config, body_bytes) in laws() {
        let mut body = [0u8; 400];
        let mut writer = stewart_control::codec::ConfigWriter::new(&mut body);
        config.encode_body(&mut writer).unwrap();
        assert_eq!(writer.len(), body_bytes);
        let documented = match config.kind() {
            ControllerKind::LegPidFf => stewart_control::leg_pid_ff::ENCODED_BYTES,
            ControllerKind::PosePid => stewart_control::pose_pid::ENCODED_BYTES,
            ControllerKind::ComputedTorque => stewart_control::computed_torque::ENCODED_BYTES,
            other => panic!("{other:?}"),
        };
        assert_eq!(documented, body_bytes);
        assert!(body_bytes <= stewart_control::MAX_CONFIG_BYTES);
        let kind = config.kind() as u8;
        assert_eq!(
            ControllerConfig::decode_body(kind, &body[..body_bytes]),
            Ok(config.clone())
        );
        assert!(ControllerConfig::decode_body(kind, &body[..body_bytes - 1]).is_err());
        assert!(ControllerConfig::decode_body(kind, &body[..body_bytes + 1]).is_err());
    }
}

/// The session builds each law from the handshake and answers every sample exactly as the law
/// run directly on the same decoded input (the pose law also with the pose stream).
#[test]
fn the_session_runs_each_new_law_like_the_law_itself() {
    let geometry = Geometry::default();
    for (config, _) in laws() {
        // Defaults for geometry so that the sample poses are reachable.
        let config = match config {
            ControllerConfig::PosePid(c) => {
                ControllerConfig::PosePid(PosePidConfig { geometry, ..c })
            }
            ControllerConfig::ComputedTorque(c) => {
                ControllerConfig::ComputedTorque(ComputedTorqueConfig { geometry, ..c })
            }
            other => other,
        };
        for pose_stream in [false, true] {
            let mut session = ControllerSession::new();
            let mut clock = || 0u32;
            assert_eq!(
                session.handle(&handshake(config.clone(), pose_stream), &mut clock),
                Some(Message::HandshakeAck(HandshakeAck {
                    controller_kind: config.kind()
                }))
            );
            let mut direct = AnyController::new(&config).unwrap();
            for k in 0..40u16 {
                let t = f64::from(k) * 0.001;
                let reference = [0.0, 0.0, 0.25 + 0.01 * t, 0.02 * t, 0.0, 0.0];
                let measured = [0.0, 0.0, 0.25, 0.0, 0.0, 0.0];
                let legs = |pose: &[f64; 6]| {
                    legs_and_jacobian(&geometry, &pose.map(|v| v as f32))
                        .0
                        .length_m
                        .map(f64::from)
                };
                let sample = PlantSample::from_si(k, t, &legs(&measured), &legs(&reference));
                let pose = PlantPose::from_si(k, &measured);
                if pose_stream {
                    assert_eq!(session.handle(&Message::PlantPose(pose), &mut clock), None);
                }
                let reply = session.handle(&Message::PlantSample(sample), &mut clock);
                let input = sample.to_control_input(pose_stream.then_some(&pose));
                let expected = Command::from_voltages(k, &direct.update(&input), 0);
                assert_eq!(
                    reply,
                    Some(Message::Command(expected)),
                    "{:?}",
                    config.kind()
                );
            }
        }
    }
}

#[test]
fn invalid_values_are_refused_with_the_field_name() {
    let too_fast_filter = ControllerConfig::ComputedTorque(ComputedTorqueConfig {
        rate_filter_hz: 500.0,
        ..ComputedTorqueConfig::from_pid(&PidConfig::new(1.0, 0.0, 0.0, 0.001))
    });
    let mut geometry = Geometry::default();
    geometry.base_joints_m[4] = geometry.base_joints_m[1];
    let coincident = ControllerConfig::PosePid(PosePidConfig {
        geometry,
        ..PosePidConfig::new(1.0, 0.0, 0.0, 0.001)
    });
    let negative_gain = ControllerConfig::LegPidFf(LegPidFfConfig {
        back_emf_v_s_per_m: -1.0,
        ..LegPidFfConfig::from_pid(&PidConfig::new(1.0, 0.0, 0.0, 0.001))
    });
    for (config, field) in [
        (too_fast_filter, "rate_filter_hz"),
        (coincident, "geometry.base_joints_m"),
        (negative_gain, "back_emf_v_s_per_m"),
    ] {
        let mut session = ControllerSession::new();
        match session.handle(&handshake(config, false), || 0) {
            Some(Message::Error(report)) => {
                assert_eq!(report.code, ErrorCode::INVALID_CONFIG);
                assert!(report.text().contains(field), "{}", report.text());
            }
            other => panic!("expected Error 3 for {field}, got {other:?}"),
        }
        assert!(!session.is_running());
    }
}

#[test]
fn kind_bytes_and_names_are_the_documented_ones() {
    for (byte, name) in [(3, "leg_pid_ff"), (4, "pose_pid"), (5, "computed_torque")] {
        let kind = ControllerKind::from_wire(byte).unwrap();
        assert_eq!(kind.name(), name);
        assert_eq!(kind as u8, byte);
    }
    assert_eq!(ControllerKind::from_wire(6), None);
}
