//! The paper's Algorithm 1 around the shared protocol session, independent of the board: frames in
//! from the plant link, [`ControllerSession`] (handshake → controller → commands), frames out.
//!
//! - Before a handshake, everything but a handshake is ignored or answered with an error by the
//!   session. A handshake builds the controller from its configuration and is acknowledged.
//! - `Pacing::Lockstep`: every `PlantSample` is answered at once with a `Command` (echoed sequence
//!   number, measured compute time).
//! - `Pacing::RealTime`: the plant sends a sample every period in wall-clock time and the
//!   controller answers each one as soon as it is computed (PROTOCOL.md §5.3), which is Algorithm 1
//!   with the plant's sample as the "next sampling period" of line 17: the command goes out one
//!   compute time after the sample, the shortest delay the plant can see. The tick source ticks
//!   once per period as the board's own clock of the loop: two whole periods without a sample mean
//!   the plant (or the link) stalled, which is counted and reported.
//! - `Reset` drops the session and the controller state; the next handshake starts afresh.

use stewart_protocol::{encode_frame, FrameDecoder, Handshake, Message, Pacing, MAX_FRAME_BYTES};
use stewart_protocol::{ControllerSession, ErrorCode, ErrorReport};

use crate::ports::{ByteUart, MicrosClock, PeriodOutOfRange, TickSource};

/// How long the loop keeps polling after the last received byte before it sleeps, µs. Bytes of
/// one frame arrive closer together than this (87 µs apart at 115200 baud; 25–150 µs apart in
/// QEMU, whose UART model takes one byte per main-loop turn, slower on a loaded host), so a frame
/// is read without a sleep/wake per byte, while an idle link costs no CPU.
pub const SPIN_BEFORE_SLEEP_US: u32 = 1_000;

/// Whole periods without a sample after which a real-time session counts a stall.
const STALL_PERIODS: u32 = 2;

/// Something the loop did that a board may log.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoopEvent {
    /// A frame failed to decode (the session may have answered `Error DECODE_FAILED`).
    UndecodableFrame {
        /// `DecodeError::code()` (PROTOCOL.md §7).
        decode_code: u32,
    },
    /// A handshake was acknowledged.
    HandshakeAccepted {
        /// The handshake's period, µs.
        period_us: u32,
        /// Lockstep or real time.
        pacing: Pacing,
    },
    /// The session refused a handshake (Error 1, 2 or 3 sent).
    HandshakeRefused,
    /// A valid real-time handshake whose period the tick source cannot count (Error 3 sent).
    PeriodRefused(PeriodOutOfRange),
    /// A `Reset` dropped the session.
    Reset,
    /// Real time: no sample for [`STALL_PERIODS`] whole periods (counted once per silence).
    Stall {
        /// Ticks since the last sample when the stall was noticed.
        silent_periods: u32,
        /// Stalls since the handshake, this one included.
        stalls: u32,
    },
    /// A reply the session built did not encode (a protocol bug; nothing was sent).
    ReplyNotEncodable {
        /// The reply's type byte.
        type_byte: u8,
    },
}

/// Where the loop reports its [`LoopEvent`]s.
pub trait EventLog {
    /// Records one event.
    fn record(&mut self, event: LoopEvent);
}

/// The loop's state between polls: the frame decoder, the session and what pacing adds to it.
pub struct ControllerLoop {
    decoder: FrameDecoder,
    session: ControllerSession,
    pacing: Pacing,
    /// Clock reading after the last received byte was handled.
    last_byte_us: u32,
    /// Real time: ticks when the last sample arrived.
    last_sample_tick: u32,
    /// Real time: whether the current silence was already counted as a stall.
    stall_counted: bool,
    /// Real time: stalls since the handshake.
    stalls: u32,
}

/// Runs the controller loop forever.
pub fn run<B, C, L>(uart: &mut B, clock: &mut C, log: &mut L) -> !
where
    B: ByteUart,
    C: MicrosClock + TickSource,
    L: EventLog,
{
    let mut controller_loop = ControllerLoop::new(clock);
    loop {
        controller_loop.poll(uart, clock, log);
    }
}

impl ControllerLoop {
    /// A loop waiting for a handshake; stops the tick source (nothing is paced yet).
    pub fn new(clock: &mut (impl MicrosClock + TickSource)) -> Self {
        clock.stop_ticking();
        ControllerLoop {
            decoder: FrameDecoder::new(),
            session: ControllerSession::new(),
            pacing: Pacing::Lockstep,
            last_byte_us: clock.now_us(),
            last_sample_tick: 0,
            stall_counted: false,
            stalls: 0,
        }
    }

