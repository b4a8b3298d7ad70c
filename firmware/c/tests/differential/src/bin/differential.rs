//! `stewart-c-differential <seed> <sessions> <out_dir>`: generates a random plant → controller
//! byte stream (handshakes with random PID / open-loop configurations, valid and invalid; samples
//! with random lengths; retransmissions, gaps, stale samples, poses, resets, corrupted frames,
//! garbage, unexpected messages) and runs it through the Rust reference (`FrameDecoder` +
//! `ControllerSession`, compute clock fixed at 0).
//!
//! Writes `<out_dir>/input.bin` (the bytes) and `<out_dir>/expected.txt` (one line per reply:
//! `ack <kind>`, `cmd <seq> <mV × 6> <compute µs>`, `err <code> <detail>`). The C test
//! `tests/test_differential.c` feeds the same bytes to the C decoder and session and must print
//! the very same lines: commands bit for bit, errors by code and detail (their texts are free).

use std::fs;
use std::path::PathBuf;
use std::process::ExitCode;

use stewart_protocol::stewart_control::open_loop::{
    Breakpoint, Interpolation, LegSchedule, LegValues, OpenLoopConfig,
};
use stewart_protocol::stewart_control::pid::{AntiWindup, DerivativeSource, PidConfig, PidForm};
use stewart_protocol::stewart_control::{ControllerConfig, LEG_COUNT};
use stewart_protocol::{
    encode_frame, ControllerSession, FrameDecoder, Handshake, Message, Pacing, PlantPose,
    PlantSample, MAX_FRAME_BYTES,
};

/// xorshift64*: deterministic, seedable, no dependencies.
struct Random(u64);

impl Random {
    fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn range(&mut self, low: f64, high: f64) -> f64 {
        low + (high - low) * self.unit()
    }

    fn below(&mut self, n: u64) -> u64 {
        self.next_u64() % n
    }

    fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
}

fn random_pid(rng: &mut Random) -> PidConfig {
    let period_s = [0.005, 0.006_666_7, 0.007_812_5, 0.01, 0.02][rng.below(5) as usize] as f32;
    let mut pid = PidConfig::new(
        rng.range(0.0, 2000.0) as f32,
        rng.range(0.0, 300.0) as f32,
        rng.range(0.0, 20.0) as f32,
        period_s,
    );
    pid.form = if rng.chance(0.5) {
        PidForm::Eq21
    } else {
        PidForm::Algorithm1
    };
    pid.derivative = if rng.chance(0.5) {
        DerivativeSource::Error
    } else {
        DerivativeSource::Measurement
    };
    pid.anti_windup = match rng.below(3) {
        0 => AntiWindup::Off,
        1 => AntiWindup::Clamp,
        _ => AntiWindup::BackCalculation {
            gain: rng.range(0.01, 1.0) as f32 / period_s,
        },
    };
    pid.derivative_filter_tau_s = if rng.chance(0.5) {
        0.0
    } else {
        rng.range(0.0, 0.02) as f32
    };
    pid.output_limit_v = rng.range(1.0, 24.0) as f32;
    if rng.chance(0.1) {
        // an invalid value: the controller must answer Error 3
        match rng.below(4) {
            0 => pid.period_s = 0.0,
            1 => pid.kp = f32::NAN,
            2 => pid.output_limit_v = -1.0,
            _ => pid.derivative_filter_tau_s = -0.5,
        }
    }
    pid
}

fn six(rng: &mut Random) -> LegValues {
    LegValues(std::array::from_fn(|_| rng.range(-12.0, 12.0) as f32))
}

fn random_open_loop(rng: &mut Random) -> OpenLoopConfig {
    match rng.below(3) {
        0 => OpenLoopConfig::Constant {
            voltage_v: six(rng),
        },
        1 => OpenLoopConfig::Step {
            time_s: rng.range(0.0, 0.5) as f32,
            before_v: six(rng),
            after_v: six(rng),
        },
        _ => {
            let legs = std::array::from_fn(|_| {
                let count = 1 + rng.below(8) as usize;
                let mut t_s = rng.range(-0.1, 0.1);
                let points: Vec<Breakpoint> = (0..count)
                    .map(|_| {
                        t_s += rng.range(0.001, 0.2);
                        Breakpoint {
                            t_s: t_s as f32,
                            voltage_v: rng.range(-12.0, 12.0) as f32,
                        }
                    })
                    .collect();
                LegSchedule::new(&points).unwrap_or_else(|| unreachable!("count ≤ 8"))
            });
            OpenLoopConfig::Schedule {
                interpolation: if rng.chance(0.5) {
                    Interpolation::Hold
                } else {
                    Interpolation::Linear
                },
                legs,
            }
        }
    }
}

fn random_sample(rng: &mut Random, sequence: u16, period_s: f64) -> PlantSample {
    let t_s = f64::from(sequence) * period_s;
    let reference: [f64; LEG_COUNT] = std::array::from_fn(|_| rng.range(0.2, 0.3));
    let measured: [f64; LEG_COUNT] = std::array::from_fn(|leg| {
        // mostly small tracking errors, sometimes large ones that saturate
        let spread = if rng.chance(0.1) { 0.1 } else { 0.002 };
        reference[leg] + rng.range(-spread, spread)
    });
    PlantSample::from_si(sequence, t_s, &measured, &reference)
}

/// Collects the plant's bytes and the Rust controller's replies to them.
struct Trace {
    input: Vec<u8>,
    expected: String,
    decoder: FrameDecoder,
    session: ControllerSession,
}

