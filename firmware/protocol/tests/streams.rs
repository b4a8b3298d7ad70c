//! Property tests: round trips, and streams with random corruption that must never panic and
//! must resynchronise.

use proptest::prelude::*;
use stewart_control::open_loop::{LegValues, OpenLoopConfig};
use stewart_control::pid::{AntiWindup, PidConfig, PidForm};
use stewart_control::ControllerConfig;
use stewart_protocol::quant::{self, I24_MAX, I24_MIN};
use stewart_protocol::{
    encode_frame, Command, DecodeError, ErrorCode, ErrorReport, FrameDecoder, Handshake,
    HandshakeAck, Message, Pacing, PlantPose, PlantSample, MAX_FRAME_BYTES,
};

fn i24() -> impl Strategy<Value = i32> {
    I24_MIN..=I24_MAX
}

fn finite() -> impl Strategy<Value = f32> {
    -1.0e6f32..1.0e6f32
}

fn controller() -> impl Strategy<Value = ControllerConfig> {
    prop_oneof![
        (
            finite(),
            finite(),
            finite(),
            1e-4f32..1.0,
            any::<bool>(),
            0u8..3
        )
            .prop_map(|(kp, ki, kd, period_s, algorithm1, windup)| {
                ControllerConfig::Pid(PidConfig {
                    form: if algorithm1 {
                        PidForm::Algorithm1
                    } else {
                        PidForm::Eq21
                    },
                    anti_windup: match windup {
                        0 => AntiWindup::Off,
                        1 => AntiWindup::Clamp,
                        _ => AntiWindup::BackCalculation {
                            gain: 1.0 / period_s,
                        },
                    },
                    ..PidConfig::new(kp, ki, kd, period_s)
                })
            }),
        prop::array::uniform6(finite()).prop_map(|v| ControllerConfig::OpenLoop(
            OpenLoopConfig::Constant {
                voltage_v: LegValues(v)
            }
        )),
    ]
}

fn message() -> impl Strategy<Value = Message> {
    prop_oneof![
        (
            any::<u16>(),
            any::<u32>(),
            prop::array::uniform6(i24()),
            prop::array::uniform6(i24())
        )
            .prop_map(|(sequence, time_us, measured_leg_um, reference_leg_um)| {
                Message::PlantSample(PlantSample {
                    sequence,
                    time_us,
                    measured_leg_um,
                    reference_leg_um,
                })
            }),
        (
            any::<u16>(),
            prop::array::uniform6(any::<i16>()),
            any::<u16>()
        )
            .prop_map(|(sequence, voltage_mv, compute_time_us)| {
                Message::Command(Command {
                    sequence,
                    voltage_mv,
                    compute_time_us,
                })
            }),
        (
            any::<u16>(),
            prop::array::uniform3(i24()),
            prop::array::uniform3(i24())
        )
            .prop_map(|(sequence, position_um, orientation_urad)| {
                Message::PlantPose(PlantPose {
                    sequence,
                    position_um,
                    orientation_urad,
                })
            }),
        (any::<u8>(), any::<u32>(), "[ -~]{0,64}").prop_map(|(code, detail, text)| {
            Message::Error(ErrorReport::with_text(
                ErrorCode(code),
                detail,
                format_args!("{text}"),
            ))
        }),
        (any::<u32>(), any::<bool>(), any::<bool>(), controller()).prop_map(
            |(period_us, real_time, pose_stream, controller)| {
                Message::Handshake(Handshake {
                    period_us,
                    pacing: if real_time {
                        Pacing::RealTime
                    } else {
                        Pacing::Lockstep
                    },
                    pose_stream,
                    controller,
                })
            }
        ),
        any::<bool>().prop_map(|pid| Message::HandshakeAck(HandshakeAck {
            controller_kind: if pid {
                stewart_control::ControllerKind::Pid
            } else {
                stewart_control::ControllerKind::OpenLoop
            }
        })),
        Just(Message::Reset),
    ]
}

fn encode(message: &Message) -> Vec<u8> {
    let mut out = [0u8; MAX_FRAME_BYTES];
    let len = encode_frame(message, &mut out).unwrap();
    out[..len].to_vec()
}

fn decode_all(bytes: &[u8]) -> Vec<Result<Message, DecodeError>> {
    let mut decoder = FrameDecoder::new();
    bytes.iter().filter_map(|&b| decoder.feed(b)).collect()
}

/// `needle` appears in `haystack` in order (other elements may come between).
fn is_subsequence(needle: &[Message], haystack: &[Message]) -> bool {
    let mut rest = haystack.iter();
    needle.iter().all(|m| rest.any(|h| h == m))
}

#[derive(Debug, Clone)]
enum Mutation {
    FlipBit { position: usize, bit: u8 },
    Delete { position: usize, len: usize },
    Insert { position: usize, garbage: Vec<u8> },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 0u8..8).prop_map(|(position, bit)| Mutation::FlipBit { position, bit }),
        (any::<usize>(), 1usize..80).prop_map(|(position, len)| Mutation::Delete { position, len }),
        (any::<usize>(), prop::collection::vec(any::<u8>(), 1..80))
            .prop_map(|(position, garbage)| Mutation::Insert { position, garbage }),
    ]
}

