//! Framing: `COBS(payload ‖ CRC-16 LE) ‖ 0x00` (PROTOCOL.md §2), and the streaming decoder.

use crate::cobs;
use crate::crc::crc16_ccitt_false;
use crate::message::{
    message_type, write_payload, Command, EncodeError, ErrorReport, Handshake, HandshakeAck,
    Message, Pacing, PayloadWriter, PlantPose, PlantSample, PROTOCOL_VERSION,
};
use crate::pipelined::{
    CompactCommand, CompactSample, PipelinedHandshake, MODE_PIPELINED, PACKED_LEG_BYTES,
    PIPELINED_VERSION, SEQUENCE_MODULUS,
};
use stewart_control::codec::CodecError;
use stewart_control::{ControllerConfig, ControllerKind, LEG_COUNT, MAX_CONFIG_BYTES};

/// Bytes of the CRC at the end of every payload.
pub const CRC_BYTES: usize = 2;
/// Fixed part of a handshake payload before the configuration body (type, version, flags, pacing,
/// period, kind).
pub const HANDSHAKE_HEADER_BYTES: usize = 9;
/// Largest payload including the CRC (a handshake with the largest configuration).
pub const MAX_PAYLOAD_BYTES: usize = HANDSHAKE_HEADER_BYTES + MAX_CONFIG_BYTES + CRC_BYTES;
/// Largest COBS-encoded frame, without the 0x00 delimiter.
pub const MAX_ENCODED_BYTES: usize = cobs::max_encoded_len(MAX_PAYLOAD_BYTES);
/// Largest frame on the wire including the 0x00 delimiter; a buffer this long fits any message.
pub const MAX_FRAME_BYTES: usize = MAX_ENCODED_BYTES + 1;

/// Payload length (type byte to CRC inclusive) of a `PlantSample`.
pub const PLANT_SAMPLE_PAYLOAD_BYTES: usize = 1 + 2 + 4 + 2 * LEG_COUNT * 3 + CRC_BYTES;
/// Payload length of a `PlantPose`.
pub const PLANT_POSE_PAYLOAD_BYTES: usize = 1 + 2 + 6 * 3 + CRC_BYTES;
/// Payload length of a `Command`.
pub const COMMAND_PAYLOAD_BYTES: usize = 1 + 2 + LEG_COUNT * 2 + 2 + CRC_BYTES;
/// Fixed part of a version-2 (pipelined) handshake before the configuration body: the v1 header
/// plus mode (u8) and leg origin (i32).
pub const PIPELINED_HANDSHAKE_HEADER_BYTES: usize = HANDSHAKE_HEADER_BYTES + 5;
/// Payload length of a `CompactSample` (type, sequence, 15 packed bytes, CRC).
pub const COMPACT_SAMPLE_PAYLOAD_BYTES: usize = 1 + 1 + PACKED_LEG_BYTES + CRC_BYTES;
/// Payload length of a `CompactCommand` (type, sequence, six i16 mV, u8 compute time, CRC).
pub const COMPACT_COMMAND_PAYLOAD_BYTES: usize = 1 + 1 + LEG_COUNT * 2 + 1 + CRC_BYTES;
/// Payload length of a `HandshakeAck`.
pub const HANDSHAKE_ACK_PAYLOAD_BYTES: usize = 1 + 2 + CRC_BYTES;
/// Payload length of a `Reset`.
pub const RESET_PAYLOAD_BYTES: usize = 1 + CRC_BYTES;
/// Payload length of an `Error` without text.
pub const ERROR_MIN_PAYLOAD_BYTES: usize = 1 + 1 + 4 + CRC_BYTES;

/// Why a frame was rejected. After any error the decoder has already resynchronised: the next
/// byte after the 0x00 starts a new frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DecodeError {
    /// More than [`MAX_ENCODED_BYTES`] bytes arrived without a 0x00.
    Oversized,
    /// The COBS structure is broken (a block runs past the frame's end).
    Cobs,
    /// The decoded payload is shorter than a type byte and a CRC.
    TooShort {
        /// Decoded length, bytes.
        len: usize,
    },
    /// The CRC does not match (bit errors, a merged or cut frame).
    Crc {
        /// CRC carried by the frame.
        received: u16,
        /// CRC computed over the payload.
        computed: u16,
    },
    /// The type byte names no message.
    UnknownType(u8),
    /// The payload length is wrong for its type.
    BadLength {
        /// Message type byte.
        message_type: u8,
        /// Payload length including CRC, bytes.
        actual: usize,
    },
    /// The handshake (or its ack) carries a protocol version this decoder does not speak.
    UnsupportedVersion {
        /// Version byte received.
        received: u8,
    },
    /// An enumeration or flag byte has an undefined value; `field` names it.
    BadField {
        /// Which field.
        field: &'static str,
        /// The value received.
        value: u8,
    },
    /// The handshake names an unknown controller kind.
    UnknownController(u8),
    /// The controller configuration body is malformed.
    Config(CodecError),
}

