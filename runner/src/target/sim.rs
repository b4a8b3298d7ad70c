//! The `sim` target: the controller's own session state machine (`stewart_protocol::
//! ControllerSession`, the code the firmware runs) in-process. Every message goes through
//! `encode_frame` → `decode_frame_in_place` in both directions, so the controller sees exactly
//! the quantised numbers (µm, mV) it would see over a UART, and `sim` and `qemu` agree bit for bit.

use super::{ControllerLink, Exchange, ExchangeTiming, LinkError};
use stewart_protocol::{
    decode_frame_in_place, encode_frame, ControllerSession, Handshake, HandshakeAck, Message,
    PlantSample, MAX_FRAME_BYTES,
};

pub struct SimLink {
    session: ControllerSession,
    period_s: f64,
    frame: [u8; MAX_FRAME_BYTES],
}

impl SimLink {
    pub fn new(period_s: f64) -> Self {
        SimLink {
            session: ControllerSession::new(),
            period_s,
            frame: [0; MAX_FRAME_BYTES],
        }
    }

    /// Sends `message` through the wire format and returns what arrives on the other side.
    fn through_wire(&mut self, message: &Message) -> Result<Message, LinkError> {
        let len = encode_frame(message, &mut self.frame).map_err(|e| {
            LinkError(format!(
                "cannot encode {:?} frame: {e}",
                message.type_byte()
            ))
        })?;
        // The frame ends with its 0x00 delimiter; the decoder takes the bytes before it.
        decode_frame_in_place(&mut self.frame[..len - 1])
            .map_err(|e| LinkError(format!("frame failed to decode: {e}")))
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
        match self.round_trip(&Message::Handshake(handshake.clone()))? {
            Some(Message::HandshakeAck(ack)) => Ok(ack),
            Some(Message::Error(report)) => Err(LinkError(format!(
                "controller rejected the handshake: {} ({})",
                report.code.name(),
                report.text()
            ))),
            other => Err(LinkError(format!(
                "unexpected reply to the handshake: {other:?}"
            ))),
        }
    }

    fn exchange(&mut self, sample: &PlantSample) -> Result<Exchange, LinkError> {
        match self.round_trip(&Message::PlantSample(*sample))? {
            Some(Message::Command(command)) => Ok(Exchange {
                command,
                timing: ExchangeTiming {
                    period_s: self.period_s,
                    round_trip_s: 0.0,
                    compute_s: f64::from(command.compute_time_us) * 1e-6,
                },
            }),
            Some(Message::Error(report)) => Err(LinkError(format!(
                "controller error on sample {}: {} ({})",
                sample.sequence,
                report.code.name(),
                report.text()
            ))),
            other => Err(LinkError(format!(
                "unexpected reply to sample {}: {other:?}",
                sample.sequence
            ))),
        }
    }
}
