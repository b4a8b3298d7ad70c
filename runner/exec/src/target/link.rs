//! The plant side of a protocol session over a byte stream (PROTOCOL.md §5), shared by the `qemu`
//! (Unix socket to QEMU's UART) and `serial` (a tty) targets: handshake with retries (§5.4),
//! lockstep exchanges with retransmission, real-time pacing with misses counted (§5.3), and the
//! wall-clock timing of every exchange.

use super::{ControllerLink, Exchange, ExchangeTiming, LinkError};
use std::collections::VecDeque;
use std::io;
use std::time::{Duration, Instant};
use stewart_protocol::pipelined::{self, CompactSample, PipelinedHandshake};
use stewart_protocol::{
    encode_frame, Command, DecodeError, ErrorCode, ErrorReport, FrameDecoder, Handshake,
    HandshakeAck, Message, Pacing, PlantSample, MAX_FRAME_BYTES,
};

/// How long the plant waits for a HandshakeAck (or Error) per attempt (§5.4); on a serial wire
/// at least [`COMMAND_TIMEOUT_ROUND_TRIPS`] times the attempt's wire time.
pub const HANDSHAKE_TIMEOUT: Duration = Duration::from_millis(500);
/// Handshake attempts: the first one and 10 retries (§5.4: a board may be booting).
pub const HANDSHAKE_ATTEMPTS: u32 = 11;
/// Retransmissions of one PlantSample before the run fails (§5.4).
pub const MAX_RETRANSMISSIONS: u32 = 3;
/// The shortest lockstep wait for a Command (§5.4: `max(200 ms, 20 · period)`).
pub const MIN_COMMAND_TIMEOUT: Duration = Duration::from_millis(200);
/// On a serial wire the wait for a Command is also at least this many round trips' wire time
/// (sample and command at the baud rate, 8N1), so that a slow baud rate is not taken for a
/// silent controller (one v1 round trip takes 567 ms at 1200 baud).
pub const COMMAND_TIMEOUT_ROUND_TRIPS: u32 = 4;

/// Real time: how long before a sample is due the plant stops sleeping (or waiting for bytes)
/// and spins, so that the sample leaves when it is due. A sleeping thread wakes after its
/// deadline, by a host's timer latency, and that lateness comes out of the command's budget.
pub const SEND_SPIN: Duration = Duration::from_micros(200);

/// Sleeps until [`SEND_SPIN`] before `due`, then spins until `due`.
fn wait_until(due: Instant) {
    let spin_from = due.checked_sub(SEND_SPIN).unwrap_or(due);
    if let Some(wait) = spin_from.checked_duration_since(Instant::now()) {
        std::thread::sleep(wait);
    }
    while Instant::now() < due {
        std::hint::spin_loop();
    }
}

/// A bidirectional byte stream to the controller (a socket or a serial port).
pub trait ByteStream: Send {
    /// Writes every byte and flushes.
    fn send(&mut self, bytes: &[u8]) -> io::Result<()>;
    /// Waits at most `timeout` for bytes and returns how many were read (0 on timeout). A peer
    /// that closed the connection is an error.
    fn receive(&mut self, buffer: &mut [u8], timeout: Duration) -> io::Result<usize>;
    /// Drops whatever was received and not read yet.
    fn discard_input(&mut self) -> io::Result<()>;
    /// Extra words for an error message when the stream fails (e.g. how QEMU ended).
    fn failure_context(&mut self) -> String {
        String::new()
    }
}

/// Counters of one session (cumulative since the handshake).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LinkCounters {
    /// PlantSamples sent again after a timeout or an Error 6 (PROTOCOL.md §5.4).
    pub retransmissions: u32,
    /// Real-time samples whose command had not arrived when the next sample was due.
    pub misses: u32,
    /// Frames received that failed to decode (CRC, COBS, length, …).
    pub corrupt_frames: u32,
    /// Commands with a sequence other than the one awaited, and other unexpected messages.
    pub discarded: u32,
    /// Real time: commands received after their own sample's deadline.
    pub late_commands: u32,
}

/// The plant side of one controller session over `stream`.
pub struct PlantSession<S: ByteStream> {
    stream: S,
    decoder: FrameDecoder,
    received: VecDeque<Result<Message, DecodeError>>,
    read_buffer: [u8; 512],
    frame: [u8; MAX_FRAME_BYTES],
    pacing: Pacing,
    period: Duration,
    counters: LinkCounters,
    /// Wall-clock time the previous sample was sent.
    last_send: Option<Instant>,
    /// Real time: when sample 0 of this session was sent, and samples sent since.
    schedule_start: Option<Instant>,
    samples_sent: u64,
    /// Real time: the newest command received (applied while a later one is missing).
    newest_command: Option<Command>,
    /// Real time: when the last Command (or the HandshakeAck) arrived.
    last_heard: Option<Instant>,
    /// Real time: samples sent whose command has not arrived (sequence, bytes sent), oldest
    /// first, and the sum of their bytes.
    unanswered: VecDeque<(u16, u32)>,
    backlog_bytes: u32,
    /// The pipelined mode (PROTOCOL.md §13): the leg origin, µm.
    pipelined_origin_um: Option<i32>,
    /// The serial wire's baud rate (8N1), when the stream is one (`None`: a socket, no wire).
    baud: Option<u32>,
    /// Pipelined: the samples in flight (count since the handshake, plant sequence, send time).
    in_flight: VecDeque<(u64, u16, Instant)>,
    /// Pipelined lockstep: the command that waits one period.
    delayed: Option<Command>,
    /// Pipelined real time: commands received and not applied yet (their sample's count, the
    /// command, its latency from that sample's send), oldest first; and the command applied last.
    pipelined_received: VecDeque<(u64, Command, Duration)>,
    pipelined_held: Option<Command>,
}

/// True when sequence `k` is newer than `l` (modulo 2¹⁶, PROTOCOL.md §5.2).
fn is_newer(k: u16, l: u16) -> bool {
    k.wrapping_sub(l).wrapping_sub(1) < 32768
}

fn describe_report(report: &ErrorReport) -> String {
    let text = report.text();
    if text.is_empty() {
        format!("{} (detail {})", report.code.name(), report.detail)
    } else {
        format!("{} (detail {}): {text}", report.code.name(), report.detail)
    }
}

impl<S: ByteStream> PlantSession<S> {
    pub fn new(stream: S) -> Self {
        PlantSession {
            stream,
            decoder: FrameDecoder::new(),
            received: VecDeque::new(),
            read_buffer: [0; 512],
            frame: [0; MAX_FRAME_BYTES],
            pacing: Pacing::Lockstep,
            period: Duration::ZERO,
            counters: LinkCounters::default(),
            last_send: None,
            schedule_start: None,
            samples_sent: 0,
            newest_command: None,
            last_heard: None,
            unanswered: VecDeque::new(),
            backlog_bytes: 0,
            pipelined_origin_um: None,
            baud: None,
            in_flight: VecDeque::new(),
            delayed: None,
            pipelined_received: VecDeque::new(),
            pipelined_held: None,
        }
    }