impl DecodeError {
    /// Numeric code carried in `Error{DECODE_FAILED}` messages (PROTOCOL.md §7).
    pub fn code(&self) -> u32 {
        match self {
            DecodeError::Oversized => 1,
            DecodeError::Cobs => 2,
            DecodeError::TooShort { .. } => 3,
            DecodeError::Crc { .. } => 4,
            DecodeError::UnknownType(_) => 5,
            DecodeError::BadLength { .. } => 6,
            DecodeError::UnsupportedVersion { .. } => 7,
            DecodeError::BadField { .. } => 8,
            DecodeError::UnknownController(_) => 9,
            DecodeError::Config(_) => 10,
        }
    }
}

impl core::fmt::Display for DecodeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            DecodeError::Oversized => write!(f, "frame longer than {MAX_ENCODED_BYTES} bytes"),
            DecodeError::Cobs => write!(f, "malformed COBS encoding"),
            DecodeError::TooShort { len } => write!(f, "payload of {len} bytes is too short"),
            DecodeError::Crc { received, computed } => write!(
                f,
                "CRC mismatch: frame carries {received:#06x}, payload gives {computed:#06x}"
            ),
            DecodeError::UnknownType(t) => write!(f, "unknown message type {t:#04x}"),
            DecodeError::BadLength {
                message_type,
                actual,
            } => write!(
                f,
                "message type {message_type:#04x} with wrong payload length {actual}"
            ),
            DecodeError::UnsupportedVersion { received } => write!(
                f,
                "protocol version {received} not supported (this side speaks {PROTOCOL_VERSION} and {PIPELINED_VERSION})"
            ),
            DecodeError::BadField { field, value } => {
                write!(f, "field `{field}` has undefined value {value}")
            }
            DecodeError::UnknownController(kind) => write!(f, "unknown controller kind {kind}"),
            DecodeError::Config(e) => write!(f, "controller configuration: {e}"),
        }
    }
}

/// Encodes `message` as one complete frame (COBS, CRC, trailing 0x00) into `out`; returns the
/// number of bytes written. A buffer of [`MAX_FRAME_BYTES`] always suffices.
pub fn encode_frame(message: &Message, out: &mut [u8]) -> Result<usize, EncodeError> {
    let mut payload = [0u8; MAX_PAYLOAD_BYTES];
    let mut writer = PayloadWriter::new(&mut payload[..MAX_PAYLOAD_BYTES - CRC_BYTES]);
    write_payload(message, &mut writer)?;
    let body_len = writer.len();
    let crc = crc16_ccitt_false(&payload[..body_len]);
    payload[body_len..body_len + CRC_BYTES].copy_from_slice(&crc.to_le_bytes());
    let payload_len = body_len + CRC_BYTES;
    let encoded_len =
        cobs::encode(&payload[..payload_len], out).ok_or(EncodeError::BufferTooSmall)?;
    *out.get_mut(encoded_len)
        .ok_or(EncodeError::BufferTooSmall)? = 0;
    Ok(encoded_len + 1)
}

/// Decodes one frame given without its 0x00 delimiter (the bytes are COBS-decoded in place).
pub fn decode_frame_in_place(frame: &mut [u8]) -> Result<Message, DecodeError> {
    let len = cobs::decode_in_place(frame).ok_or(DecodeError::Cobs)?;
    decode_payload(&frame[..len])
}

