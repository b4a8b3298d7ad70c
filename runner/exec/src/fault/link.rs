//! Link faults as a wrapper around any [`ControllerLink`] (so `sim`, `qemu` and `serial` get
//! the same faults): frames dropped, corrupted or delayed in either direction, and the plant
//! side's recovery of PROTOCOL.md §5.4: a lost, late (past the lockstep timeout
//! `max(200 ms, 20·period)`) or corrupted Command (dropped by the plant, which then waits out
//! the timeout), or a PlantSample the controller answers with Error 6 (at once) all make the
//! plant retransmit PlantSample k unchanged; the controller answers a
//! retransmission with its stored Command (§5.2, exercised in the wrapped link). A corrupted
//! frame really is the encoded frame with bits flipped, run through the protocol's
//! `FrameDecoder` (COBS, length and CRC-16 checks, resynchronisation on the next 0x00).

use super::{FaultCounts, FaultEvent};
use crate::target::{ControllerLink, Exchange, LinkError};
use stewart_protocol::{
    encode_frame, FrameDecoder, Handshake, HandshakeAck, Message, PlantSample, MAX_FRAME_BYTES,
};
use stewart_scenario::fault::rng::{Rng, Stream};
use stewart_scenario::fault::{LinkFault, LinkFaults};

/// Retransmissions of one PlantSample before the run fails (PROTOCOL.md §5.4).
pub const MAX_RETRANSMISSIONS: u32 = 3;
/// The shortest lockstep wait for a Command, s (§5.4).
pub const MIN_COMMAND_TIMEOUT_S: f64 = 0.2;

/// What became of one frame on the faulty wire.
enum Transit {
    /// Arrived (possibly a different message, when a corruption slipped past the CRC),
    /// `late_s` after it was sent.
    Arrived(Box<Message>, f64),
    /// Never arrived, or arrived after the timeout: the plant waited the full timeout.
    TimedOut,
    /// Arrived broken: the receiver's decoder rejected it (a PlantSample gets Error 6 and goes
    /// again at once; a Command is dropped and the plant waits out the timeout).
    Rejected,
}

/// A [`ControllerLink`] whose frames suffer the scenario's link faults.
pub struct FaultyLink<'a> {
    inner: &'a mut dyn ControllerLink,
    faults: &'a LinkFaults,
    rng: Rng,
    decoder: FrameDecoder,
    frame: [u8; MAX_FRAME_BYTES],
    timeout_s: f64,
    /// Index k of the next sample (the link counts them; sequence numbers wrap at 2¹⁶).
    sample_index: u64,
    now_s: f64,
    period_s: f64,
    pub counts: FaultCounts,
    pub events: Vec<FaultEvent>,
}

impl<'a> FaultyLink<'a> {
    pub fn new(
        inner: &'a mut dyn ControllerLink,
        faults: &'a LinkFaults,
        seed: u64,
        period_s: f64,
    ) -> Self {
        FaultyLink {
            inner,
            faults,
            rng: Rng::new(seed, Stream::Link),
            decoder: FrameDecoder::new(),
            frame: [0; MAX_FRAME_BYTES],
            timeout_s: MIN_COMMAND_TIMEOUT_S.max(20.0 * period_s),
            sample_index: 0,
            now_s: 0.0,
            period_s,
            counts: FaultCounts::default(),
            events: Vec::new(),
        }
    }

    /// Whether `fault` hits this frame: scheduled on a first transmission, or by chance. The
    /// random number is drawn for every frame the fault could hit, so the stream (and hence the
    /// run) does not depend on which earlier faults fired.
    fn fires(&mut self, fault: Option<&LinkFault>, to_controller: bool, first: bool) -> bool {
        let Some(fault) = fault else { return false };
        if !fault.hits_direction(to_controller) {
            return false;
        }
        let chance = self.rng.uniform() < fault.probability;
        let scheduled = first && fault.at_samples.binary_search(&self.sample_index).is_ok();
        chance || scheduled
    }

    fn event(&mut self, kind: &'static str, detail: String, value: f64) {
        self.events.push(FaultEvent {
            t_s: self.now_s,
            kind,
            detail,
            value,
        });
    }

