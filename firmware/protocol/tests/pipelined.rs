//! The pipelined mode (PROTOCOL.md §13): frame layouts, the generated test vectors
//! (`test-vectors/pipelined.json`, regenerate with `UPDATE_VECTORS=1 cargo test -p
//! stewart-protocol --test pipelined`), the worked examples of PROTOCOL.md, and the controller
//! session on lost, corrupted, late and retransmitted samples.

use stewart_protocol::pipelined::{self, CompactCommand, CompactSample, PipelinedHandshake};
use stewart_protocol::stewart_control::{pid::PidConfig, ControllerConfig, ControllerKind};
use stewart_protocol::*;

fn frame(message: &Message) -> Vec<u8> {
    let mut out = [0u8; MAX_FRAME_BYTES];
    let len = encode_frame(message, &mut out).expect("encodes");
    out[..len].to_vec()
}

fn decode(bytes: &[u8]) -> Vec<Result<Message, DecodeError>> {
    let mut decoder = FrameDecoder::new();
    bytes.iter().filter_map(|&b| decoder.feed(b)).collect()
}

fn hex(bytes: &[u8]) -> String {
    bytes
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect::<Vec<_>>()
        .join(" ")
}

const ORIGIN_UM: i32 = 230_000;

fn handshake(pacing: Pacing, period_us: u32) -> Message {
    Message::PipelinedHandshake(PipelinedHandshake {
        base: Handshake {
            period_us,
            pacing,
            pose_stream: false,
            controller: ControllerConfig::Pid(PidConfig::new(20000.0, 200000.0, 40.0, 0.002)),
        },
        leg_origin_um: ORIGIN_UM,
    })
}

/// The named messages of the vectors file, in order.
fn named_messages() -> Vec<(&'static str, Message)> {
    let sample = PlantSample {
        sequence: 7,
        time_us: 14_000,
        measured_leg_um: [283_100, 283_101, 230_000, 350_000, 229_000, 400_000],
        reference_leg_um: [283_100, 293_100, 293_100, 293_100, 293_100, 293_100],
    };
    vec![
        ("pipelined_handshake_pid", handshake(Pacing::RealTime, 2000)),
        (
            "pipelined_ack_pid",
            Message::PipelinedAck(HandshakeAck {
                controller_kind: ControllerKind::Pid,
            }),
        ),
        (
            "compact_sample_seq_7",
            Message::CompactSample(CompactSample::from_sample(&sample, 7, ORIGIN_UM)),
        ),
        (
            "compact_sample_extremes",
            Message::CompactSample(CompactSample {
                sequence: 251,
                measured_offset_um: [0, 131_071, 1, 131_070, 65_536, 0],
                reference_offset_um: 131_071,
            }),
        ),
        (
            "compact_command_mixed",
            Message::CompactCommand(CompactCommand::from_voltages(
                7,
                &[1.0, -1.0, 0.5, 12.0, -12.0, 0.0],
                42,
            )),
        ),
        (
            "compact_command_saturated",
            Message::CompactCommand(CompactCommand::from_voltages(
                0,
                &[40.0, -40.0, 0.0005, -0.0005, 0.0, 0.0],
                1000,
            )),
        ),
    ]
}

/// Malformed compact frames and the decode error code each must give.
fn decode_error_frames() -> Vec<(&'static str, Vec<u8>, u32)> {
    let raw = |payload: &[u8]| {
        let mut body = payload.to_vec();
        body.extend_from_slice(&crc::crc16_ccitt_false(payload).to_le_bytes());
        let mut out = vec![0u8; body.len() + 2];
        let n = cobs::encode(&body, &mut out).unwrap();
        out.truncate(n);
        out.push(0);
        out
    };
    let mut sample = vec![0x12, 3];
    sample.extend_from_slice(&[0u8; 15]);
    let mut reserved = sample.clone();
    reserved[16] = 0x80;
    let mut sequence_252 = sample.clone();
    sequence_252[1] = 252;
    let mut corrupt = frame(&named_messages()[2].1);
    corrupt[5] ^= 0x04;
    vec![
        ("compact_sample_crc", corrupt, 4),
        ("compact_sample_short", raw(&sample[..16]), 6),
        ("compact_sample_reserved_bit", raw(&reserved), 8),
        ("compact_sample_sequence_252", raw(&sequence_252), 8),
        (
            "compact_command_long",
            raw(&[0x21, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]),
            6,
        ),
        (
            "pipelined_handshake_mode_2",
            {
                let good = frame(&named_messages()[0].1);
                let mut payload = good[..good.len() - 1].to_vec();
                let n = cobs::decode_in_place(&mut payload).unwrap();
                let mut body = payload[..n - 2].to_vec();
                body[8] = 2;
                raw(&body)
            },
            8,
        ),
    ]
}

