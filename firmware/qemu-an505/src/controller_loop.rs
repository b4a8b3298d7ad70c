//! The paper's Algorithm 1 around the shared protocol session, independent of the board: frames in
//! from the plant link, [`ControllerSession`] (handshake → controller → commands), frames out.
//! The FRDM-MCXN947 firmware compiles this same file (it is included there by path), so both
//! boards run one loop; each supplies only its [`PlantLink`] (a UART) and a [`PeriodClock`].
//!
//! - Before a handshake, everything but a handshake is ignored or answered with an error by the
//!   session. A handshake builds the controller from its configuration and is acknowledged.
//! - `Pacing::Lockstep`: every `PlantSample` is answered at once with a `Command` (echoed sequence
//!   number, measured compute time).
//! - `Pacing::RealTime`: the plant sends a sample every period in wall-clock time and the
//!   controller answers each one as soon as it is computed (PROTOCOL.md §5.3), which is Algorithm 1
//!   with the plant's sample as the "next sampling period" of line 17: the command goes out one
//!   compute time after the sample, the shortest delay the plant can see. SysTick ticks once per
//!   period as the board's own clock of the loop: two whole periods without a sample mean the
//!   plant (or the link) stalled, which is counted and logged.
//! - `Reset` drops the session and the controller state; the next handshake starts afresh.

use stewart_protocol::{encode_frame, FrameDecoder, Message, Pacing, MAX_FRAME_BYTES};
use stewart_protocol::{ControllerSession, ErrorCode, ErrorReport};

use crate::clock::{PeriodClock, PeriodOutOfRange};

/// The byte link to the plant (a UART).
pub trait PlantLink {
    /// Takes the oldest received byte, if any.
    fn read_byte(&mut self) -> Option<u8>;
    /// Sends all bytes (blocking until the transmitter took them).
    fn write_all(&mut self, bytes: &[u8]);
    /// Sleeps until an interrupt (a received byte or a clock tick), unless a byte is already
    /// waiting.
    fn sleep_until_activity(&mut self);
}

/// How long the loop keeps polling after the last received byte before it sleeps. Bytes of one
/// frame arrive closer together than this (87 µs apart at 115200 baud; 25–150 µs apart in QEMU,
/// whose UART model takes one byte per main-loop turn, slower on a loaded host), so a frame is
/// read without a sleep/wake per byte, while an idle link costs no CPU.
const SPIN_BEFORE_SLEEP_US: u32 = 1_000;

/// Runs the controller loop forever.
pub fn run(link: &mut impl PlantLink, clock: &mut PeriodClock) -> ! {
    let mut decoder = FrameDecoder::new();
    let mut state = LoopState::new();
    clock.start_free_running();
    let mut last_byte_cycles = clock.now_cycles();
    loop {
        while let Some(byte) = link.read_byte() {
            let reply = match decoder.feed(byte) {
                None => None,
                Some(Ok(message)) => state.on_message(message, clock),
                Some(Err(error)) => {
                    defmt::warn!("undecodable frame (code {=u32})", error.code());
                    state.session.handle_decode_error(&error)
                }
            };
            if let Some(reply) = reply {
                send(link, &reply);
            }
            // Read after the message was handled: a handshake or reset restarts the clock.
            last_byte_cycles = clock.now_cycles();
        }
        state.watch_pace(clock);
        if clock.elapsed_us(last_byte_cycles, clock.now_cycles()) > SPIN_BEFORE_SLEEP_US {
            link.sleep_until_activity();
        }
    }
}

/// The session plus what pacing adds to it.
struct LoopState {
    session: ControllerSession,
    pacing: Pacing,
    /// Real time: SysTick periods elapsed when the last sample arrived.
    last_sample_period: u32,
    /// Real time: whether the current stall (no sample for two periods) was already counted.
    stall_counted: bool,
    /// Real time: stalls since the handshake.
    stalls: u32,
}

