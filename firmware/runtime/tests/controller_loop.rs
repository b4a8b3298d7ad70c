//! The controller loop on the host, with a fake UART, microsecond clock and tick source: what the
//! firmwares do in QEMU and on the board, checked against the protocol session run directly
//! (lockstep) and against the pacing rules of PROTOCOL.md §5.3 (real time).

use std::cell::Cell;
use std::collections::VecDeque;

use stewart_protocol::stewart_control::pid::PidConfig;
use stewart_protocol::stewart_control::ControllerConfig;
use stewart_protocol::{
    encode_frame, CompactSample, ControllerSession, ErrorCode, FrameDecoder, Handshake, Message,
    Pacing, PipelinedHandshake, PlantSample, MAX_FRAME_BYTES,
};
use stewart_runtime::{
    ByteUart, ControllerLoop, EventLog, LoopEvent, MicrosClock, PeriodOutOfRange, TickSource,
    SPIN_BEFORE_SLEEP_US,
};

/// Microseconds each clock reading advances the fake clock: the compute time the loop measures
/// around one control-law update (two readings) is exactly this.
const CLOCK_STEP_PER_READING_US: u32 = 7;
/// The fake tick source counts periods up to this long (SysTick at 20 MHz: 2²⁴ cycles).
const MAX_TICK_PERIOD_US: u32 = 838_860;
const PERIOD_US: u32 = 10_000;

/// A clock that the test moves, and that moves by a fixed step at every reading.
struct FakeClock {
    now_us: Cell<u32>,
    step_per_reading_us: u32,
    /// `Some((period, start))` while ticking.
    ticking: Option<(u32, u32)>,
}

impl FakeClock {
    fn new(step_per_reading_us: u32) -> Self {
        FakeClock {
            now_us: Cell::new(1_000_000),
            step_per_reading_us,
            ticking: None,
        }
    }

    fn advance_us(&self, us: u32) {
        self.now_us.set(self.now_us.get().wrapping_add(us));
    }
}

impl MicrosClock for FakeClock {
    fn now_us(&self) -> u32 {
        let now_us = self.now_us.get();
        self.advance_us(self.step_per_reading_us);
        now_us
    }
}

impl TickSource for FakeClock {
    fn start_ticking(&mut self, period_us: u32) -> Result<(), PeriodOutOfRange> {
        if period_us == 0 || period_us > MAX_TICK_PERIOD_US {
            return Err(PeriodOutOfRange {
                period_us,
                max_period_us: MAX_TICK_PERIOD_US,
            });
        }
        self.ticking = Some((period_us, self.now_us.get()));
        Ok(())
    }

    fn stop_ticking(&mut self) {
        self.ticking = None;
    }

    fn ticks(&self) -> u32 {
        match self.ticking {
            Some((period_us, start_us)) => self.now_us.get().wrapping_sub(start_us) / period_us,
            None => 0,
        }
    }
}

/// Bytes the plant sent and not yet read, bytes the loop sent, and how often it slept.
#[derive(Default)]
struct FakeUart {
    incoming: VecDeque<u8>,
    sent: Vec<u8>,
    sleeps: u32,
}

impl ByteUart for FakeUart {
    fn read_byte(&mut self) -> Option<u8> {
        self.incoming.pop_front()
    }

    fn write_all(&mut self, bytes: &[u8]) {
        self.sent.extend_from_slice(bytes);
    }

    fn sleep_until_activity(&mut self) {
        self.sleeps += 1;
    }
}

#[derive(Default)]
struct RecordedEvents(Vec<LoopEvent>);

impl EventLog for RecordedEvents {
    fn record(&mut self, event: LoopEvent) {
        self.0.push(event);
    }
}

/// The loop with its fakes, driven as the plant drives a board.
struct Bench {
    controller_loop: ControllerLoop,
    uart: FakeUart,
    clock: FakeClock,
    events: RecordedEvents,
    reply_decoder: FrameDecoder,
}

impl Bench {
    fn new(step_per_reading_us: u32) -> Self {
        let mut clock = FakeClock::new(step_per_reading_us);
        Bench {
            controller_loop: ControllerLoop::new(&mut clock),
            uart: FakeUart::default(),
            clock,
            events: RecordedEvents::default(),
            reply_decoder: FrameDecoder::new(),
        }
    }

    fn poll(&mut self) {
        self.controller_loop
            .poll(&mut self.uart, &mut self.clock, &mut self.events);
    }

