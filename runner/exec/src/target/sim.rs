//! The `sim` target: the controller's own session state machine (`stewart_protocol::
//! ControllerSession`, the code the firmware runs) in-process. The messages are the wire
//! messages (lengths in µm, voltages in mV, time in µs), so the controller sees exactly the
//! quantised numbers it would see over a UART, and `sim` and `qemu` agree bit for bit.
//!
//! The handshake goes through `encode_frame` → `decode_frame_in_place` (its controller
//! configuration is where the codec has work to do: f32 gains, kinds, limits). The per-sample
//! PlantSample and Command are handed to the session as they are: they hold only wire integers,
//! and the protocol proves that every message survives the codec unchanged
//! (`firmware/protocol/tests/streams.rs`, `every_message_round_trips`), so framing them would
//! cost about half a microsecond per sample and change nothing. The test below runs a
//! closed loop both ways and compares every command.

use super::{ControllerLink, Exchange, ExchangeTiming, LinkError};
use stewart_protocol::pipelined::{self, CompactSample, PipelinedHandshake};
use stewart_protocol::{
    decode_frame_in_place, encode_frame, Command, ControllerSession, Handshake, HandshakeAck,
    Message, PlantSample, MAX_FRAME_BYTES,
};

pub struct SimLink {
    session: ControllerSession,
    period_s: f64,
    frame: [u8; MAX_FRAME_BYTES],
    /// The pipelined mode (PROTOCOL.md §13): the leg origin, µm.
    pipelined_origin_um: Option<i32>,
    /// Pipelined: samples sent since the handshake, and the command that waits one period.
    samples_sent: u64,
    delayed: Option<Command>,
}

impl SimLink {
    /// Lockstep v1.
    pub fn new(period_s: f64) -> Self {
        Self::with_mode(period_s, None)
    }

    /// Lockstep v1, or the pipelined mode when `pipelined_origin_um` is given.
    pub fn with_mode(period_s: f64, pipelined_origin_um: Option<i32>) -> Self {
        SimLink {
            session: ControllerSession::new(),
            period_s,
            frame: [0; MAX_FRAME_BYTES],
            pipelined_origin_um,
            samples_sent: 0,
            delayed: None,
        }
    }

    /// Pipelined (PROTOCOL.md §13.4): sample k goes through the wire as a CompactSample, its
    /// command comes back through the wire and is applied one period later; period 0 gets 0 V.
    fn pipelined_exchange(
        &mut self,
        sample: &PlantSample,
        origin_um: i32,
    ) -> Result<Command, LinkError> {
        let count = self.samples_sent;
        self.samples_sent += 1;
        let compact = CompactSample::from_sample(sample, pipelined::sequence_of(count), origin_um);
        let command = match self.round_trip(&Message::CompactSample(compact))? {
            Some(Message::CompactCommand(command)) => command.to_command(sample.sequence),
            Some(Message::Error(report)) => {
                return Err(LinkError::Protocol(format!(
                    "controller error on sample {}: {} ({})",
                    sample.sequence,
                    report.code.name(),
                    report.text()
                )))
            }
            other => {
                return Err(LinkError::Protocol(format!(
                    "unexpected reply to sample {}: {other:?}",
                    sample.sequence
                )))
            }
        };
        Ok(self.delayed.replace(command).unwrap_or(Command {
            sequence: sample.sequence.wrapping_sub(1),
            voltage_mv: [0; 6],
            compute_time_us: 0,
        }))
    }

    /// Sends `message` through the wire format and returns what arrives on the other side.
    fn through_wire(&mut self, message: &Message) -> Result<Message, LinkError> {
        let len = encode_frame(message, &mut self.frame).map_err(|e| {
            LinkError::Codec(format!(
                "cannot encode {:?} frame: {e}",
                message.type_byte()
            ))
        })?;
        // The frame ends with its 0x00 delimiter; the decoder takes the bytes before it.
        decode_frame_in_place(&mut self.frame[..len - 1])
            .map_err(|e| LinkError::Codec(format!("frame failed to decode: {e}")))
    }