impl LoopState {
    fn new() -> Self {
        LoopState {
            session: ControllerSession::new(),
            pacing: Pacing::Lockstep,
            last_sample_period: 0,
            stall_counted: false,
            stalls: 0,
        }
    }

    /// Handles one decoded message; returns the reply to send now, if any.
    fn on_message(&mut self, message: Message, clock: &mut PeriodClock) -> Option<Message> {
        match &message {
            Message::Handshake(handshake) => {
                self.close(clock);
                let reply = self.session.handle(&message, || 0);
                if !self.session.is_running() {
                    defmt::warn!("handshake refused by the session");
                    return reply;
                }
                if let Err(out_of_range) = start_clock(clock, handshake.pacing, handshake.period_us)
                {
                    self.session.handle(&Message::Reset, || 0);
                    defmt::warn!("handshake refused: {}", out_of_range);
                    return Some(period_refused(out_of_range));
                }
                self.pacing = handshake.pacing;
                defmt::info!(
                    "handshake: period {=u32} us, {}",
                    handshake.period_us,
                    pacing_name(handshake.pacing)
                );
                reply
            }
            Message::Reset => {
                self.session.handle(&message, || 0);
                self.close(clock);
                defmt::info!("reset: waiting for a handshake");
                None
            }
            Message::PlantSample(_) => {
                self.last_sample_period = clock.elapsed_periods();
                self.stall_counted = false;
                self.session.handle(&message, || clock.now_us())
            }
            _ => self.session.handle(&message, || clock.now_us()),
        }
    }

    /// Real time: counts (once each) the stretches of two whole periods without a sample.
    fn watch_pace(&mut self, clock: &PeriodClock) {
        if self.pacing != Pacing::RealTime || self.stall_counted {
            return;
        }
        let silent_periods = clock
            .elapsed_periods()
            .wrapping_sub(self.last_sample_period);
        if silent_periods >= 2 {
            self.stall_counted = true;
            self.stalls = self.stalls.wrapping_add(1);
            defmt::warn!(
                "real time: no sample for {=u32} periods (stall {=u32} of this session)",
                silent_periods,
                self.stalls
            );
        }
    }

    /// Back to lockstep bookkeeping, as before any handshake (the session is reset by the caller).
    fn close(&mut self, clock: &mut PeriodClock) {
        self.pacing = Pacing::Lockstep;
        self.last_sample_period = 0;
        self.stall_counted = false;
        self.stalls = 0;
        clock.start_free_running();
    }
}

/// Programs SysTick for the session: one tick per period in real time, free running in lockstep
/// (where it only times the controller step). A real-time period SysTick cannot count is refused.
fn start_clock(
    clock: &mut PeriodClock,
    pacing: Pacing,
    period_us: u32,
) -> Result<(), PeriodOutOfRange> {
    match pacing {
        Pacing::Lockstep => {
            clock.start_free_running();
            Ok(())
        }
        Pacing::RealTime => clock.start(period_us),
    }
}

/// The reply to a real-time handshake whose period SysTick cannot count.
fn period_refused(out_of_range: PeriodOutOfRange) -> Message {
    Message::Error(ErrorReport::with_text(
        ErrorCode::INVALID_CONFIG,
        out_of_range.period_us,
        format_args!(
            "real-time period {} us does not fit this board's 24-bit SysTick",
            out_of_range.period_us
        ),
    ))
}

fn pacing_name(pacing: Pacing) -> &'static str {
    match pacing {
        Pacing::Lockstep => "lockstep",
        Pacing::RealTime => "real time",
    }
}

fn send(link: &mut impl PlantLink, reply: &Message) {
    let mut frame = [0u8; MAX_FRAME_BYTES];
    match encode_frame(reply, &mut frame) {
        Ok(len) => link.write_all(&frame[..len]),
        // Replies are built by the session from bounded fields; this would be a protocol bug.
        Err(_) => defmt::error!("reply type {=u8} does not encode", reply.type_byte()),
    }
}