    /// One pass: handles every byte received so far (answering each complete frame), checks the
    /// real-time pace, and sleeps once the link has been quiet for [`SPIN_BEFORE_SLEEP_US`].
    pub fn poll<B, C, L>(&mut self, uart: &mut B, clock: &mut C, log: &mut L)
    where
        B: ByteUart,
        C: MicrosClock + TickSource,
        L: EventLog,
    {
        while let Some(byte) = uart.read_byte() {
            let reply = match self.decoder.feed(byte) {
                None => None,
                Some(Ok(message)) => self.on_message(message, clock, log),
                Some(Err(error)) => {
                    log.record(LoopEvent::UndecodableFrame {
                        decode_code: error.code(),
                    });
                    self.session.handle_decode_error(&error)
                }
            };
            if let Some(reply) = reply {
                send(uart, &reply, log);
            }
            // Read after the message was handled: a handshake or reset restarts the clock.
            self.last_byte_us = clock.now_us();
        }
        self.watch_pace(clock, log);
        if clock.now_us().wrapping_sub(self.last_byte_us) > SPIN_BEFORE_SLEEP_US {
            uart.sleep_until_activity();
        }
    }

    /// Handles one decoded message; returns the reply to send now, if any.
    fn on_message<C, L>(&mut self, message: Message, clock: &mut C, log: &mut L) -> Option<Message>
    where
        C: MicrosClock + TickSource,
        L: EventLog,
    {
        match &message {
            Message::Handshake(handshake) => self.open(&message, handshake, clock, log),
            // Version 2 (PROTOCOL.md §13.2): the same period and pacing, paced the same way.
            Message::PipelinedHandshake(handshake) => {
                self.open(&message, &handshake.base, clock, log)
            }
            Message::Reset => {
                self.session.handle(&message, || 0);
                self.close(clock);
                log.record(LoopEvent::Reset);
                None
            }
            Message::PlantSample(_) | Message::CompactSample(_) => {
                self.last_sample_tick = clock.ticks();
                self.stall_counted = false;
                self.session.handle(&message, || clock.now_us())
            }
            _ => self.session.handle(&message, || clock.now_us()),
        }
    }

    /// A handshake of either version (`message`, whose period and pacing are `handshake`'s):
    /// restarts the session and programs the tick source, or refuses a period it cannot count.
    fn open<C, L>(
        &mut self,
        message: &Message,
        handshake: &Handshake,
        clock: &mut C,
        log: &mut L,
    ) -> Option<Message>
    where
        C: MicrosClock + TickSource,
        L: EventLog,
    {
        self.close(clock);
        let reply = self.session.handle(message, || 0);
        if !self.session.is_running() {
            log.record(LoopEvent::HandshakeRefused);
            return reply;
        }
        if let Err(out_of_range) = start_pacing(clock, handshake.pacing, handshake.period_us) {
            self.session.handle(&Message::Reset, || 0);
            log.record(LoopEvent::PeriodRefused(out_of_range));
            return Some(period_refused(out_of_range));
        }
        self.pacing = handshake.pacing;
        log.record(LoopEvent::HandshakeAccepted {
            period_us: handshake.period_us,
            pacing: handshake.pacing,
        });
        reply
    }

    /// Real time: counts (once each) the stretches of [`STALL_PERIODS`] whole periods without a
    /// sample.
    fn watch_pace(&mut self, clock: &impl TickSource, log: &mut impl EventLog) {
        if self.pacing != Pacing::RealTime || self.stall_counted {
            return;
        }
        let silent_periods = clock.ticks().wrapping_sub(self.last_sample_tick);
        if silent_periods >= STALL_PERIODS {
            self.stall_counted = true;
            self.stalls = self.stalls.wrapping_add(1);
            log.record(LoopEvent::Stall {
                silent_periods,
                stalls: self.stalls,
            });
        }
    }

    /// Back to lockstep bookkeeping, as before any handshake (the session is reset by the caller).
    fn close(&mut self, clock: &mut impl TickSource) {
        self.pacing = Pacing::Lockstep;
        self.last_sample_tick = 0;
        self.stall_counted = false;
        self.stalls = 0;
        clock.stop_ticking();
    }
}

/// Programs the tick source for the session: one tick per period in real time, none in lockstep.
fn start_pacing(
    clock: &mut impl TickSource,
    pacing: Pacing,
    period_us: u32,
) -> Result<(), PeriodOutOfRange> {
    match pacing {
        Pacing::Lockstep => {
            clock.stop_ticking();
            Ok(())
        }
        Pacing::RealTime => clock.start_ticking(period_us),
    }
}

/// The reply to a real-time handshake whose period the tick source cannot count: Error 3 (a board
/// limit, PROTOCOL.md §5.2), detail = the period asked for, text in the §6.6 form.
fn period_refused(out_of_range: PeriodOutOfRange) -> Message {
    Message::Error(ErrorReport::with_text(
        ErrorCode::INVALID_CONFIG,
        out_of_range.period_us,
        format_args!(
            "`period_us`: at most {} us in real time on this board",
            out_of_range.max_period_us
        ),
    ))
}

fn send(uart: &mut impl ByteUart, reply: &Message, log: &mut impl EventLog) {
    let mut frame = [0u8; MAX_FRAME_BYTES];
    match encode_frame(reply, &mut frame) {
        Ok(len) => uart.write_all(&frame[..len]),
        // Replies are built by the session from bounded fields; this would be a protocol bug.
        Err(_) => log.record(LoopEvent::ReplyNotEncodable {
            type_byte: reply.type_byte(),
        }),
    }
}