/// The vectors file as the generator writes it.
fn vectors_json() -> String {
    let vectors: Vec<serde_json::Value> = named_messages()
        .iter()
        .map(|(name, message)| serde_json::json!({"name": name, "frame_hex": hex(&frame(message)).replace(' ', "")}))
        .collect();
    let errors: Vec<serde_json::Value> = decode_error_frames()
        .iter()
        .map(|(name, bytes, code)| serde_json::json!({"name": name, "frame_hex": hex(bytes).replace(' ', ""), "decode_error": code}))
        .collect();
    let session = session_trace();
    let mut text = serde_json::to_string_pretty(&serde_json::json!({
        "mode": "pipelined",
        "leg_origin_um": ORIGIN_UM,
        "vectors": vectors,
        "decode_errors": errors,
        "session": session,
    }))
    .unwrap();
    text.push('\n');
    text
}

/// A controller session fed a pipelined handshake and 30 compact samples of a closed loop on a
/// heave step, with one lost (never sent), one corrupted, one retransmitted and one stale:
/// frames in, frames out.
fn session_trace() -> Vec<serde_json::Value> {
    let mut session = ControllerSession::new();
    let mut decoder = FrameDecoder::new();
    let mut steps = Vec::new();
    let mut send = |bytes: Vec<u8>, what: String, steps: &mut Vec<serde_json::Value>| {
        let replies: Vec<String> = bytes
            .iter()
            .filter_map(|&b| decoder.feed(b))
            .filter_map(|r| match r {
                Ok(m) => session.handle(&m, || 0),
                Err(e) => session.handle_decode_error(&e),
            })
            .map(|reply| hex(&frame(&reply)).replace(' ', ""))
            .collect();
        steps.push(serde_json::json!({"send_hex": hex(&bytes).replace(' ', ""), "what": what, "expect_hex": replies}));
    };
    send(
        frame(&handshake(Pacing::Lockstep, 2000)),
        "handshake".into(),
        &mut steps,
    );
    for k in 0..30u64 {
        let t_s = k as f64 * 0.002;
        let reference = if k >= 10 { 0.2931 } else { 0.2831 };
        let measured: [f64; 6] =
            std::array::from_fn(|i| 0.2831 + 1e-4 * (k as f64 * 0.3 + i as f64).sin());
        let sample = PlantSample::from_si(k as u16, t_s, &measured, &[reference; 6]);
        let compact = CompactSample::from_sample(&sample, pipelined::sequence_of(k), ORIGIN_UM);
        let bytes = frame(&Message::CompactSample(compact));
        match k {
            12 => continue, // lost on the wire
            15 => {
                let mut bad = bytes.clone();
                bad[3] ^= 0x01;
                send(bad, format!("sample {k} corrupted"), &mut steps);
            }
            20 => {
                send(bytes.clone(), format!("sample {k}"), &mut steps);
                send(
                    bytes,
                    format!("sample {k} again (retransmission)"),
                    &mut steps,
                );
            }
            _ => send(bytes, format!("sample {k}"), &mut steps),
        }
        if k == 25 {
            let stale = CompactSample::from_sample(&sample, pipelined::sequence_of(24), ORIGIN_UM);
            send(
                frame(&Message::CompactSample(stale)),
                "sample 24 again, stale".into(),
                &mut steps,
            );
        }
    }
    steps
}

#[test]
fn the_vectors_file_is_what_the_generator_writes() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("test-vectors/pipelined.json");
    let generated = vectors_json();
    if std::env::var_os("UPDATE_VECTORS").is_some() {
        std::fs::write(&path, &generated).unwrap();
    }
    let stored = std::fs::read_to_string(&path).expect("test-vectors/pipelined.json");
    assert_eq!(stored, generated, "regenerate with UPDATE_VECTORS=1");
}

#[test]
fn the_worked_examples_of_protocol_md_are_the_generated_frames() {
    let doc = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("PROTOCOL.md"),
    )
    .unwrap();
    let missing: Vec<String> = named_messages()
        .iter()
        .map(|(name, message)| format!("{name}: {}", hex(&frame(message))))
        .filter(|line| !doc.contains(line.as_str()))
        .collect();
    assert!(
        missing.is_empty(),
        "PROTOCOL.md §13.8 lacks:\n{}",
        missing.join("\n")
    );
}

#[test]
fn every_compact_message_round_trips_and_has_the_stated_size() {
    for (name, message) in named_messages() {
        let bytes = frame(&message);
        assert_eq!(decode(&bytes), [Ok(message.clone())], "{name}");
        match message {
            Message::CompactSample(_) => assert_eq!(bytes.len(), 21, "{name}"),
            Message::CompactCommand(_) => assert_eq!(bytes.len(), 19, "{name}"),
            _ => {}
        }
    }
    for (name, bytes, code) in decode_error_frames() {
        let got = decode(&bytes);
        assert_eq!(got.len(), 1, "{name}");
        assert_eq!(got[0].as_ref().unwrap_err().code(), code, "{name}: {got:?}");
    }
}