    /// Sends the bytes, lets the loop handle them, and returns the replies it sent.
    fn exchange_bytes(&mut self, bytes: &[u8]) -> Vec<Message> {
        self.uart.incoming.extend(bytes);
        self.poll();
        let sent = std::mem::take(&mut self.uart.sent);
        sent.iter()
            .filter_map(|&byte| self.reply_decoder.feed(byte))
            .map(|reply| reply.expect("the loop sends only valid frames"))
            .collect()
    }

    fn exchange(&mut self, message: &Message) -> Vec<Message> {
        self.exchange_bytes(&frame(message))
    }

    fn stalls(&self) -> Vec<LoopEvent> {
        let stalls = self.events.0.iter();
        stalls
            .filter(|event| matches!(event, LoopEvent::Stall { .. }))
            .copied()
            .collect()
    }
}

fn frame(message: &Message) -> Vec<u8> {
    let mut bytes = [0u8; MAX_FRAME_BYTES];
    let len = encode_frame(message, &mut bytes).expect("test messages encode");
    bytes[..len].to_vec()
}

fn handshake(pacing: Pacing, period_us: u32) -> Message {
    let mut pid = PidConfig::new(250.0, 40.0, 1.5, period_us as f32 * 1e-6);
    pid.output_limit_v = 12.0;
    Message::Handshake(Handshake {
        period_us,
        pacing,
        pose_stream: false,
        controller: ControllerConfig::Pid(pid),
    })
}

/// Sample k of a slow approach to the reference, different on every leg.
fn sample(k: u16) -> Message {
    let t = f64::from(k) * 0.01;
    let measured_m: [f64; 6] = std::array::from_fn(|leg| 0.24 + 0.001 * leg as f64 + 0.004 * t);
    let reference_m = [0.25; 6];
    Message::PlantSample(PlantSample::from_si(
        k,
        f64::from(k) * f64::from(PERIOD_US) * 1e-6,
        &measured_m,
        &reference_m,
    ))
}

#[test]
fn lockstep_answers_each_sample_with_the_command_the_session_computes() {
    let mut bench = Bench::new(CLOCK_STEP_PER_READING_US);
    let mut reference = ControllerSession::new();
    let mut reference_clock_us = 0u32;
    let mut reference_clock = || {
        reference_clock_us += CLOCK_STEP_PER_READING_US;
        reference_clock_us
    };

    let opening = handshake(Pacing::Lockstep, PERIOD_US);
    let expected_ack = reference.handle(&opening, &mut reference_clock);
    assert!(matches!(expected_ack, Some(Message::HandshakeAck(_))));
    assert_eq!(bench.exchange(&opening), Vec::from_iter(expected_ack));

    for k in 0..40 {
        let expected = reference.handle(&sample(k), &mut reference_clock);
        let Some(Message::Command(expected_command)) = expected else {
            panic!("the session answers sample {k} with a command, not {expected:?}");
        };
        assert_eq!(
            expected_command.compute_time_us,
            CLOCK_STEP_PER_READING_US as u16
        );
        assert_eq!(
            bench.exchange(&sample(k)),
            [Message::Command(expected_command)],
            "sample {k}"
        );
    }
    assert!(
        bench.stalls().is_empty(),
        "lockstep never counts a stall: {:?}",
        bench.events.0
    );
}

#[test]
fn a_frame_split_across_polls_is_answered_once_complete() {
    let mut bench = Bench::new(0);
    let opening = frame(&handshake(Pacing::Lockstep, PERIOD_US));
    let (head, tail) = opening.split_at(opening.len() / 2);
    assert_eq!(bench.exchange_bytes(head), []);
    let replies = bench.exchange_bytes(tail);
    assert!(
        matches!(replies.as_slice(), [Message::HandshakeAck(_)]),
        "{replies:?}"
    );
}

/// Sample k in the pipelined mode (PROTOCOL.md §13.3): legs a few mm above the origin.
fn compact_sample(k: u8) -> Message {
    Message::CompactSample(CompactSample {
        sequence: k,
        measured_offset_um: std::array::from_fn(|leg| 10_000 + 100 * leg as u32 + u32::from(k)),
        reference_offset_um: 20_000,
    })
}

/// The protocol a real-time session speaks: lockstep v1 messages or the pipelined mode's
/// (PROTOCOL.md §13).
#[derive(Debug, Clone, Copy)]
enum Protocol {
    V1,
    Pipelined,
}