fn apply(bytes: &mut Vec<u8>, mutation: &Mutation) {
    if bytes.is_empty() {
        return;
    }
    match mutation {
        Mutation::FlipBit { position, bit } => {
            let p = position % bytes.len();
            bytes[p] ^= 1 << bit;
        }
        Mutation::Delete { position, len } => {
            let p = position % bytes.len();
            let end = (p + len).min(bytes.len());
            bytes.drain(p..end);
        }
        Mutation::Insert { position, garbage } => {
            let p = position % (bytes.len() + 1);
            bytes.splice(p..p, garbage.iter().copied());
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn every_message_round_trips(messages in prop::collection::vec(message(), 1..20)) {
        let stream: Vec<u8> = messages.iter().flat_map(encode).collect();
        let decoded = decode_all(&stream);
        let expected: Vec<_> = messages.into_iter().map(Ok).collect();
        prop_assert_eq!(decoded, expected);
    }

    /// Clean frames before a corrupted stretch and after the next 0x00 always decode; nothing
    /// panics in between.
    #[test]
    fn corrupted_streams_resynchronise(
        before in prop::collection::vec(message(), 0..5),
        damaged in prop::collection::vec(message(), 1..6),
        after in prop::collection::vec(message(), 1..5),
        mutations in prop::collection::vec(mutation(), 1..6),
    ) {
        let mut blob: Vec<u8> = damaged.iter().flat_map(encode).collect();
        for m in &mutations {
            apply(&mut blob, m);
        }
        let mut stream: Vec<u8> = before.iter().flat_map(encode).collect();
        stream.extend(&blob);
        stream.push(0);
        stream.extend(after.iter().flat_map(encode));
        let decoded = decode_all(&stream);
        let ok: Vec<Message> = decoded.iter().filter_map(|r| r.clone().ok()).collect();
        prop_assert!(ok.len() >= before.len() + after.len());
        prop_assert_eq!(&ok[..before.len()], &before[..]);
        prop_assert_eq!(&ok[ok.len() - after.len()..], &after[..]);
        let tail: Vec<_> = decoded[decoded.len() - after.len()..].to_vec();
        prop_assert_eq!(tail, after.into_iter().map(Ok).collect::<Vec<_>>());
    }

    /// One flipped bit costs at most the frame it hits and, if it hits that frame's delimiter,
    /// the next frame; every other frame decodes.
    #[test]
    fn a_bit_flip_costs_at_most_two_frames(
        messages in prop::collection::vec(message(), 2..8),
        position in any::<usize>(),
        bit in 0u8..8,
    ) {
        let frames: Vec<Vec<u8>> = messages.iter().map(encode).collect();
        let mut stream: Vec<u8> = frames.concat();
        let p = position % stream.len();
        stream[p] ^= 1 << bit;
        let mut start = 0;
        let hit = frames.iter().position(|f| { start += f.len(); p < start }).unwrap();
        let survivors: Vec<Message> = messages
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != hit && *i != hit + 1)
            .map(|(_, m)| m.clone())
            .collect();
        let ok: Vec<Message> = decode_all(&stream).into_iter().filter_map(Result::ok).collect();
        prop_assert!(is_subsequence(&survivors, &ok));
    }

    #[test]
    fn random_bytes_never_panic_and_a_later_frame_decodes(
        garbage in prop::collection::vec(any::<u8>(), 0..1500),
        message in message(),
    ) {
        let mut stream = garbage;
        stream.push(0);
        stream.extend(encode(&message));
        let decoded = decode_all(&stream);
        prop_assert_eq!(decoded.last().cloned(), Some(Ok(message)));
    }

    /// SI → wire → SI keeps lengths within half a micrometre and voltages within half a
    /// millivolt, and the controller's f32 view is a pure function of the wire integers.
    #[test]
    fn quantisation_is_bounded_and_deterministic(
        lengths in prop::array::uniform6(-8.0f64..8.0),
        voltages in prop::array::uniform6(-32.0f32..32.0),
        time_s in 0.0f64..4000.0,
    ) {
        let sample = PlantSample::from_si(3, time_s, &lengths, &lengths);
        let mut decoder = FrameDecoder::new();
        let decoded = encode(&Message::PlantSample(sample))
            .into_iter()
            .find_map(|b| decoder.feed(b))
            .unwrap()
            .unwrap();
        prop_assert_eq!(&decoded, &Message::PlantSample(sample));
        for (um, m) in sample.measured_leg_um.iter().zip(lengths) {
            prop_assert!((quant::m_from_um(*um) - m).abs() <= 0.5e-6 + 1e-12);
        }
        prop_assert!((quant::s_from_us(sample.time_us) - time_s).abs() <= 0.5e-6 + 1e-9);
        let input = sample.to_control_input(None);
        for (x, um) in input.measured_leg_m.iter().zip(sample.measured_leg_um) {
            prop_assert_eq!(x.to_bits(), (um as f32 / 1.0e6f32).to_bits());
        }
        let command = Command::from_voltages(3, &voltages, 5);
        for (v, mv) in voltages.iter().zip(command.voltage_mv) {
            prop_assert!((f64::from(*v) - quant::v_from_mv(mv)).abs() <= 0.5e-3 + 1e-9);
        }
    }
}