    /// Lockstep v1 (`None`) or the pipelined mode with the leg origin in µm.
    pub fn set_pipelined(&mut self, origin_um: Option<i32>) {
        self.pipelined_origin_um = origin_um;
    }

    /// The stream is a serial wire at `baud` 8N1: the command wait covers its round trips.
    pub fn set_baud(&mut self, baud: u32) {
        self.baud = Some(baud);
    }

    /// Pipelined, real time (PROTOCOL.md §13.4, §13.6): sample k leaves at `start + kT` as a
    /// CompactSample, whatever came back; what is applied during period k is command k−1, due
    /// by `start + (k+1)T` (when sample k+1 is built); a miss holds the newest command. Commands
    /// are read as they arrive, also while the plant waits to send, so their latency is the
    /// time from their sample's send to their arrival.
    fn pipelined_real_time_exchange(
        &mut self,
        sample: &PlantSample,
        origin_um: i32,
    ) -> Result<Exchange, LinkError> {
        let k = sample.sequence;
        let count = self.samples_sent;
        let now = Instant::now();
        let start = *self.schedule_start.get_or_insert(now);
        let scheduled = start + self.period.mul_f64(count as f64);
        self.samples_sent += 1;
        // Until the sample is due: take the commands that come back meanwhile, up to the spin
        // before the send; what came in by then is drained, and the sample leaves on time.
        if let Some(spin_from) = scheduled.checked_sub(SEND_SPIN) {
            if Instant::now() < spin_from {
                self.take_compact_commands(spin_from, start)?;
            }
        }
        self.take_compact_commands(Instant::now(), start)?;
        wait_until(scheduled);
        let compact = CompactSample::from_sample(sample, pipelined::sequence_of(count), origin_um);
        let bytes = self.send_messages(false, &[Message::CompactSample(compact)])?;
        let sent = Instant::now();
        self.in_flight.push_back((count, k, sent));
        self.unanswered.push_back((k, bytes as u32));
        self.backlog_bytes = self.backlog_bytes.saturating_add(bytes as u32);
        let jitter_s = (sent - scheduled).as_secs_f64();
        let period_s = self
            .last_send
            .map_or(0.0, |last| (sent - last).as_secs_f64());
        self.last_send = Some(sent);
        let zero = Command {
            sequence: k.wrapping_sub(1),
            voltage_mv: [0; 6],
            compute_time_us: 0,
        };
        if count == 0 {
            // Period 0 applies zero volts (§13.4): nothing is awaited yet.
            let mut timing = self.timing(period_s, jitter_s, Duration::ZERO, &zero);
            timing.round_trip_s = f64::NAN;
            timing.compute_s = f64::NAN;
            return Ok(Exchange {
                command: zero,
                timing,
            });
        }
        // Command k−1 is what period k applies; a newer one waits for its own period.
        let awaited = count - 1;
        let deadline = scheduled + self.period;
        loop {
            while let Some(&(j, command, _)) = self.pipelined_received.front() {
                if j >= awaited {
                    break;
                }
                // A late command older than k−1: superseded, held only while nothing newer is.
                self.pipelined_held = Some(command);
                self.pipelined_received.pop_front();
            }
            match self.pipelined_received.front().copied() {
                Some((j, command, latency)) if j == awaited => {
                    self.pipelined_received.pop_front();
                    self.pipelined_held = Some(command);
                    return Ok(Exchange {
                        command,
                        timing: self.timing(period_s, jitter_s, latency, &command),
                    });
                }
                // Command k−1 was lost: a newer one came back instead.
                Some(_) => break,
                None if !self.take_one_compact_command(deadline, start)? => break,
                None => {}
            }
        }
        self.counters.misses += 1;
        let timeout = self.command_timeout();
        if self
            .last_heard
            .is_some_and(|heard| heard.elapsed() >= timeout)
        {
            let _ = self.send_messages(
                false,
                &[Message::Error(ErrorReport::new(
                    ErrorCode::TIMEOUT,
                    u32::from(k),
                ))],
            );
            return Err(LinkError::Timeout(format!(
                "the controller stopped answering in the pipelined mode: no Command for {} ms \
                 up to sample {k}; {} samples missed so far{}",
                timeout.as_millis(),
                self.counters.misses,
                self.stream.failure_context()
            )));
        }
        let held = self.pipelined_held.unwrap_or(zero);
        let mut timing = self.timing(period_s, jitter_s, Duration::ZERO, &held);
        timing.round_trip_s = f64::NAN;
        timing.compute_s = f64::NAN;
        Ok(Exchange {
            command: held,
            timing,
        })
    }

    /// Pipelined: handles every frame that arrives before `until`.
    fn take_compact_commands(&mut self, until: Instant, start: Instant) -> Result<(), LinkError> {
        while self.take_one_compact_command(until, start)? {}
        Ok(())
    }

    /// Pipelined: handles the next frame to arrive before `until` (false when none did). A
    /// CompactCommand answers the in-flight sample with its sequence: it is counted late when it
    /// arrived after that sample's deadline (before sample j+2 is sent), and becomes the newest
    /// command when it is newer than the one held.
    fn take_one_compact_command(
        &mut self,
        until: Instant,
        start: Instant,
    ) -> Result<bool, LinkError> {
        let Some(frame) = self.next_frame(until)? else {
            return Ok(false);
        };
        match frame {
            Ok(Message::CompactCommand(compact)) => {
                let arrived = Instant::now();
                let Some(position) = self
                    .in_flight
                    .iter()
                    .position(|&(c, _, _)| pipelined::sequence_of(c) == compact.sequence)
                else {
                    self.counters.discarded += 1;
                    return Ok(true);
                };
                let (j, plant_sequence, sent_j) = self.in_flight[position];
                self.in_flight.drain(..=position);
                self.last_heard = Some(arrived);
                self.answered(plant_sequence);
                if arrived > start + self.period.mul_f64((j + 2) as f64) {
                    self.counters.late_commands += 1;
                }
                if self
                    .pipelined_received
                    .back()
                    .is_none_or(|&(newest, _, _)| j > newest)
                {
                    let command = compact.to_command(plant_sequence);
                    self.pipelined_received
                        .push_back((j, command, arrived - sent_j));
                } else {
                    self.counters.discarded += 1;
                }
            }
            Ok(Message::Error(report)) if report.code == ErrorCode::DECODE_FAILED => {
                self.counters.corrupt_frames += 1;
            }
            Ok(Message::Error(report)) => {
                return Err(LinkError::Protocol(format!(
                    "the controller answered a pipelined sample with error {}",
                    describe_report(&report)
                )));
            }
            Ok(_) => self.counters.discarded += 1,
            Err(_) => self.counters.corrupt_frames += 1,
        }
        Ok(true)
    }

