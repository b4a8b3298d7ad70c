//! The shared test vectors (`test-vectors/frames.json`, written by the independent Python
//! implementation `test-vectors/make_vectors.py`): every message encodes to exactly the listed
//! bytes and the bytes decode back to the message, through the streaming decoder.

use serde_json::Value;
use stewart_control::{ControllerConfig, ControllerKind};
use stewart_protocol::{
    encode_frame, Command, ControllerSession, ErrorCode, ErrorReport, FrameDecoder, Handshake,
    HandshakeAck, Message, Pacing, PlantPose, PlantSample, MAX_FRAME_BYTES,
};

fn ints<const N: usize, T: TryFrom<i64>>(value: &Value) -> [T; N]
where
    T::Error: std::fmt::Debug,
{
    let list = value.as_array().expect("array");
    assert_eq!(list.len(), N);
    std::array::from_fn(|i| T::try_from(list[i].as_i64().expect("integer")).expect("in range"))
}

fn int<T: TryFrom<i64>>(value: &Value) -> T
where
    T::Error: std::fmt::Debug,
{
    T::try_from(value.as_i64().expect("integer")).expect("in range")
}

fn message_of(json: &Value) -> Message {
    match json["type"].as_str().expect("type") {
        "handshake" => Message::Handshake(Handshake {
            period_us: int(&json["period_us"]),
            pacing: match json["pacing"].as_str().unwrap() {
                "lockstep" => Pacing::Lockstep,
                "real_time" => Pacing::RealTime,
                other => panic!("pacing {other}"),
            },
            pose_stream: json["pose_stream"].as_bool().unwrap(),
            controller: serde_json::from_value::<ControllerConfig>(json["controller"].clone())
                .expect("controller configuration"),
        }),
        "handshake_ack" => Message::HandshakeAck(HandshakeAck {
            controller_kind: {
                let name = json["controller_kind"].as_str().unwrap();
                (0..=u8::MAX)
                    .filter_map(ControllerKind::from_wire)
                    .find(|kind| kind.name() == name)
                    .unwrap_or_else(|| panic!("kind {name}"))
            },
        }),
        "plant_sample" => Message::PlantSample(PlantSample {
            sequence: int(&json["sequence"]),
            time_us: int(&json["time_us"]),
            measured_leg_um: ints(&json["measured_leg_um"]),
            reference_leg_um: ints(&json["reference_leg_um"]),
        }),
        "plant_pose" => Message::PlantPose(PlantPose {
            sequence: int(&json["sequence"]),
            position_um: ints(&json["position_um"]),
            orientation_urad: ints(&json["orientation_urad"]),
        }),
        "command" => Message::Command(Command {
            sequence: int(&json["sequence"]),
            voltage_mv: ints(&json["voltage_mv"]),
            compute_time_us: int(&json["compute_time_us"]),
        }),
        "error" => Message::Error(ErrorReport::with_text(
            ErrorCode(int(&json["code"])),
            int(&json["detail"]),
            format_args!("{}", json["text"].as_str().unwrap()),
        )),
        "reset" => Message::Reset,
        other => panic!("unknown type {other}"),
    }
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn unhex(text: &str) -> Vec<u8> {
    (0..text.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&text[i..i + 2], 16).unwrap())
        .collect()
}

#[test]
fn every_vector_encodes_and_decodes_exactly() {
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/test-vectors/frames.json");
    let root: Value = serde_json::from_str(&std::fs::read_to_string(file).unwrap()).unwrap();
    assert_eq!(root["protocol_version"], 1);
    let vectors = root["vectors"].as_array().unwrap();
    assert!(vectors.len() >= 10);
    for vector in vectors {
        let name = vector["name"].as_str().unwrap();
        let message = message_of(&vector["message"]);
        let expected = unhex(vector["frame_hex"].as_str().unwrap());

        let mut out = [0u8; MAX_FRAME_BYTES];
        let len = encode_frame(&message, &mut out).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(hex(&out[..len]), hex(&expected), "{name}: encoded bytes");

        let mut decoder = FrameDecoder::new();
        let (last, body) = expected.split_last().unwrap();
        assert_eq!(*last, 0, "{name}: frame ends with the delimiter");
        assert!(
            body.iter().all(|&b| b != 0),
            "{name}: no zero inside a frame"
        );
        for &byte in body {
            assert_eq!(decoder.feed(byte), None, "{name}");
        }
        assert_eq!(
            decoder.feed(0),
            Some(Ok(message)),
            "{name}: decoded message"
        );
    }
}

