//! Plant ↔ controller wire protocol for UART links (byte-level spec: `PROTOCOL.md`).
//!
//! A frame is `COBS(payload ‖ CRC-16/CCITT-FALSE LE) ‖ 0x00`; the payload is a type byte and
//! fixed little-endian fields. Lengths travel as signed 24-bit µm, time as u32 µs, voltages as
//! i16 mV: a lockstep round trip (sample + command) is 68 bytes on the wire, 169 Hz at 115200 8N1.
//!
//! - [`encode_frame`] / [`FrameDecoder`] — frames to bytes and a streaming, resynchronising decoder.
//! - [`quant`] — the SI ↔ wire conversions, deterministic so that `sim` and firmware see
//!   bit-identical inputs.
//! - [`SequenceTracker`] — duplicate / gap / out-of-order classification.
//! - [`ControllerSession`] — the controller side's state machine (handshake, samples, reset).
//!
//! One lockstep period as the plant (runner) and the controller (firmware, or `sim` in-process)
//! see it; `sim` runs exactly these bytes through the same decoder and session:
//! ```
//! use stewart_protocol::stewart_control::{pid::PidConfig, ControllerConfig};
//! use stewart_protocol::*;
//!
//! let mut wire = [0u8; MAX_FRAME_BYTES];
//! let mut controller_rx = FrameDecoder::new();
//! let mut session = ControllerSession::new();
//! let mut clock_us = || 0u32; // the firmware passes its microsecond timer
//! let mut exchange = |message: &Message, session: &mut ControllerSession| {
//!     let len = encode_frame(message, &mut wire).unwrap();
//!     let received = wire[..len].iter().find_map(|&b| controller_rx.feed(b)).unwrap();
//!     match received {
//!         Ok(message) => session.handle(&message, &mut clock_us),
//!         Err(error) => session.handle_decode_error(&error),
//!     }
//! };
//! let handshake = Message::Handshake(Handshake {
//!     period_us: 6667,
//!     pacing: Pacing::Lockstep,
//!     pose_stream: false,
//!     controller: ControllerConfig::Pid(PidConfig::new(250.0, 40.0, 1.5, 0.006667)),
//! });
//! assert!(matches!(exchange(&handshake, &mut session), Some(Message::HandshakeAck(_))));
//! let sample = PlantSample::from_si(0, 0.0, &[0.25; 6], &[0.251; 6]);
//! let Some(Message::Command(command)) = exchange(&Message::PlantSample(sample), &mut session)
//! else { panic!("no command") };
//! let voltages_v: [f64; 6] = command.voltages_v(); // what the plant applies for one period
//! assert!(voltages_v[0] > 0.0);
//! ```
#![no_std]
#![forbid(unsafe_code)]

#[cfg(any(test, feature = "std"))]
extern crate std;

pub mod cobs;
pub mod crc;
pub mod frame;
pub mod message;
pub mod pipelined;
pub mod quant;
pub mod sequence;
pub mod session;

pub use frame::{
    decode_frame_in_place, decode_payload, encode_frame, DecodeError, FrameDecoder, MAX_FRAME_BYTES,
};
pub use message::{
    Command, EncodeError, ErrorCode, ErrorReport, Handshake, HandshakeAck, Message, Pacing,
    PlantPose, PlantSample, PROTOCOL_VERSION,
};
pub use pipelined::{CompactCommand, CompactSample, PipelinedHandshake};
pub use sequence::{SequenceError, SequenceTracker};
pub use session::ControllerSession;
pub use stewart_control;