/// Checks the CRC of a decoded payload (type byte to CRC inclusive) and parses the message.
pub fn decode_payload(payload: &[u8]) -> Result<Message, DecodeError> {
    if payload.len() < 1 + CRC_BYTES {
        return Err(DecodeError::TooShort { len: payload.len() });
    }
    let (body, crc_bytes) = payload.split_at(payload.len() - CRC_BYTES);
    let received = u16::from_le_bytes([crc_bytes[0], crc_bytes[1]]);
    let computed = crc16_ccitt_false(body);
    if received != computed {
        return Err(DecodeError::Crc { received, computed });
    }
    let message_type = body[0];
    let fields = &body[1..];
    let expect_len = |expected: usize| {
        if payload.len() == expected {
            Ok(())
        } else {
            Err(DecodeError::BadLength {
                message_type,
                actual: payload.len(),
            })
        }
    };
    let mut reader = FieldReader { bytes: fields };
    match message_type {
        message_type::HANDSHAKE => {
            if payload.len() < HANDSHAKE_HEADER_BYTES + CRC_BYTES {
                return Err(DecodeError::BadLength {
                    message_type,
                    actual: payload.len(),
                });
            }
            let version = reader.u8();
            if version == PIPELINED_VERSION {
                return decode_pipelined_handshake(payload.len(), reader);
            }
            check_version(version)?;
            let flags = reader.u8();
            if flags & !1 != 0 {
                return Err(DecodeError::BadField {
                    field: "flags",
                    value: flags,
                });
            }
            let pacing = match reader.u8() {
                0 => Pacing::Lockstep,
                1 => Pacing::RealTime,
                value => {
                    return Err(DecodeError::BadField {
                        field: "pacing",
                        value,
                    })
                }
            };
            let period_us = reader.u32();
            let controller = reader.controller()?;
            Ok(Message::Handshake(Handshake {
                period_us,
                pacing,
                pose_stream: flags & 1 != 0,
                controller,
            }))
        }
        message_type::HANDSHAKE_ACK => {
            expect_len(HANDSHAKE_ACK_PAYLOAD_BYTES)?;
            let version = reader.u8();
            if version != PIPELINED_VERSION {
                check_version(version)?;
            }
            let kind = reader.u8();
            let controller_kind =
                ControllerKind::from_wire(kind).ok_or(DecodeError::UnknownController(kind))?;
            let ack = HandshakeAck { controller_kind };
            Ok(if version == PIPELINED_VERSION {
                Message::PipelinedAck(ack)
            } else {
                Message::HandshakeAck(ack)
            })
        }
        message_type::COMPACT_SAMPLE => {
            expect_len(COMPACT_SAMPLE_PAYLOAD_BYTES)?;
            let sequence = reader.sequence()?;
            let packed = reader.take::<PACKED_LEG_BYTES>();
            CompactSample::unpack_legs(sequence, &packed)
                .map(Message::CompactSample)
                .ok_or(DecodeError::BadField {
                    field: "reserved bit 119",
                    value: packed[PACKED_LEG_BYTES - 1],
                })
        }
        message_type::COMPACT_COMMAND => {
            expect_len(COMPACT_COMMAND_PAYLOAD_BYTES)?;
            let sequence = reader.sequence()?;
            let voltage_mv = [(); LEG_COUNT].map(|_| reader.u16() as i16);
            let compute_time_us = reader.u8();
            Ok(Message::CompactCommand(CompactCommand {
                sequence,
                voltage_mv,
                compute_time_us,
            }))
        }
        message_type::PLANT_SAMPLE => {
            expect_len(PLANT_SAMPLE_PAYLOAD_BYTES)?;
            let sequence = reader.u16();
            let time_us = reader.u32();
            let measured_leg_um = [(); LEG_COUNT].map(|_| reader.i24());
            let reference_leg_um = [(); LEG_COUNT].map(|_| reader.i24());
            Ok(Message::PlantSample(PlantSample {
                sequence,
                time_us,
                measured_leg_um,
                reference_leg_um,
            }))
        }
        message_type::PLANT_POSE => {
            expect_len(PLANT_POSE_PAYLOAD_BYTES)?;
            let sequence = reader.u16();
            let position_um = [(); 3].map(|_| reader.i24());
            let orientation_urad = [(); 3].map(|_| reader.i24());
            Ok(Message::PlantPose(PlantPose {
                sequence,
                position_um,
                orientation_urad,
            }))
        }
        message_type::COMMAND => {
            expect_len(COMMAND_PAYLOAD_BYTES)?;
            let sequence = reader.u16();
            let voltage_mv = [(); LEG_COUNT].map(|_| reader.u16() as i16);
            let compute_time_us = reader.u16();
            Ok(Message::Command(Command {
                sequence,
                voltage_mv,
                compute_time_us,
            }))
        }
        message_type::ERROR => {
            if payload.len() < ERROR_MIN_PAYLOAD_BYTES {
                return Err(DecodeError::BadLength {
                    message_type,
                    actual: payload.len(),
                });
            }
            let code = reader.u8();
            let detail = reader.u32();
            ErrorReport::from_wire(code, detail, reader.bytes)
                .map(Message::Error)
                .ok_or(DecodeError::BadLength {
                    message_type,
                    actual: payload.len(),
                })
        }
        message_type::RESET => {
            expect_len(RESET_PAYLOAD_BYTES)?;
            Ok(Message::Reset)
        }
        other => Err(DecodeError::UnknownType(other)),
    }
}