fn vectors_file() -> Value {
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/test-vectors/frames.json");
    serde_json::from_str(&std::fs::read_to_string(file).unwrap()).unwrap()
}

/// PROTOCOL.md §2.5: each malformed frame is rejected with the decode error code that the order
/// of the checks gives, at its delimiter and not before.
#[test]
fn every_malformed_frame_gives_the_decode_error_of_the_check_order() {
    let root = vectors_file();
    let cases = root["decode_errors"].as_array().expect("decode_errors");
    assert!(cases.len() >= 20);
    for case in cases {
        let name = case["name"].as_str().unwrap();
        let wire = unhex(case["frame_hex"].as_str().unwrap());
        let (last, body) = wire.split_last().unwrap();
        assert_eq!(*last, 0, "{name}: ends with the delimiter");
        let mut decoder = FrameDecoder::new();
        for &byte in body {
            assert_eq!(
                decoder.feed(byte),
                None,
                "{name}: nothing before the delimiter"
            );
        }
        match decoder.feed(0) {
            Some(Err(error)) => assert_eq!(
                u64::from(error.code()),
                case["decode_error"].as_u64().unwrap(),
                "{name}: {error}"
            ),
            other => panic!("{name}: expected a decode error, got {other:?}"),
        }
    }
}

/// Whether a reply of the session is the one the vector expects: an ack by kind, a command by
/// sequence and voltages (the compute time depends on the clock), an error by code and detail
/// (and by text where the vector gives one: Error 3).
fn reply_matches(expected: &Value, reply: &Message) -> bool {
    match (expected["type"].as_str().unwrap(), reply) {
        ("handshake_ack", Message::HandshakeAck(ack)) => {
            expected["controller_kind"].as_str() == Some(ack.controller_kind.name())
        }
        ("command", Message::Command(command)) => {
            expected["sequence"].as_u64() == Some(u64::from(command.sequence))
                && ints::<6, i16>(&expected["voltage_mv"]) == command.voltage_mv
        }
        ("error", Message::Error(report)) => {
            expected["code"].as_u64() == Some(u64::from(report.code.0))
                && expected["detail"].as_u64() == Some(u64::from(report.detail))
                && expected["text"]
                    .as_str()
                    .is_none_or(|text| text == report.text())
        }
        _ => false,
    }
}

/// PROTOCOL.md §5.2 and §6: the independent Python model's replies (every state-machine cell,
/// PID commands computed in emulated binary32, schedule and step evaluation) are the session's.
#[test]
fn every_session_vector_gets_the_expected_replies() {
    let root = vectors_file();
    let sessions = root["sessions"].as_array().expect("sessions");
    assert!(sessions.len() >= 5);
    let mut commands = 0;
    for vector in sessions {
        let name = vector["name"].as_str().unwrap();
        let mut session = ControllerSession::new();
        let mut decoder = FrameDecoder::new();
        for (index, step) in vector["steps"].as_array().unwrap().iter().enumerate() {
            let what = step["what"].as_str().unwrap();
            let replies: Vec<Message> = unhex(step["send_hex"].as_str().unwrap())
                .into_iter()
                .filter_map(|byte| decoder.feed(byte))
                .filter_map(|decoded| match decoded {
                    Ok(message) => session.handle(&message, || 0),
                    Err(error) => session.handle_decode_error(&error),
                })
                .collect();
            let expected = step["expect"].as_array().unwrap();
            assert!(
                replies.len() == expected.len()
                    && expected
                        .iter()
                        .zip(&replies)
                        .all(|(e, r)| reply_matches(e, r)),
                "{name}, step {index} ({what}): expected {expected:?}, got {replies:?}"
            );
            commands += replies
                .iter()
                .filter(|reply| matches!(reply, Message::Command(_)))
                .count();
        }
    }
    assert!(commands >= 150, "{commands} commands compared");
}