impl Protocol {
    /// The opening of a real-time session at `PERIOD_US`.
    fn handshake(self) -> Message {
        let v1 = handshake(Pacing::RealTime, PERIOD_US);
        match (self, v1) {
            (Protocol::V1, v1) => v1,
            (Protocol::Pipelined, Message::Handshake(base)) => {
                Message::PipelinedHandshake(PipelinedHandshake {
                    base,
                    leg_origin_um: 230_000,
                })
            }
            (Protocol::Pipelined, _) => unreachable!("handshake() builds a version-1 handshake"),
        }
    }

    fn sample(self, k: u8) -> Message {
        match self {
            Protocol::V1 => sample(u16::from(k)),
            Protocol::Pipelined => compact_sample(k),
        }
    }

    /// Whether `replies` is the acknowledgement of [`Protocol::handshake`] alone.
    fn acknowledged(self, replies: &[Message]) -> bool {
        match self {
            Protocol::V1 => matches!(replies, [Message::HandshakeAck(_)]),
            Protocol::Pipelined => matches!(replies, [Message::PipelinedAck(_)]),
        }
    }

    /// Whether `replies` is one command of this protocol.
    fn commanded(self, replies: &[Message]) -> bool {
        match self {
            Protocol::V1 => matches!(replies, [Message::Command(_)]),
            Protocol::Pipelined => matches!(replies, [Message::CompactCommand(_)]),
        }
    }
}

/// Real time in `protocol`: fewer than two whole periods without a sample is no stall, two are
/// one stall however long the silence lasts, and the next silence after the plant resumes is the
/// session's second.
fn two_silent_periods_are_one_stall(protocol: Protocol) {
    let mut bench = Bench::new(0);
    let replies = bench.exchange(&protocol.handshake());
    assert!(protocol.acknowledged(&replies), "{protocol:?}: {replies:?}");
    assert!(bench.events.0.contains(&LoopEvent::HandshakeAccepted {
        period_us: PERIOD_US,
        pacing: Pacing::RealTime,
    }));

    // On time: a sample every period, no stall.
    for k in 0..5 {
        let replies = bench.exchange(&protocol.sample(k));
        assert!(protocol.commanded(&replies), "{protocol:?}: {replies:?}");
        bench.clock.advance_us(PERIOD_US);
        bench.poll();
    }
    assert_eq!(bench.stalls(), [], "{protocol:?}");

    // One and a half periods late: still no stall (fewer than two whole periods of silence).
    bench.clock.advance_us(PERIOD_US / 2);
    bench.poll();
    assert_eq!(bench.stalls(), [], "{protocol:?}");

    // Two whole periods since the last sample: one stall, counted once however long it lasts.
    bench.clock.advance_us(PERIOD_US / 2);
    bench.poll();
    bench.clock.advance_us(5 * PERIOD_US);
    bench.poll();
    assert_eq!(
        bench.stalls(),
        [LoopEvent::Stall {
            silent_periods: 2,
            stalls: 1
        }],
        "{protocol:?}"
    );

    // The plant resumes; the next silence is the second stall of the session.
    let replies = bench.exchange(&protocol.sample(5));
    assert!(protocol.commanded(&replies), "{protocol:?}: {replies:?}");
    bench.clock.advance_us(3 * PERIOD_US);
    bench.poll();
    assert_eq!(
        bench.stalls()[1..],
        [LoopEvent::Stall {
            silent_periods: 3,
            stalls: 2
        }],
        "{protocol:?}"
    );
}

#[test]
fn real_time_counts_two_silent_periods_as_one_stall() {
    two_silent_periods_are_one_stall(Protocol::V1);
}

#[test]
fn a_pipelined_real_time_handshake_paces_the_loop_and_counts_stalls() {
    two_silent_periods_are_one_stall(Protocol::Pipelined);
}

#[test]
fn a_new_handshake_or_a_reset_stops_counting_stalls() {
    let mut bench = Bench::new(0);
    bench.exchange(&handshake(Pacing::RealTime, PERIOD_US));
    bench.exchange(&sample(0));
    bench.exchange(&Message::Reset);
    assert!(bench.clock.ticking.is_none(), "a reset stops the ticks");
    bench.clock.advance_us(10 * PERIOD_US);
    bench.poll();
    assert_eq!(bench.stalls(), []);

    // Lockstep after real time: no pacing, so no stall whatever the silence.
    bench.exchange(&handshake(Pacing::RealTime, PERIOD_US));
    bench.exchange(&handshake(Pacing::Lockstep, PERIOD_US));
    assert!(bench.clock.ticking.is_none());
    bench.clock.advance_us(10 * PERIOD_US);
    bench.poll();
    assert_eq!(bench.stalls(), []);
}