impl Trace {
    fn push_bytes(&mut self, bytes: &[u8]) {
        self.input.extend_from_slice(bytes);
        for &byte in bytes {
            let reply = match self.decoder.feed(byte) {
                Some(Ok(message)) => self.session.handle(&message, || 0),
                Some(Err(error)) => self.session.handle_decode_error(&error),
                None => None,
            };
            match reply {
                Some(Message::HandshakeAck(ack)) => {
                    self.expected
                        .push_str(&format!("ack {}\n", ack.controller_kind as u8));
                }
                Some(Message::Command(c)) => {
                    let mv: Vec<String> = c.voltage_mv.iter().map(|v| v.to_string()).collect();
                    self.expected.push_str(&format!(
                        "cmd {} {} {}\n",
                        c.sequence,
                        mv.join(" "),
                        c.compute_time_us
                    ));
                }
                Some(Message::Error(e)) => {
                    self.expected
                        .push_str(&format!("err {} {}\n", e.code.0, e.detail));
                }
                Some(other) => self.expected.push_str(&format!("other {other:?}\n")),
                None => {}
            }
        }
    }

    fn push(&mut self, message: &Message) {
        let mut frame = [0u8; MAX_FRAME_BYTES];
        let len = encode_frame(message, &mut frame)
            .unwrap_or_else(|e| unreachable!("generated messages encode: {e}"));
        self.push_bytes(&frame[..len]);
    }

    /// The frame of `message` with one payload bit flipped (a CRC or structure error).
    fn push_corrupted(&mut self, message: &Message, rng: &mut Random) {
        let mut frame = [0u8; MAX_FRAME_BYTES];
        let len = encode_frame(message, &mut frame)
            .unwrap_or_else(|e| unreachable!("generated messages encode: {e}"));
        let at = rng.below(len as u64 - 1) as usize;
        frame[at] ^= 1 << rng.below(8);
        self.push_bytes(&frame[..len]);
    }
}

fn run(seed: u64, sessions: u32) -> Trace {
    let mut rng = Random(seed | 1);
    let mut trace = Trace {
        input: Vec::new(),
        expected: String::new(),
        decoder: FrameDecoder::new(),
        session: ControllerSession::new(),
    };
    for _ in 0..sessions {
        let controller = if rng.chance(0.75) {
            ControllerConfig::Pid(random_pid(&mut rng))
        } else {
            ControllerConfig::OpenLoop(random_open_loop(&mut rng))
        };
        let period_us = [5000u32, 6667, 7813, 10000, 20000][rng.below(5) as usize];
        let period_s = f64::from(period_us) * 1e-6;
        let pose_stream = rng.chance(0.3);
        trace.push_bytes(&[0]);
        trace.push(&Message::Handshake(Handshake {
            period_us,
            pacing: if rng.chance(0.8) {
                Pacing::Lockstep
            } else {
                Pacing::RealTime
            },
            pose_stream,
            controller,
        }));
        let mut sequence = rng.below(65536) as u16;
        let mut last_sample = None;
        for _ in 0..(50 + rng.below(150)) {
            let event = rng.below(100);
            match event {
                0..=2 => {
                    if let Some(sample) = last_sample {
                        trace.push(&Message::PlantSample(sample)); // retransmission
                    }
                }
                3 => {
                    let stale = random_sample(&mut rng, sequence.wrapping_sub(5), period_s);
                    trace.push(&Message::PlantSample(stale));
                }
                4 => sequence = sequence.wrapping_add(1 + rng.below(5) as u16), // a gap
                5 => {
                    let sample = random_sample(&mut rng, sequence, period_s);
                    trace.push_corrupted(&Message::PlantSample(sample), &mut rng);
                }
                6 => {
                    let garbage: Vec<u8> =
                        (0..rng.below(60)).map(|_| rng.below(256) as u8).collect();
                    trace.push_bytes(&garbage);
                    trace.push_bytes(&[0]);
                }
                7 => trace.push(&Message::Command(stewart_protocol::Command {
                    sequence,
                    voltage_mv: [0; LEG_COUNT],
                    compute_time_us: 0,
                })),
                _ => {
                    if pose_stream {
                        let pose: [f64; 6] = std::array::from_fn(|_| rng.range(-0.5, 0.5));
                        trace.push(&Message::PlantPose(PlantPose::from_si(sequence, &pose)));
                    }
                    let sample = random_sample(&mut rng, sequence, period_s);
                    trace.push(&Message::PlantSample(sample));
                    last_sample = Some(sample);
                    sequence = sequence.wrapping_add(1);
                }
            }
        }
        if rng.chance(0.5) {
            trace.push(&Message::Reset);
            let sample = random_sample(&mut rng, sequence, period_s);
            trace.push(&Message::PlantSample(sample)); // not ready
        }
    }
    trace
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let parsed = match args.as_slice() {
        [_, seed, sessions, out] => seed
            .parse::<u64>()
            .ok()
            .zip(sessions.parse::<u32>().ok())
            .map(|(seed, sessions)| (seed, sessions, PathBuf::from(out))),
        _ => None,
    };
    let Some((seed, sessions, out)) = parsed else {
        eprintln!("usage: stewart-c-differential <seed> <sessions> <out_dir>");
        return ExitCode::from(2);
    };
    let trace = run(seed, sessions);
    let written = fs::create_dir_all(&out)
        .and_then(|()| fs::write(out.join("input.bin"), &trace.input))
        .and_then(|()| fs::write(out.join("expected.txt"), &trace.expected));
    if let Err(error) = written {
        eprintln!(
            "stewart-c-differential: cannot write into {}: {error}",
            out.display()
        );
        return ExitCode::from(2);
    }
    println!(
        "stewart-c-differential: seed {seed}, {sessions} sessions, {} input bytes, {} replies",
        trace.input.len(),
        trace.expected.lines().count()
    );
    ExitCode::SUCCESS
}
