//! The shared test vectors (`test-vectors/frames.json`, written by the independent Python
//! implementation `test-vectors/make_vectors.py`): every message encodes to exactly the listed
//! bytes and the bytes decode back to the message, through the streaming decoder.

use serde_json::Value;
use stewart_control::{ControllerConfig, ControllerKind};
use stewart_protocol::{
    encode_frame, Command, ErrorCode, ErrorReport, FrameDecoder, Handshake, HandshakeAck, Message,
    Pacing, PlantPose, PlantSample, MAX_FRAME_BYTES,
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
            controller_kind: match json["controller_kind"].as_str().unwrap() {
                "pid" => ControllerKind::Pid,
                "open_loop" => ControllerKind::OpenLoop,
                other => panic!("kind {other}"),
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