    /// Sends `message` over the faulty wire.
    fn transmit(
        &mut self,
        message: &Message,
        to_controller: bool,
        first: bool,
    ) -> Result<Transit, LinkError> {
        let faults = self.faults;
        let direction = if to_controller {
            "plant→controller"
        } else {
            "controller→plant"
        };
        let k = self.sample_index;
        if self.fires(faults.drop.as_ref(), to_controller, first) {
            self.counts.dropped_frames += 1;
            self.event("drop", format!("sample {k}: {direction} frame lost"), 0.0);
            return Ok(Transit::TimedOut);
        }
        let mut late_s = 0.0;
        if self.fires(faults.delay.as_ref(), to_controller, first) {
            late_s = faults.delay.as_ref().map_or(0.0, |d| d.delay_s);
            self.counts.delayed_frames += 1;
            self.event(
                "delay",
                format!("sample {k}: {direction} frame {late_s} s late"),
                late_s,
            );
            if late_s >= self.timeout_s {
                return Ok(Transit::TimedOut);
            }
        }
        let len = encode_frame(message, &mut self.frame).map_err(|e| {
            LinkError::Codec(format!(
                "cannot encode a 0x{:02x} frame: {e}",
                message.type_byte()
            ))
        })?;
        if self.fires(faults.corrupt.as_ref(), to_controller, first) {
            let bits = faults.corrupt.as_ref().map_or(1, |c| c.bits);
            // Distinct bit positions in the frame body (the closing 0x00 stays).
            let body_bits = (len as u64 - 1) * 8;
            let mut flipped: Vec<u64> = Vec::with_capacity(bits as usize);
            while flipped.len() < (bits as usize).min(body_bits as usize) {
                let bit = self.rng.below(body_bits);
                if !flipped.contains(&bit) {
                    flipped.push(bit);
                }
            }
            for &bit in &flipped {
                self.frame[(bit / 8) as usize] ^= 1 << (bit % 8);
            }
            let mut arrived = None;
            let mut rejected = 0;
            self.decoder.clear();
            for &byte in &self.frame[..len] {
                match self.decoder.feed(byte) {
                    Some(Ok(m)) => arrived = Some(m),
                    Some(Err(_)) => rejected += 1,
                    None => {}
                }
            }
            match arrived {
                Some(m) if rejected == 0 => {
                    self.counts.undetected_corruptions += 1;
                    self.event("corrupt", format!("sample {k}: {direction} frame, {bits} bit(s) flipped, NOT caught by the CRC"), f64::from(bits));
                    return Ok(Transit::Arrived(Box::new(m), late_s));
                }
                _ => {
                    self.counts.corrupted_frames += 1;
                    self.event("corrupt", format!("sample {k}: {direction} frame, {bits} bit(s) flipped, rejected by the decoder"), f64::from(bits));
                    return Ok(Transit::Rejected);
                }
            }
        }
        // An intact frame still goes through the decoder: the bytes the receiver would see.
        self.decoder.clear();
        let mut arrived = None;
        for &byte in &self.frame[..len] {
            if let Some(result) = self.decoder.feed(byte) {
                arrived = Some(result);
            }
        }
        match arrived {
            Some(Ok(m)) => Ok(Transit::Arrived(Box::new(m), late_s)),
            other => Err(LinkError::Timeout(format!(
                "an intact frame failed to decode: {other:?}"
            ))),
        }
    }
}

impl ControllerLink for FaultyLink<'_> {
    fn handshake(&mut self, handshake: &Handshake) -> Result<HandshakeAck, LinkError> {
        self.inner.handshake(handshake)
    }

    fn exchange(&mut self, sample: &PlantSample) -> Result<Exchange, LinkError> {
        if self.faults.is_empty() {
            return self.inner.exchange(sample);
        }
        self.now_s = self.sample_index as f64 * self.period_s;
        let mut waited_s = 0.0;
        let mut result = None;
        for attempt in 0..=MAX_RETRANSMISSIONS {
            if attempt > 0 {
                self.counts.retransmissions += 1;
                self.event(
                    "retransmission",
                    format!(
                        "sample {}: PlantSample sent again ({attempt} of {MAX_RETRANSMISSIONS})",
                        self.sample_index
                    ),
                    f64::from(attempt),
                );
            }
            let first = attempt == 0;
            let delivered = match self.transmit(&Message::PlantSample(*sample), true, first)? {
                Transit::Arrived(message, late_s) => match *message {
                    Message::PlantSample(s) => {
                        waited_s += late_s;
                        s
                    }
                    _ => continue,
                },
                // Lost or late: the plant waits out the timeout. Broken: Error 6 comes back.
                Transit::TimedOut => {
                    waited_s += self.timeout_s;
                    continue;
                }
                Transit::Rejected => continue,
            };
            let exchange = self.inner.exchange(&delivered)?;
            match self.transmit(&Message::Command(exchange.command), false, first)? {
                Transit::Arrived(message, late_s) => match *message {
                    Message::Command(command) if command.sequence == sample.sequence => {
                        waited_s += late_s;
                        let mut timing = exchange.timing;
                        timing.round_trip_s += waited_s;
                        // The timing record's cumulative count: the wrapped link's own
                        // retransmissions plus the injected ones.
                        timing.retransmissions = timing.retransmissions.saturating_add(
                            u32::try_from(self.counts.retransmissions).unwrap_or(u32::MAX),
                        );
                        result = Some(Exchange { command, timing });
                        break;
                    }
                    // Another sequence or type: discarded (§5.4), the sample goes again.
                    _ => {}
                },
                // A broken Command costs only itself (§5.4): the plant drops it and waits for
                // a valid one until the timeout.
                Transit::TimedOut | Transit::Rejected => waited_s += self.timeout_s,
            }
        }
        let k = self.sample_index;
        self.sample_index += 1;
        result.ok_or_else(|| {
            LinkError::Timeout(format!(
                "sample {k}: no valid Command after {MAX_RETRANSMISSIONS} retransmissions (injected link faults; PROTOCOL.md §5.4 fails the run here)"
            ))
        })
    }
}