    #[cfg(test)]
    fn counters(&self) -> LinkCounters {
        self.counters
    }

    fn stream_error(&mut self, what: &'static str, error: io::Error) -> LinkError {
        LinkError::Stream {
            what,
            source: std::sync::Arc::new(error),
            context: self.stream.failure_context(),
        }
    }

    /// Encodes `messages` one after the other (each with its delimiter), after a lone 0x00 when
    /// `flush_first`, and sends them in one write; returns the bytes sent.
    fn send_messages(
        &mut self,
        flush_first: bool,
        messages: &[Message],
    ) -> Result<usize, LinkError> {
        let mut bytes = Vec::with_capacity(64);
        if flush_first {
            bytes.push(0);
        }
        for message in messages {
            let len = encode_frame(message, &mut self.frame).map_err(|e| {
                LinkError::Codec(format!(
                    "cannot encode a 0x{:02x} frame: {e}",
                    message.type_byte()
                ))
            })?;
            bytes.extend_from_slice(&self.frame[..len]);
        }
        self.stream
            .send(&bytes)
            .map_err(|e| self.stream_error("cannot send to the controller", e))?;
        Ok(bytes.len())
    }

    /// The next decoded frame (or decode error), or `None` once `deadline` has passed and
    /// nothing is left in the stream's buffer.
    ///
    /// Bytes already buffered when the deadline is checked arrived in time, even when this thread
    /// looks at them late (descheduled on a loaded host, or a frame split over two reads): they
    /// are read without waiting before `None` is returned, so a command that was back in time is
    /// never counted as a real-time miss.
    fn next_frame(
        &mut self,
        deadline: Instant,
    ) -> Result<Option<Result<Message, DecodeError>>, LinkError> {
        loop {
            if let Some(frame) = self.received.pop_front() {
                return Ok(Some(frame));
            }
            let now = Instant::now();
            let wait = deadline.saturating_duration_since(now);
            let mut buffer = self.read_buffer;
            let count = self
                .stream
                .receive(&mut buffer, wait)
                .map_err(|e| self.stream_error("lost the connection to the controller", e))?;
            for &byte in &buffer[..count] {
                if let Some(frame) = self.decoder.feed(byte) {
                    self.received.push_back(frame);
                }
            }
            if count == 0 && wait.is_zero() {
                return Ok(None);
            }
        }
    }

    /// Forgets every byte in flight (before a handshake).
    fn discard_input(&mut self) -> Result<(), LinkError> {
        self.stream
            .discard_input()
            .map_err(|e| self.stream_error("cannot flush the input", e))?;
        self.decoder.clear();
        self.received.clear();
        Ok(())
    }

    /// Sends Reset (the controller drops its session; no reply, PROTOCOL.md §3.7); the bytes
    /// sent.
    fn reset(&mut self) -> Result<usize, LinkError> {
        self.send_messages(true, &[Message::Reset])
    }

    /// How long one handshake attempt that sent `bytes` waits for the answer:
    /// [`HANDSHAKE_TIMEOUT`], and on a serial wire at least [`COMMAND_TIMEOUT_ROUND_TRIPS`] times
    /// the wire time of those bytes and an answer as long (8N1; the answer, a HandshakeAck or
    /// an Error, is shorter), so that a slow baud rate is not taken for a silent board (the
    /// largest handshake takes 0.42 s at 9600 baud).
    fn handshake_timeout(&self, bytes: usize) -> Duration {
        let wire = self.baud.map_or(Duration::ZERO, |baud| {
            Duration::from_micros(super::timing::wire_time_us(2 * bytes, baud))
                * COMMAND_TIMEOUT_ROUND_TRIPS
        });
        HANDSHAKE_TIMEOUT.max(wire)
    }

    /// `max(200 ms, 20 · period)` (§5.4), and on a serial wire at least
    /// [`COMMAND_TIMEOUT_ROUND_TRIPS`] round trips' wire time.
    fn command_timeout(&self) -> Duration {
        let wire = self.baud.map_or(Duration::ZERO, |baud| {
            let pipelined = self.pipelined_origin_um.is_some();
            Duration::from_micros(super::timing::shortest_period_us_in(pipelined, baud))
                * COMMAND_TIMEOUT_ROUND_TRIPS
        });
        MIN_COMMAND_TIMEOUT.max(self.period * 20).max(wire)
    }

    /// Lockstep (PROTOCOL.md §5.4): send sample k, wait for Command k; retransmit only on a
    /// timeout or an Error 6. An undecodable frame costs only itself: it is counted and dropped,
    /// and the wait for the valid Command goes on until the timeout.
    fn lockstep_exchange(&mut self, sample: &PlantSample) -> Result<Exchange, LinkError> {
        let Some(origin_um) = self.pipelined_origin_um else {
            return self.lockstep_round_trip(sample, Message::PlantSample(*sample));
        };
        // Pipelined, lockstep pacing (§13.4): command k is applied during period k+1.
        let count = self.samples_sent;
        self.samples_sent += 1;
        let compact = CompactSample::from_sample(sample, pipelined::sequence_of(count), origin_um);
        let mut exchange = self.lockstep_round_trip(sample, Message::CompactSample(compact))?;
        let zero = Command {
            sequence: sample.sequence.wrapping_sub(1),
            voltage_mv: [0; 6],
            compute_time_us: 0,
        };
        exchange.command = self.delayed.replace(exchange.command).unwrap_or(zero);
        Ok(exchange)
    }

