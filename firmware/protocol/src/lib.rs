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
#![no_std]
#![forbid(unsafe_code)]

#[cfg(any(test, feature = "std"))]
extern crate std;

pub mod cobs;
pub mod crc;
pub mod frame;
pub mod message;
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
pub use sequence::{SequenceError, SequenceTracker};
pub use session::ControllerSession;
pub use stewart_control;