/// The rest of a version-2 handshake after its version byte (PROTOCOL.md §13.2: length, flags,
/// pacing, mode, origin, then kind and body as in v1).
fn decode_pipelined_handshake(
    payload_len: usize,
    mut reader: FieldReader<'_>,
) -> Result<Message, DecodeError> {
    if payload_len < PIPELINED_HANDSHAKE_HEADER_BYTES + CRC_BYTES {
        return Err(DecodeError::BadLength {
            message_type: message_type::HANDSHAKE,
            actual: payload_len,
        });
    }
    let flags = reader.u8();
    if flags != 0 {
        return Err(DecodeError::BadField {
            field: "flags",
            value: flags,
        });
    }
    let pacing = match reader.u8() {
        0 => Pacing::Lockstep,
        1 => Pacing::RealTime,
        value => {
            return Err(DecodeError::BadField {
                field: "pacing",
                value,
            })
        }
    };
    let period_us = reader.u32();
    let mode = reader.u8();
    if mode != MODE_PIPELINED {
        return Err(DecodeError::BadField {
            field: "mode",
            value: mode,
        });
    }
    let leg_origin_um = reader.u32() as i32;
    if !PipelinedHandshake::origin_in_range(leg_origin_um) {
        return Err(DecodeError::BadField {
            field: "leg_origin_um",
            value: 0,
        });
    }
    let controller = reader.controller()?;
    Ok(Message::PipelinedHandshake(PipelinedHandshake {
        base: Handshake {
            period_us,
            pacing,
            pose_stream: false,
            controller,
        },
        leg_origin_um,
    }))
}

fn check_version(version: u8) -> Result<(), DecodeError> {
    if version == PROTOCOL_VERSION {
        Ok(())
    } else {
        Err(DecodeError::UnsupportedVersion { received: version })
    }
}

/// Reads fields whose presence the caller checked through the payload length.
struct FieldReader<'a> {
    bytes: &'a [u8],
}

impl FieldReader<'_> {
    fn take<const N: usize>(&mut self) -> [u8; N] {
        let mut out = [0u8; N];
        // Lengths are checked before reading; a short slice would read zeros, never panic.
        let n = N.min(self.bytes.len());
        out[..n].copy_from_slice(&self.bytes[..n]);
        self.bytes = &self.bytes[n..];
        out
    }

    fn u8(&mut self) -> u8 {
        self.take::<1>()[0]
    }

    fn u16(&mut self) -> u16 {
        u16::from_le_bytes(self.take::<2>())
    }

    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.take::<4>())
    }

    /// A compact sequence number, below 252.
    fn sequence(&mut self) -> Result<u8, DecodeError> {
        let value = self.u8();
        if value < SEQUENCE_MODULUS {
            Ok(value)
        } else {
            Err(DecodeError::BadField {
                field: "sequence",
                value,
            })
        }
    }

    /// The kind byte and the configuration body (the rest of the payload).
    fn controller(&mut self) -> Result<ControllerConfig, DecodeError> {
        let kind = self.u8();
        ControllerConfig::decode_body(kind, self.bytes).map_err(|e| match e {
            CodecError::UnknownKind(kind) => DecodeError::UnknownController(kind),
            other => DecodeError::Config(other),
        })
    }

    /// Signed 24-bit little-endian, sign-extended.
    fn i24(&mut self) -> i32 {
        let [b0, b1, b2] = self.take::<3>();
        i32::from_le_bytes([0, b0, b1, b2]) >> 8
    }
}

/// Streaming decoder with a fixed buffer: feed it bytes as they arrive.
///
/// Every 0x00 ends a frame; the bytes since the previous 0x00 are decoded. Garbage, cut, merged,
/// corrupted or oversized frames produce one [`DecodeError`] at their delimiter and nothing else;
/// decoding restarts cleanly after it. Empty frames (repeated 0x00) are skipped silently, so a
/// sender may emit a lone 0x00 to flush the receiver. Never panics.
#[derive(Clone)]
pub struct FrameDecoder {
    buffer: [u8; MAX_ENCODED_BYTES],
    len: usize,
    overflowed: bool,
}

impl Default for FrameDecoder {
    fn default() -> Self {
        Self::new()
    }
}

impl FrameDecoder {
    /// An empty decoder.
    pub const fn new() -> Self {
        FrameDecoder {
            buffer: [0; MAX_ENCODED_BYTES],
            len: 0,
            overflowed: false,
        }
    }

    /// Forgets any partial frame.
    pub fn clear(&mut self) {
        self.len = 0;
        self.overflowed = false;
    }

    /// Feeds one byte; returns a result when the byte completed a (non-empty) frame.
    pub fn feed(&mut self, byte: u8) -> Option<Result<Message, DecodeError>> {
        if byte != 0 {
            if self.len < self.buffer.len() {
                self.buffer[self.len] = byte;
                self.len += 1;
            } else {
                self.overflowed = true;
            }
            return None;
        }
        let len = self.len;
        let overflowed = self.overflowed;
        self.clear();
        if overflowed {
            return Some(Err(DecodeError::Oversized));
        }
        if len == 0 {
            return None;
        }
        Some(decode_frame_in_place(&mut self.buffer[..len]))
    }
}

#[cfg(feature = "std")]
impl std::error::Error for DecodeError {}