    /// Sends `message` (sample k, v1 or compact) and waits for its command, retransmitting.
    fn lockstep_round_trip(
        &mut self,
        sample: &PlantSample,
        message: Message,
    ) -> Result<Exchange, LinkError> {
        let k = sample.sequence;
        let timeout = self.command_timeout();
        let corrupt_before = self.counters.corrupt_frames;
        let (mut timeouts, mut decode_failed) = (0u32, 0u32);
        for attempt in 0..=MAX_RETRANSMISSIONS {
            if attempt > 0 {
                self.counters.retransmissions += 1;
            }
            self.send_messages(false, std::slice::from_ref(&message))?;
            let sent = Instant::now();
            let period_s = self
                .last_send
                .map_or(0.0, |last| (sent - last).as_secs_f64());
            if attempt == 0 {
                self.last_send = Some(sent);
            }
            let deadline = sent + timeout;
            let mut retransmit_now = false;
            while let Some(frame) = self.next_frame(deadline)? {
                match frame {
                    Ok(Message::CompactCommand(compact)) if matches!(message, Message::CompactSample(ref c) if c.sequence == compact.sequence) =>
                    {
                        let command = compact.to_command(k);
                        return Ok(Exchange {
                            command,
                            timing: self.timing(period_s, 0.0, sent.elapsed(), &command),
                        });
                    }
                    Ok(Message::Command(command)) if command.sequence == k => {
                        return Ok(Exchange {
                            command,
                            timing: self.timing(period_s, 0.0, sent.elapsed(), &command),
                        });
                    }
                    Ok(Message::Error(report)) if report.code == ErrorCode::DECODE_FAILED => {
                        // The controller saw our sample corrupted: send it again.
                        decode_failed += 1;
                        retransmit_now = true;
                        break;
                    }
                    Ok(Message::Error(report)) => {
                        return Err(LinkError::Protocol(format!(
                            "the controller answered sample {k} with error {}",
                            describe_report(&report)
                        )));
                    }
                    Ok(_) => self.counters.discarded += 1,
                    Err(_) => self.counters.corrupt_frames += 1,
                }
            }
            if !retransmit_now {
                timeouts += 1;
            }
        }
        // Best effort: the link may be gone, the run fails either way.
        let _ = self.send_messages(
            false,
            &[Message::Error(ErrorReport::new(
                ErrorCode::TIMEOUT,
                u32::from(k),
            ))],
        );
        Err(LinkError::Timeout(format!(
            "no valid command for sample {k} after {MAX_RETRANSMISSIONS} retransmissions: of \
             the {} sends, {timeouts} got no valid Command within {} ms and {decode_failed} \
             were answered with Error 6 (the controller received the sample corrupted); {} \
             undecodable frames received meanwhile{}",
            MAX_RETRANSMISSIONS + 1,
            timeout.as_millis(),
            self.counters.corrupt_frames - corrupt_before,
            self.stream.failure_context()
        )))
    }

    /// Real time (PROTOCOL.md §5.3): sample k leaves at `start + k · period` whatever happened
    /// before; the newest command (by sequence) received before sample k+1 is due is applied,
    /// and a controller silent for the lockstep timeout fails the run (§5.4).
    fn real_time_exchange(&mut self, sample: &PlantSample) -> Result<Exchange, LinkError> {
        let k = sample.sequence;
        let now = Instant::now();
        let start = *self.schedule_start.get_or_insert(now);
        let scheduled = start + self.period.mul_f64(self.samples_sent as f64);
        self.samples_sent += 1;
        wait_until(scheduled);
        let bytes = self.send_messages(false, &[Message::PlantSample(*sample)])?;
        let sent = Instant::now();
        self.unanswered.push_back((k, bytes as u32));
        self.backlog_bytes = self.backlog_bytes.saturating_add(bytes as u32);
        let jitter_s = (sent - scheduled).as_secs_f64();
        let period_s = self
            .last_send
            .map_or(0.0, |last| (sent - last).as_secs_f64());
        self.last_send = Some(sent);
        let deadline = scheduled + self.period;
        while let Some(frame) = self.next_frame(deadline)? {
            match frame {
                Ok(Message::Command(command)) => {
                    self.last_heard = Some(Instant::now());
                    self.answered(command.sequence);
                    if is_newer(k, command.sequence) {
                        self.counters.late_commands += 1;
                    }
                    let newest = self.newest_command.map(|c| c.sequence);
                    if newest.is_none_or(|l| is_newer(command.sequence, l)) {
                        self.newest_command = Some(command);
                    } else {
                        self.counters.discarded += 1;
                    }
                    if command.sequence == k {
                        return Ok(Exchange {
                            command,
                            timing: self.timing(period_s, jitter_s, sent.elapsed(), &command),
                        });
                    }
                }
                Ok(Message::Error(report)) if report.code == ErrorCode::DECODE_FAILED => {
                    self.counters.corrupt_frames += 1;
                }
                Ok(Message::Error(report)) => {
                    return Err(LinkError::Protocol(format!(
                        "the controller answered sample {k} with error {}",
                        describe_report(&report)
                    )));
                }
                Ok(_) => self.counters.discarded += 1,
                Err(_) => self.counters.corrupt_frames += 1,
            }
        }
        // Missed: hold the newest command (zero volts before the first one arrives), unless the
        // controller has been silent for the lockstep timeout: then it stopped answering.
        self.counters.misses += 1;
        let timeout = self.command_timeout();
        if self
            .last_heard
            .is_some_and(|heard| heard.elapsed() >= timeout)
        {
            let _ = self.send_messages(
                false,
                &[Message::Error(ErrorReport::new(
                    ErrorCode::TIMEOUT,
                    u32::from(k),
                ))],
            );
            return Err(LinkError::Timeout(format!(
                "the controller stopped answering in real time: no Command for {} ms (the \
                 lockstep timeout max(200 ms, 20 · period, 4 round trips on a serial wire)) up to sample {k}; {} samples missed \
                 so far{}",
                timeout.as_millis(),
                self.counters.misses,
                self.stream.failure_context()
            )));
        }
        let held = self.newest_command.unwrap_or(Command {
            sequence: k.wrapping_sub(1),
            voltage_mv: [0; 6],
            compute_time_us: 0,
        });
        let mut timing = self.timing(period_s, jitter_s, Duration::ZERO, &held);
        timing.round_trip_s = f64::NAN;
        timing.compute_s = f64::NAN;
        Ok(Exchange {
            command: held,
            timing,
        })
    }

    /// Real time: command `j` arrived, so sample `j` and every older one reached the controller.
    fn answered(&mut self, j: u16) {
        while let Some(&(sequence, bytes)) = self.unanswered.front() {
            if is_newer(sequence, j) {
                break;
            }
            self.unanswered.pop_front();
            self.backlog_bytes = self.backlog_bytes.saturating_sub(bytes);
        }
    }

    fn timing(
        &self,
        period_s: f64,
        jitter_s: f64,
        round_trip: Duration,
        command: &Command,
    ) -> ExchangeTiming {
        ExchangeTiming {
            period_s,
            jitter_s,
            round_trip_s: round_trip.as_secs_f64(),
            compute_s: f64::from(command.compute_time_us) * 1e-6,
            retransmissions: self.counters.retransmissions,
            misses: self.counters.misses,
            late_commands: self.counters.late_commands,
            backlog_bytes: self.backlog_bytes,
        }
    }
}