#[test]
fn quantisation_saturates_the_legs_and_the_compute_time() {
    let Message::CompactSample(sample) = &named_messages()[2].1 else {
        panic!()
    };
    // 229 000 µm is below the origin, 400 000 µm above origin + 131 071: both saturate.
    assert_eq!(
        sample.measured_offset_um,
        [53_100, 53_101, 0, 120_000, 0, 131_071]
    );
    // Sequence 7 carries leg 7 mod 6 = 1's reference.
    assert_eq!(sample.reference_offset_um, 63_100);
    let Message::CompactCommand(command) = &named_messages()[5].1 else {
        panic!()
    };
    assert_eq!(command.voltage_mv, [32767, -32767, 1, -1, 0, 0]);
    assert_eq!(command.compute_time_us, 255);
}

/// The controller's answers in the session trace: a lost sample is a gap (accepted, the law runs
/// once on the next), a corrupted one gets Error 6 (detail 4 = CRC), a retransmission gets the
/// stored command byte for byte, a stale one Error 5.
#[test]
fn the_session_handles_lost_corrupted_repeated_and_stale_samples() {
    let steps = session_trace();
    let replies = |what: &str| -> Vec<Message> {
        let step = steps
            .iter()
            .find(|s| s["what"] == what)
            .unwrap_or_else(|| panic!("{what}"));
        step["expect_hex"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|h| {
                let text = h.as_str().unwrap();
                let bytes: Vec<u8> = (0..text.len())
                    .step_by(2)
                    .map(|i| u8::from_str_radix(&text[i..i + 2], 16).unwrap())
                    .collect();
                decode(&bytes).into_iter().map(Result::unwrap)
            })
            .collect()
    };
    assert!(matches!(
        replies("handshake")[..],
        [Message::PipelinedAck(_)]
    ));
    assert!(matches!(
        replies("sample 13")[..],
        [Message::CompactCommand(CompactCommand { sequence: 13, .. })]
    ));
    match &replies("sample 15 corrupted")[..] {
        [Message::Error(report)] => {
            assert_eq!((report.code, report.detail), (ErrorCode::DECODE_FAILED, 4))
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(
        replies("sample 20"),
        replies("sample 20 again (retransmission)")
    );
    match &replies("sample 24 again, stale")[..] {
        [Message::Error(report)] => {
            assert_eq!(
                (report.code, report.detail),
                (ErrorCode::STALE_SEQUENCE, 24)
            )
        }
        other => panic!("{other:?}"),
    }
}

/// The controller's inputs: legs at the origin plus the offsets, the reference of leg
/// `sequence mod 6` taken from each sample and held, the measured value for a leg whose
/// reference has not arrived, and the time `k · period` counted across the 252 wrap.
#[test]
fn the_controller_sees_held_references_and_the_counted_time() {
    // An open loop that reads nothing but time: voltage = t (a schedule 0 V at 0 s → 1 V at 1 s).
    let leg = r#"[{"t_s": 0, "voltage_v": 0}, {"t_s": 1000, "voltage_v": 1000}]"#;
    let schedule: ControllerConfig = serde_json::from_str(&format!(
        r#"{{"kind": "open_loop", "source": "schedule", "interpolation": "linear", "legs": [{leg}, {leg}, {leg}, {leg}, {leg}, {leg}]}}"#
    ))
    .expect("a schedule");
    let mut session = ControllerSession::new();
    let hs = Message::PipelinedHandshake(PipelinedHandshake {
        base: Handshake {
            period_us: 2000,
            pacing: Pacing::Lockstep,
            pose_stream: false,
            controller: schedule,
        },
        leg_origin_um: ORIGIN_UM,
    });
    assert!(matches!(
        session.handle(&hs, || 0),
        Some(Message::PipelinedAck(_))
    ));
    let mut last_mv = 0;
    for k in 0..600u64 {
        if k == 300 {
            continue; // a lost sample: the count still advances by two at 301
        }
        let sample = CompactSample {
            sequence: pipelined::sequence_of(k),
            measured_offset_um: [0; 6],
            reference_offset_um: 0,
        };
        let Some(Message::CompactCommand(c)) =
            session.handle(&Message::CompactSample(sample), || 0)
        else {
            panic!("sample {k}")
        };
        // t = k · 2 ms → k · 2 mV.
        assert_eq!(i64::from(c.voltage_mv[0]), (k * 2) as i64, "sample {k}");
        last_mv = c.voltage_mv[0];
    }
    assert_eq!(last_mv, 1198);
}