#[test]
fn a_real_time_period_beyond_the_tick_source_is_refused_with_invalid_config() {
    let mut bench = Bench::new(0);
    let too_long_us = MAX_TICK_PERIOD_US + 1;
    let replies = bench.exchange(&handshake(Pacing::RealTime, too_long_us));
    let [Message::Error(report)] = replies.as_slice() else {
        panic!("expected one error, got {replies:?}");
    };
    assert_eq!(report.code, ErrorCode::INVALID_CONFIG);
    assert_eq!(report.detail, too_long_us);
    assert!(
        report.text().starts_with("`period_us`") && report.text().contains("838860"),
        "the text names the field and the limit: {:?}",
        report.text()
    );
    assert!(bench
        .events
        .0
        .contains(&LoopEvent::PeriodRefused(PeriodOutOfRange {
            period_us: too_long_us,
            max_period_us: MAX_TICK_PERIOD_US,
        })));
    // Refused means not running: a sample is not ready.
    let replies = bench.exchange(&sample(0));
    assert!(
        matches!(replies.as_slice(), [Message::Error(r)] if r.code == ErrorCode::NOT_READY),
        "{replies:?}"
    );
    // The same period in lockstep is not paced by the board, so it is accepted.
    let replies = bench.exchange(&handshake(Pacing::Lockstep, too_long_us));
    assert!(
        matches!(replies.as_slice(), [Message::HandshakeAck(_)]),
        "{replies:?}"
    );
}

#[test]
fn after_a_reset_samples_are_not_ready_until_the_next_handshake() {
    let mut bench = Bench::new(0);
    bench.exchange(&handshake(Pacing::Lockstep, PERIOD_US));
    assert_eq!(bench.exchange(&Message::Reset), []);
    assert!(bench.events.0.contains(&LoopEvent::Reset));
    let replies = bench.exchange(&sample(3));
    assert!(
        matches!(replies.as_slice(), [Message::Error(r)] if r.code == ErrorCode::NOT_READY && r.detail == 3),
        "{replies:?}"
    );
    let replies = bench.exchange(&handshake(Pacing::Lockstep, PERIOD_US));
    assert!(matches!(replies.as_slice(), [Message::HandshakeAck(_)]));
    assert!(matches!(
        bench.exchange(&sample(4)).as_slice(),
        [Message::Command(_)]
    ));
}

#[test]
fn a_corrupted_frame_is_reported_and_answered_only_while_running() {
    let mut corrupted = frame(&sample(0));
    corrupted[5] ^= 0x10;
    let mut bench = Bench::new(0);
    // Before a handshake: line noise, no reply, but logged.
    assert_eq!(bench.exchange_bytes(&corrupted), []);
    assert_eq!(
        bench.events.0,
        [LoopEvent::UndecodableFrame { decode_code: 4 }]
    );

    bench.exchange(&handshake(Pacing::Lockstep, PERIOD_US));
    let replies = bench.exchange_bytes(&corrupted);
    assert!(
        matches!(replies.as_slice(), [Message::Error(r)] if r.code == ErrorCode::DECODE_FAILED && r.detail == 4),
        "{replies:?}"
    );
}

#[test]
fn the_loop_sleeps_only_once_the_link_was_quiet_for_the_spin_window() {
    let mut bench = Bench::new(0);
    bench.exchange(&handshake(Pacing::Lockstep, PERIOD_US));
    assert_eq!(bench.uart.sleeps, 0, "a frame just arrived: keep polling");
    bench.clock.advance_us(SPIN_BEFORE_SLEEP_US);
    bench.poll();
    assert_eq!(
        bench.uart.sleeps, 0,
        "exactly the spin window: keep polling"
    );
    bench.clock.advance_us(1);
    bench.poll();
    assert_eq!(
        bench.uart.sleeps, 1,
        "quiet for longer than the window: sleep"
    );
    bench.exchange(&sample(0));
    assert_eq!(bench.uart.sleeps, 1, "a new frame restarts the window");
}