impl<S: ByteStream> ControllerLink for PlantSession<S> {
    /// Reset, then `0x00` + Handshake, up to [`HANDSHAKE_ATTEMPTS`] times (PROTOCOL.md §5.4).
    fn handshake(&mut self, handshake: &Handshake) -> Result<HandshakeAck, LinkError> {
        self.pacing = handshake.pacing;
        self.period = Duration::from_micros(u64::from(handshake.period_us));
        self.counters = LinkCounters::default();
        self.last_send = None;
        self.schedule_start = None;
        self.samples_sent = 0;
        self.newest_command = None;
        self.last_heard = None;
        self.unanswered.clear();
        self.backlog_bytes = 0;
        self.in_flight.clear();
        self.delayed = None;
        self.pipelined_received.clear();
        self.pipelined_held = None;
        let message = match self.pipelined_origin_um {
            Some(leg_origin_um) => Message::PipelinedHandshake(PipelinedHandshake {
                base: handshake.clone(),
                leg_origin_um,
            }),
            None => Message::Handshake(handshake.clone()),
        };
        let pipelined = self.pipelined_origin_um.is_some();
        let mut timeout = HANDSHAKE_TIMEOUT;
        for _ in 0..HANDSHAKE_ATTEMPTS {
            self.discard_input()?;
            // Reset first: a board left running by an earlier run starts from scratch.
            let sent = self.reset()? + self.send_messages(true, std::slice::from_ref(&message))?;
            timeout = self.handshake_timeout(sent);
            let deadline = Instant::now() + timeout;
            while let Some(frame) = self.next_frame(deadline)? {
                match frame {
                    Ok(Message::PipelinedAck(ack))
                        if pipelined && ack.controller_kind == handshake.controller.kind() =>
                    {
                        self.last_heard = Some(Instant::now());
                        return Ok(ack);
                    }
                    Ok(Message::Error(report))
                        if pipelined
                            && report.code == ErrorCode::UNSUPPORTED_VERSION
                            && report.detail == u32::from(pipelined::PIPELINED_VERSION) =>
                    {
                        return Err(LinkError::Handshake(
                            "the controller does not offer the pipelined mode (it answered the \
                             version-2 handshake with Error 1, detail 2: it speaks lockstep v1 \
                             only, PROTOCOL.md §13.1); run with --pacing lockstep or realtime"
                                .to_string(),
                        ));
                    }
                    Ok(Message::HandshakeAck(ack))
                        if !pipelined && ack.controller_kind == handshake.controller.kind() =>
                    {
                        self.last_heard = Some(Instant::now());
                        return Ok(ack);
                    }
                    Ok(Message::HandshakeAck(ack)) => {
                        return Err(LinkError::Handshake(format!(
                            "the controller acknowledged the handshake with controller kind \
                             {:?}, not the {:?} that was asked for: does the firmware speak \
                             this protocol version?",
                            ack.controller_kind,
                            handshake.controller.kind()
                        )))
                    }
                    Ok(Message::Error(report))
                        if report.code == ErrorCode::UNKNOWN_CONTROLLER
                            && report.detail == u32::from(handshake.controller.kind() as u8) =>
                    {
                        let kind = handshake.controller.kind();
                        return Err(LinkError::Handshake(format!(
                            "the controller does not implement controller kind {} ({}): \
                             kinds 3 to 5 are optional (PROTOCOL.md §6); run this scenario on \
                             `sim` or `qemu`, or on a controller that implements `{}`",
                            kind as u8,
                            kind.name(),
                            kind.name()
                        )));
                    }
                    Ok(Message::Error(report))
                        if matches!(
                            report.code,
                            ErrorCode::UNSUPPORTED_VERSION
                                | ErrorCode::UNKNOWN_CONTROLLER
                                | ErrorCode::INVALID_CONFIG
                        ) =>
                    {
                        return Err(LinkError::Handshake(format!(
                            "the controller rejected the handshake: {}",
                            describe_report(&report)
                        )))
                    }
                    // Leftovers of an earlier session, or line noise while the board boots.
                    Ok(_) => self.counters.discarded += 1,
                    Err(_) => self.counters.corrupt_frames += 1,
                }
            }
        }
        Err(LinkError::Timeout(format!(
            "the controller did not answer the handshake ({HANDSHAKE_ATTEMPTS} attempts, {} ms \
             each; {} corrupt frames received): is the firmware flashed and running, and the \
             baud rate right?{}",
            timeout.as_millis(),
            self.counters.corrupt_frames,
            self.stream.failure_context()
        )))
    }