    /// One message to the controller, its reply (if any) back to the plant.
    fn round_trip(&mut self, message: &Message) -> Result<Option<Message>, LinkError> {
        let received = self.through_wire(message)?;
        // Simulation time only: the controller's compute-time clock reads 0.
        match self.session.handle(&received, || 0) {
            None => Ok(None),
            Some(reply) => self.through_wire(&reply).map(Some),
        }
    }
}

impl ControllerLink for SimLink {
    fn handshake(&mut self, handshake: &Handshake) -> Result<HandshakeAck, LinkError> {
        self.samples_sent = 0;
        self.delayed = None;
        let message = match self.pipelined_origin_um {
            Some(leg_origin_um) => Message::PipelinedHandshake(PipelinedHandshake {
                base: handshake.clone(),
                leg_origin_um,
            }),
            None => Message::Handshake(handshake.clone()),
        };
        match self.round_trip(&message)? {
            Some(Message::HandshakeAck(ack)) | Some(Message::PipelinedAck(ack)) => Ok(ack),
            Some(Message::Error(report)) => Err(LinkError::Handshake(format!(
                "controller rejected the handshake: {} ({})",
                report.code.name(),
                report.text()
            ))),
            other => Err(LinkError::Handshake(format!(
                "unexpected reply to the handshake: {other:?}"
            ))),
        }
    }

    fn exchange(&mut self, sample: &PlantSample) -> Result<Exchange, LinkError> {
        if let Some(origin_um) = self.pipelined_origin_um {
            let command = self.pipelined_exchange(sample, origin_um)?;
            return Ok(Exchange {
                command,
                timing: ExchangeTiming {
                    period_s: self.period_s,
                    round_trip_s: 0.0,
                    compute_s: 0.0,
                    ..ExchangeTiming::default()
                },
            });
        }
        // Simulation time only: the controller's compute-time clock reads 0.
        match self.session.handle(&Message::PlantSample(*sample), || 0) {
            Some(Message::Command(command)) => Ok(Exchange {
                command,
                timing: ExchangeTiming {
                    period_s: self.period_s,
                    round_trip_s: 0.0,
                    compute_s: f64::from(command.compute_time_us) * 1e-6,
                    ..ExchangeTiming::default()
                },
            }),
            Some(Message::Error(report)) => Err(LinkError::Protocol(format!(
                "controller error on sample {}: {} ({})",
                sample.sequence,
                report.code.name(),
                report.text()
            ))),
            other => Err(LinkError::Protocol(format!(
                "unexpected reply to sample {}: {other:?}",
                sample.sequence
            ))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use stewart_protocol::{Command, Pacing};

    fn handshake() -> Handshake {
        let config = stewart_scenario::scenario::load_text(
            std::path::Path::new("inline.yaml"),
            "name: t\nduration_s: 0.01\ncontroller: {kind: pid, period_s: 0.001, kp: 20000, ki: 200000, kd: 40}\nreference: {}\n",
        )
        .expect("a valid scenario")
        .controller;
        Handshake {
            period_us: 1000,
            pacing: Pacing::Lockstep,
            pose_stream: false,
            controller: config,
        }
    }

    /// The commands of a closed loop of samples (an oscillating leg error, with a sequence
    /// number that wraps) are the same whether the samples and commands are framed or not.
    #[test]
    fn direct_samples_give_the_commands_of_framed_ones() {
        let mut direct = SimLink::new(1e-3);
        let mut framed = SimLink::new(1e-3);
        direct.handshake(&handshake()).expect("handshake");
        framed.handshake(&handshake()).expect("handshake");
        let mut distinct = std::collections::BTreeSet::new();
        for k in 0..3000u32 {
            let t_s = f64::from(k) * 1e-3;
            let measured_m: [f64; 6] =
                std::array::from_fn(|i| 0.2831 + 2e-4 * (t_s * 7.0 + i as f64).sin());
            let sample = PlantSample::from_si((k + 65000) as u16, t_s, &measured_m, &[0.2831; 6]);
            let expected = match framed.round_trip(&Message::PlantSample(sample)) {
                Ok(Some(Message::Command(command))) => command,
                other => panic!("framed reply {other:?}"),
            };
            let got: Command = direct.exchange(&sample).expect("exchange").command;
            assert_eq!(got, expected, "sample {k}");
            distinct.insert(got.voltage_mv);
        }
        assert!(distinct.len() > 100, "the loop must exercise many commands");
    }
}
