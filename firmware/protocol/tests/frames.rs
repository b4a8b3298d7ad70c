//! Frame sizes from the spec, and every typed decode error from hand-built frames.

use stewart_control::pid::PidConfig;
use stewart_control::ControllerConfig;
use stewart_protocol::cobs;
use stewart_protocol::crc::crc16_ccitt_false;
use stewart_protocol::message::message_type;
use stewart_protocol::{
    encode_frame, Command, DecodeError, FrameDecoder, Handshake, Message, Pacing, PlantPose,
    PlantSample, MAX_FRAME_BYTES,
};

fn sample() -> PlantSample {
    PlantSample::from_si(7, 1.5, &[0.25, 0.26, 0.27, 0.28, 0.29, 0.30], &[0.3; 6])
}

fn encode(message: &Message) -> Vec<u8> {
    let mut out = [0u8; MAX_FRAME_BYTES];
    let len = encode_frame(message, &mut out).unwrap();
    out[..len].to_vec()
}

/// A frame around an arbitrary payload body: body ‖ CRC(body) LE, COBS, 0x00.
fn frame_of_body(body: &[u8]) -> Vec<u8> {
    let mut payload = body.to_vec();
    payload.extend_from_slice(&crc16_ccitt_false(body).to_le_bytes());
    let mut out = vec![0u8; cobs::max_encoded_len(payload.len()) + 1];
    let len = cobs::encode(&payload, &mut out).unwrap();
    out.truncate(len);
    out.push(0);
    out
}

fn decode_all(bytes: &[u8]) -> Vec<Result<Message, DecodeError>> {
    let mut decoder = FrameDecoder::new();
    bytes.iter().filter_map(|&b| decoder.feed(b)).collect()
}

fn pid_handshake() -> Message {
    Message::Handshake(Handshake {
        period_us: 6667,
        pacing: Pacing::Lockstep,
        pose_stream: false,
        controller: ControllerConfig::Pid(PidConfig::new(250.0, 40.0, 1.5, 0.006667)),
    })
}

#[test]
fn frame_sizes_match_the_budget() {
    // Payload = type + fields + CRC; COBS adds one byte (≤ 254), the delimiter one more.
    let sample_payload = 1 + 2 + 4 + 6 * 3 + 6 * 3 + 2;
    let command_payload = 1 + 2 + 6 * 2 + 2 + 2;
    assert_eq!(
        encode(&Message::PlantSample(sample())).len(),
        sample_payload + 2
    );
    assert_eq!(sample_payload + 2, 47);
    let command = Command::from_voltages(7, &[1.0; 6], 12);
    assert_eq!(
        encode(&Message::Command(command)).len(),
        command_payload + 2
    );
    assert_eq!(command_payload + 2, 21);
    let pose = PlantPose::from_si(7, &[0.0, 0.0, 0.25, 0.1, 0.0, 0.0]);
    assert_eq!(encode(&Message::PlantPose(pose)).len(), 25);
    assert_eq!(encode(&pid_handshake()).len(), 9 + 31 + 2 + 2);
    // 68 bytes × 10 bit times at 115200 baud: the lockstep loop rate bound.
    let rate_hz = 115_200.0 / (10.0 * (47.0 + 21.0));
    assert!((169.0..169.5).contains(&rate_hz), "{rate_hz} Hz");
}

#[test]
fn crc_mismatch_is_reported() {
    let mut body = vec![message_type::PLANT_SAMPLE];
    body.extend_from_slice(&[1; 42]);
    let mut frame = frame_of_body(&body);
    frame[5] ^= 0x04; // a data byte, never a COBS code byte here (no zeros in the body)
    assert!(matches!(
        decode_all(&frame)[..],
        [Err(DecodeError::Crc { .. })]
    ));
}

#[test]
fn unknown_type_bad_length_and_too_short_are_reported() {
    assert_eq!(
        decode_all(&frame_of_body(&[0x55, 1, 2])),
        [Err(DecodeError::UnknownType(0x55))]
    );
    let mut short_sample = vec![message_type::PLANT_SAMPLE];
    short_sample.extend_from_slice(&[1; 41]);
    assert_eq!(
        decode_all(&frame_of_body(&short_sample)),
        [Err(DecodeError::BadLength {
            message_type: 0x10,
            actual: 44
        })]
    );
    assert_eq!(
        decode_all(&frame_of_body(&[message_type::RESET, 0])),
        [Err(DecodeError::BadLength {
            message_type: 0x7F,
            actual: 4
        })]
    );
    // A payload of two bytes cannot hold a type byte and a CRC.
    assert_eq!(
        decode_all(&[0x03, 0x10, 0x01, 0x00]),
        [Err(DecodeError::TooShort { len: 2 })]
    );
    assert_eq!(decode_all(&[0x05, 0x11, 0x00]), [Err(DecodeError::Cobs)]);
}

#[test]
fn unknown_versions_fields_and_controllers_are_typed_errors() {
    let good = encode(&pid_handshake());
    let mut payload = good[..good.len() - 1].to_vec();
    let len = cobs::decode_in_place(&mut payload).unwrap();
    let body = &payload[..len - 2];
    let with = |offset: usize, value: u8| {
        let mut changed = body.to_vec();
        changed[offset] = value;
        decode_all(&frame_of_body(&changed))
    };
    assert_eq!(
        with(1, 3),
        [Err(DecodeError::UnsupportedVersion { received: 3 })]
    );
    assert_eq!(
        with(2, 0x80),
        [Err(DecodeError::BadField {
            field: "flags",
            value: 0x80
        })]
    );
    assert_eq!(
        with(3, 7),
        [Err(DecodeError::BadField {
            field: "pacing",
            value: 7
        })]
    );
    assert_eq!(with(8, 9), [Err(DecodeError::UnknownController(9))]);
    assert!(matches!(with(8 + 25, 5)[..], [Err(DecodeError::Config(_))]));
    // A configuration body one byte short.
    assert!(matches!(
        decode_all(&frame_of_body(&body[..body.len() - 1]))[..],
        [Err(DecodeError::Config(_))]
    ));
    assert_eq!(decode_all(&frame_of_body(body)), [Ok(pid_handshake())]);
}

#[test]
fn oversized_garbage_is_dropped_and_the_next_frame_decodes() {
    let mut stream = vec![0x42u8; 2000];
    stream.push(0);
    stream.extend(encode(&Message::PlantSample(sample())));
    assert_eq!(
        decode_all(&stream),
        [
            Err(DecodeError::Oversized),
            Ok(Message::PlantSample(sample()))
        ]
    );
}

#[test]
fn repeated_delimiters_are_ignored() {
    let mut stream = vec![0u8; 5];
    stream.extend(encode(&Message::Reset));
    stream.extend([0, 0, 0]);
    assert_eq!(decode_all(&stream), [Ok(Message::Reset)]);
}

#[test]
fn error_text_must_be_utf8() {
    let mut body = vec![message_type::ERROR, 3, 0, 0, 0, 0];
    body.extend_from_slice(&[0xFF, 0xFE]);
    assert!(matches!(
        decode_all(&frame_of_body(&body))[..],
        [Err(DecodeError::BadLength { .. })]
    ));
}

#[test]
fn out_of_range_lengths_are_refused_by_the_encoder() {
    let mut bad = sample();
    bad.measured_leg_um[2] = 1 << 23;
    let mut out = [0u8; MAX_FRAME_BYTES];
    assert!(encode_frame(&Message::PlantSample(bad), &mut out).is_err());
    assert!(encode_frame(&Message::PlantSample(sample()), &mut out[..46]).is_err());
}