    fn exchange(&mut self, sample: &PlantSample) -> Result<Exchange, LinkError> {
        match self.pacing {
            Pacing::Lockstep => self.lockstep_exchange(sample),
            Pacing::RealTime => match self.pipelined_origin_um {
                Some(origin_um) => self.pipelined_real_time_exchange(sample, origin_um),
                None => self.real_time_exchange(sample),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::mpsc::{channel, Receiver, RecvTimeoutError, Sender};
    use stewart_control::pid::PidConfig;
    use stewart_control::ControllerConfig;
    use stewart_protocol::ControllerSession;

    /// An in-memory stream whose far end is the controller's session on a thread; `corrupt`
    /// picks the controller → plant frames (by index) whose first byte is flipped.
    struct Loopback {
        to_controller: Sender<Vec<u8>>,
        from_controller: Receiver<Vec<u8>>,
        pending: Vec<u8>,
        /// `(n, pause)`: reply n (0 = the first one received) is handed over late and split:
        /// its first read returns after `pause` with its first two bytes only (the plant thread
        /// descheduled while the whole reply sits in the buffer).
        stall_reply: Option<(usize, Duration)>,
        replies_received: usize,
        /// An undecodable frame (bad CRC) arrives just before every reply.
        garbage_before_replies: bool,
        /// This reply (0 = the first one received) is lost on the way.
        lose_reply: Option<usize>,
    }

    /// `delay` holds back the reply to one sample (by sequence), and with it every later reply.
    fn loopback(
        corrupt: fn(usize) -> bool,
        silent_after_frames: usize,
        delay: Option<(u16, Duration)>,
    ) -> Loopback {
        let (to_controller, controller_rx) = channel::<Vec<u8>>();
        let (controller_tx, from_controller) = channel::<Vec<u8>>();
        std::thread::spawn(move || {
            let mut session = ControllerSession::new();
            let mut decoder = FrameDecoder::new();
            let mut frame = [0u8; MAX_FRAME_BYTES];
            let mut replies = 0usize;
            let mut seen = 0usize;
            while let Ok(bytes) = controller_rx.recv() {
                for byte in bytes {
                    let Some(result) = decoder.feed(byte) else {
                        continue;
                    };
                    seen += 1;
                    if seen > silent_after_frames {
                        continue;
                    }
                    // A clock that advances 7 µs per reading: 7 µs of compute per update.
                    let mut now_us = 0u32;
                    let clock = || {
                        now_us += 7;
                        now_us
                    };
                    let sequence = match &result {
                        Ok(Message::PlantSample(sample)) => Some(sample.sequence),
                        Ok(Message::CompactSample(sample)) => Some(u16::from(sample.sequence)),
                        _ => None,
                    };
                    if let (Some(sequence), Some((k, pause))) = (sequence, delay) {
                        if sequence == k {
                            std::thread::sleep(pause);
                        }
                    }
                    let reply = match result {
                        Ok(message) => session.handle(&message, clock),
                        Err(error) => session.handle_decode_error(&error),
                    };
                    if let Some(reply) = reply {
                        let len = encode_frame(&reply, &mut frame).unwrap();
                        let mut out = frame[..len].to_vec();
                        if corrupt(replies) {
                            out[1] ^= 0x10;
                        }
                        replies += 1;
                        if controller_tx.send(out).is_err() {
                            return;
                        }
                    }
                }
            }
        });
        Loopback {
            to_controller,
            from_controller,
            pending: Vec::new(),
            stall_reply: None,
            replies_received: 0,
            garbage_before_replies: false,
            lose_reply: None,
        }
    }

    impl ByteStream for Loopback {
        fn send(&mut self, bytes: &[u8]) -> io::Result<()> {
            self.to_controller
                .send(bytes.to_vec())
                .map_err(|_| io::Error::from(io::ErrorKind::BrokenPipe))
        }
        fn receive(&mut self, buffer: &mut [u8], timeout: Duration) -> io::Result<usize> {
            let mut limit = buffer.len();
            if self.pending.is_empty() {
                match self.from_controller.recv_timeout(timeout) {
                    Ok(bytes) if self.garbage_before_replies => {
                        self.pending = [0x05, 0x20, 0x11, 0x22, 0x33, 0x00].to_vec();
                        self.pending.extend_from_slice(&bytes);
                    }
                    Ok(bytes) => self.pending = bytes,
                    Err(RecvTimeoutError::Timeout) => return Ok(0),
                    Err(RecvTimeoutError::Disconnected) => {
                        return Err(io::ErrorKind::UnexpectedEof.into())
                    }
                }
                if self.lose_reply == Some(self.replies_received) {
                    self.replies_received += 1;
                    self.pending.clear();
                    return Ok(0);
                }
                if let Some((n, pause)) = self.stall_reply {
                    if n == self.replies_received {
                        std::thread::sleep(pause);
                        limit = 2;
                    }
                }
                self.replies_received += 1;
            }
            let n = self.pending.len().min(limit);
            buffer[..n].copy_from_slice(&self.pending[..n]);
            self.pending.drain(..n);
            Ok(n)
        }
        fn discard_input(&mut self) -> io::Result<()> {
            self.pending.clear();
            while self.from_controller.try_recv().is_ok() {}
            Ok(())
        }
    }

    fn handshake(pacing: Pacing, period_us: u32) -> Handshake {
        Handshake {
            period_us,
            pacing,
            pose_stream: false,
            controller: ControllerConfig::Pid(PidConfig::new(250.0, 40.0, 1.5, 0.006667)),
        }
    }

    fn sample(k: u16) -> PlantSample {
        PlantSample::from_si(k, f64::from(k) * 0.006667, &[0.25; 6], &[0.251; 6])
    }

    /// The commands the controller's session gives for samples 0..n, computed in-process.
    fn reference_commands(n: u16) -> Vec<Command> {
        let mut session = ControllerSession::new();
        session.handle(&Message::Handshake(handshake(Pacing::Lockstep, 6667)), || 0);
        (0..n)
            .map(|k| {
                let mut now_us = 0u32;
                let clock = || {
                    now_us += 7;
                    now_us
                };
                match session.handle(&Message::PlantSample(sample(k)), clock) {
                    Some(Message::Command(c)) => c,
                    other => panic!("no command: {other:?}"),
                }
            })
            .collect()
    }

    #[test]
    fn corrupted_replies_are_retransmitted_and_the_commands_stay_exact() {
        // Every 5th reply corrupted (the ack is reply 0: the handshake is retried too).
        let mut link = PlantSession::new(loopback(|i| i % 5 == 0, usize::MAX, None));
        link.handshake(&handshake(Pacing::Lockstep, 6667)).unwrap();
        let expected = reference_commands(40);
        for (k, expected) in expected.iter().enumerate() {
            let exchange = link.exchange(&sample(k as u16)).unwrap();
            assert_eq!(&exchange.command, expected, "sample {k}");
            assert_eq!(exchange.timing.compute_s, 7e-6);
        }
        let counters = link.counters();
        assert!(counters.retransmissions >= 7, "{counters:?}");
        assert!(counters.corrupt_frames >= 7, "{counters:?}");
    }

    /// PROTOCOL.md §5.4: a corrupted frame costs only itself. A garbage frame ahead of every
    /// reply is counted and dropped, and the Command behind it is taken without a retransmission.
    #[test]
    fn a_garbage_frame_before_each_reply_is_dropped_not_retransmitted() {
        let mut link = PlantSession::new(loopback(|_| false, usize::MAX, None));
        link.stream.garbage_before_replies = true;
        link.handshake(&handshake(Pacing::Lockstep, 6667)).unwrap();
        let expected = reference_commands(10);
        for (k, expected) in expected.iter().enumerate() {
            let exchange = link.exchange(&sample(k as u16)).unwrap();
            assert_eq!(&exchange.command, expected, "sample {k}");
        }
        let counters = link.counters();
        assert_eq!(counters.retransmissions, 0, "{counters:?}");
        // One ahead of the ack (the handshake resets the counters first), one per sample.
        assert_eq!(counters.corrupt_frames, 11, "{counters:?}");
    }

    /// Every reply corrupted: the error says what happened to each of the four sends.
    #[test]
    fn the_retransmission_error_says_what_each_send_met() {
        let mut link = PlantSession::new(loopback(|i| i > 0, usize::MAX, None));
        link.handshake(&handshake(Pacing::Lockstep, 1000)).unwrap();
        let error = link.exchange(&sample(0)).unwrap_err();
        assert!(
            error.to_string().contains(
                "of the 4 sends, 4 got no valid Command within 200 ms and 0 were answered with \
                 Error 6"
            ),
            "{error}"
        );
        assert!(
            error.to_string().contains("4 undecodable frames received"),
            "{error}"
        );
    }

    /// Bytes from the controller arrive `latency` after the plant's last send, as over a slow
    /// wire; `sends` counts the plant's writes.
    struct SlowWire {
        inner: Loopback,
        latency: Duration,
        sent_at: Instant,
        sends: usize,
    }

    impl ByteStream for SlowWire {
        fn send(&mut self, bytes: &[u8]) -> io::Result<()> {
            self.sent_at = Instant::now();
            self.sends += 1;
            self.inner.send(bytes)
        }
        fn receive(&mut self, buffer: &mut [u8], timeout: Duration) -> io::Result<usize> {
            let start = Instant::now();
            let arrives = self.sent_at + self.latency;
            if start + timeout < arrives {
                std::thread::sleep(timeout);
                return Ok(0);
            }
            std::thread::sleep(arrives.saturating_duration_since(start));
            self.inner
                .receive(buffer, timeout.saturating_sub(start.elapsed()))
        }
        fn discard_input(&mut self) -> io::Result<()> {
            self.inner.discard_input()
        }
    }

    /// At 1200 baud the Reset and handshake bytes and an answer as long take longer on the wire
    /// than the 500 ms floor of the wait: with the baud known, an answer 700 ms after the
    /// handshake is taken at the first attempt (with the fixed 500 ms, every attempt gave up
    /// and sent Reset and the handshake again, and after eleven the run failed). A socket keeps
    /// the floor.
    #[test]
    fn the_handshake_wait_covers_the_wire_time_at_a_low_baud() {
        let latency = Duration::from_millis(700);
        let mut link = PlantSession::new(SlowWire {
            inner: loopback(|_| false, usize::MAX, None),
            latency,
            sent_at: Instant::now(),
            sends: 0,
        });
        link.set_baud(1200);
        let started = Instant::now();
        link.handshake(&handshake(Pacing::Lockstep, 1000)).unwrap();
        assert!(started.elapsed() >= latency);
        assert_eq!(
            link.stream.sends, 2,
            "one attempt: Reset, then the handshake"
        );

        let socket = PlantSession::new(loopback(|_| false, usize::MAX, None));
        assert_eq!(socket.handshake_timeout(1000), HANDSHAKE_TIMEOUT);
    }

    /// At 1200 baud a lockstep v1 round trip takes 567 ms on the wire (68 bytes of 10 bits), longer
    /// than the 200 ms floor of the wait: with the baud known, a command that comes back after
    /// 300 ms is taken without a retransmission; without it (a socket), the sample is sent again.
    #[test]
    fn the_lockstep_command_wait_covers_the_wire_time_at_a_low_baud() {
        let slow = || loopback(|_| false, usize::MAX, Some((0, Duration::from_millis(300))));
        let mut link = PlantSession::new(slow());
        link.set_baud(1200);
        link.handshake(&handshake(Pacing::Lockstep, 1000)).unwrap();
        let wire_s = super::super::timing::wire_bytes_per_round_trip() as f64 * 10.0 / 1200.0;
        assert!(wire_s > 0.3, "the reply comes back within the wire time");
        assert!(link.command_timeout().as_secs_f64() >= 4.0 * wire_s);
        let exchange = link.exchange(&sample(0)).unwrap();
        assert_eq!(link.counters().retransmissions, 0, "{exchange:?}");
        assert!(exchange.timing.round_trip_s >= 0.3, "{exchange:?}");

        let mut socket = PlantSession::new(slow());
        socket
            .handshake(&handshake(Pacing::Lockstep, 1000))
            .unwrap();
        assert_eq!(socket.command_timeout(), MIN_COMMAND_TIMEOUT);
        socket.exchange(&sample(0)).unwrap();
        assert_eq!(socket.counters().retransmissions, 1);
    }

    /// PROTOCOL.md §5.3: in real time, a controller silent for max(200 ms, 20 · period) has
    /// stopped answering and the run fails; shorter gaps are misses.
    #[test]
    fn real_time_fails_once_the_controller_is_silent_for_the_timeout() {
        // Reset, handshake, 5 samples answered, then nothing.
        let mut link = PlantSession::new(loopback(|_| false, 7, None));
        link.handshake(&handshake(Pacing::RealTime, 5000)).unwrap();
        let started = Instant::now();
        let mut k = 0;
        let error = loop {
            match link.exchange(&sample(k)) {
                Ok(_) => k += 1,
                Err(error) => break error,
            }
        };
        assert!(
            error.to_string().contains("stopped answering in real time"),
            "{error}"
        );
        assert!(started.elapsed() >= MIN_COMMAND_TIMEOUT);
        // 5 answered (k = 0…4, the last at ~20 ms), then 200 ms of silence: sample 44's deadline
        // at 225 ms is the first past it (later on a loaded host, where samples leave late).
        assert!((43..=60).contains(&k), "failed at sample {k}");
    }

    #[test]
    fn a_silent_controller_fails_the_run_after_three_retransmissions() {
        // Reset, handshake, 3 samples answered, then nothing.
        let mut link = PlantSession::new(loopback(|_| false, 5, None));
        link.handshake(&handshake(Pacing::Lockstep, 1000)).unwrap();
        for k in 0..3 {
            link.exchange(&sample(k)).unwrap();
        }
        let started = Instant::now();
        let error = link.exchange(&sample(3)).unwrap_err();
        assert!(
            error.to_string().contains("after 3 retransmissions"),
            "{error}"
        );
        assert_eq!(link.counters().retransmissions, 3);
        // Four waits of max(200 ms, 20 · 1 ms).
        assert!(started.elapsed() >= MIN_COMMAND_TIMEOUT * 4);
    }

    #[test]
    fn a_controller_that_never_answers_fails_the_handshake_with_advice() {
        let mut link = PlantSession::new(loopback(|_| false, 0, None));
        let error = link
            .handshake(&handshake(Pacing::Lockstep, 6667))
            .unwrap_err();
        assert!(
            error.to_string().contains("did not answer the handshake"),
            "{error}"
        );
        assert!(error.to_string().contains("11 attempts"), "{error}");
    }

    #[test]
    fn real_time_applies_commands_and_measures_the_schedule() {
        let mut link = PlantSession::new(loopback(|_| false, usize::MAX, None));
        link.handshake(&handshake(Pacing::RealTime, 5000)).unwrap();
        let started = Instant::now();
        let expected = reference_commands(20);
        let mut applied: Option<Command> = None;
        let mut misses = 0;
        for (k, expected) in expected.iter().enumerate() {
            let exchange = link.exchange(&sample(k as u16)).unwrap();
            assert!(exchange.timing.jitter_s >= 0.0);
            if exchange.timing.round_trip_s.is_nan() {
                // A miss (a loaded host): the newest command so far is held.
                misses += 1;
                assert!(applied.is_none_or(|a| a == exchange.command));
            } else {
                assert_eq!(&exchange.command, expected);
                applied = Some(exchange.command);
            }
            assert_eq!(exchange.timing.misses, misses);
        }
        // Sample 19 leaves no earlier than 19 periods after sample 0.
        assert!(started.elapsed() >= Duration::from_micros(19 * 5000));
    }

    /// Period 50 ms; the reply to sample 3 comes 125 ms late (and 4's and 5's behind it): samples
    /// 3 and 4 are misses that hold command 2, the late commands 3 and 4 arrive while sample 5
    /// waits and are superseded by command 5.
    #[test]
    fn real_time_misses_hold_the_newest_command() {
        let delay = Some((3, Duration::from_millis(125)));
        let mut link = PlantSession::new(loopback(|_| false, usize::MAX, delay));
        link.handshake(&handshake(Pacing::RealTime, 50_000))
            .unwrap();
        let expected = reference_commands(8);
        let applied: Vec<Exchange> = (0..8).map(|k| link.exchange(&sample(k)).unwrap()).collect();
        let sequences: Vec<u16> = applied.iter().map(|e| e.command.sequence).collect();
        assert_eq!(sequences, [0, 1, 2, 2, 2, 5, 6, 7]);
        assert_eq!(applied[3].command, expected[2]);
        assert_eq!(applied[5].command, expected[5]);
        let misses: Vec<u32> = applied.iter().map(|e| e.timing.misses).collect();
        assert_eq!(misses, [0, 0, 0, 1, 2, 2, 2, 2]);
        // Commands 3 and 4 came after their deadlines; samples 3 and 4 (47 bytes each) were
        // still unanswered at theirs.
        let late: Vec<u32> = applied.iter().map(|e| e.timing.late_commands).collect();
        assert_eq!(late, [0, 0, 0, 0, 0, 2, 2, 2]);
        let backlog: Vec<u32> = applied.iter().map(|e| e.timing.backlog_bytes).collect();
        assert_eq!(backlog, [0, 0, 0, 47, 94, 0, 0, 0]);
        assert!(applied[3].timing.round_trip_s.is_nan());
        assert!(applied[5].timing.round_trip_s < 0.05);
        // The late commands were received and superseded, not counted as discarded.
        assert_eq!(link.counters().discarded, 0);
    }

    /// Period 50 ms; the command to sample 3 is back at once but the plant thread reads it only
    /// 60 ms later, past the deadline, and in two parts: it was in the buffer at the deadline, so
    /// it arrived in time and is applied, not counted as a miss.
    #[test]
    fn real_time_commands_buffered_by_the_deadline_are_not_misses() {
        let mut link = PlantSession::new(loopback(|_| false, usize::MAX, None));
        link.handshake(&handshake(Pacing::RealTime, 50_000))
            .unwrap();
        // Count from here: reply k answers sample k.
        link.stream.replies_received = 0;
        link.stream.stall_reply = Some((3, Duration::from_millis(60)));
        let expected = reference_commands(5);
        for (k, expected) in expected.iter().enumerate() {
            let exchange = link.exchange(&sample(k as u16)).unwrap();
            assert_eq!(&exchange.command, expected, "sample {k}");
            assert_eq!(exchange.timing.misses, 0, "sample {k}");
        }
    }

    /// PROTOCOL.md §13.6 in real time: `set_up` spoils one reply; returns the commands
    /// applied in periods 0..8 (by the plant's sequence; 65535 = the initial zero volts) and the
    /// counters. Period 50 ms: the command of sample k is due before sample k+2 leaves.
    fn pipelined_run(set_up: impl FnOnce(&mut Loopback)) -> (Vec<u16>, LinkCounters) {
        let mut stream = loopback(|_| false, usize::MAX, None);
        set_up(&mut stream);
        let mut link = PlantSession::new(stream);
        link.set_pipelined(Some(230_000));
        link.handshake(&handshake(Pacing::RealTime, 50_000))
            .unwrap();
        let applied = (0..8)
            .map(|k| link.exchange(&sample(k)).unwrap().command.sequence)
            .collect();
        (applied, link.counters())
    }

    #[test]
    fn pipelined_applies_each_command_one_period_late() {
        let (applied, counters) = pipelined_run(|_| {});
        assert_eq!(applied, [65535, 0, 1, 2, 3, 4, 5, 6]);
        assert_eq!(
            (counters.misses, counters.late_commands),
            (0, 0),
            "{counters:?}"
        );
    }

    /// Reply 3 (the ack is reply 0: command 2) lost: period 3 misses and holds command 1.
    #[test]
    fn pipelined_lost_command_is_a_miss_that_holds_the_newest() {
        let (applied, counters) = pipelined_run(|s| s.lose_reply = Some(3));
        assert_eq!(applied, [65535, 0, 1, 1, 3, 4, 5, 6]);
        assert_eq!(
            (counters.misses, counters.late_commands),
            (1, 0),
            "{counters:?}"
        );
        assert_eq!(counters.corrupt_frames, 0, "{counters:?}");
    }

    /// Reply 3 corrupted: counted as a corrupt frame, and period 3 misses as for a lost one.
    #[test]
    fn pipelined_corrupted_command_is_counted_and_missed() {
        let stream = loopback(|i| i == 3, usize::MAX, None);
        let mut link = PlantSession::new(stream);
        link.set_pipelined(Some(230_000));
        link.handshake(&handshake(Pacing::RealTime, 50_000))
            .unwrap();
        let applied: Vec<u16> = (0..8)
            .map(|k| link.exchange(&sample(k)).unwrap().command.sequence)
            .collect();
        let counters = link.counters();
        assert_eq!(applied, [65535, 0, 1, 1, 3, 4, 5, 6]);
        assert_eq!(
            (counters.misses, counters.corrupt_frames),
            (1, 1),
            "{counters:?}"
        );
    }

    /// The controller holds sample 3 for 125 ms: command 3 arrives at ~275 ms, after its
    /// deadline (sample 5 at 250 ms): period 4 misses (holds command 2), command 3 is counted
    /// late, and command 4 (due at 300 ms) is in time for period 5.
    #[test]
    fn pipelined_late_command_is_counted_and_superseded() {
        let delay = Some((3, Duration::from_millis(125)));
        let mut link = PlantSession::new(loopback(|_| false, usize::MAX, delay));
        link.set_pipelined(Some(230_000));
        link.handshake(&handshake(Pacing::RealTime, 50_000))
            .unwrap();
        let applied: Vec<u16> = (0..8)
            .map(|k| link.exchange(&sample(k)).unwrap().command.sequence)
            .collect();
        let counters = link.counters();
        assert_eq!(applied, [65535, 0, 1, 2, 2, 4, 5, 6]);
        assert_eq!(
            (counters.misses, counters.late_commands),
            (1, 1),
            "{counters:?}"
        );
    }

    /// A real-time sample leaves when it is due, not a timer's latency later: the median
    /// lateness of 50 waits is below 20 µs (a plain sleep is later than that by the kernel's
    /// 50 µs timer slack alone under the normal scheduler, and by the wake-up latency of a VM's
    /// timer under SCHED_FIFO).
    #[test]
    fn a_wait_for_the_next_sample_ends_when_it_is_due() {
        let mut late: Vec<Duration> = (0..50)
            .map(|_| {
                let due = Instant::now() + Duration::from_micros(700);
                wait_until(due);
                let now = Instant::now();
                assert!(now >= due);
                now - due
            })
            .collect();
        late.sort();
        assert!(late[25] < Duration::from_micros(20), "{late:?}");
    }

    #[test]
    fn sequence_order_wraps() {
        assert!(is_newer(1, 0));
        assert!(is_newer(0, 65535));
        assert!(!is_newer(5, 5));
        assert!(!is_newer(4, 5));
    }
}
