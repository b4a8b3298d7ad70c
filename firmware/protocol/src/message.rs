//! Messages and their payload layout (PROTOCOL.md §3). All multi-byte fields are little-endian.

use crate::pipelined::{
    CompactCommand, CompactSample, PipelinedHandshake, MODE_PIPELINED, PIPELINED_VERSION,
};
use crate::quant;
use stewart_control::codec::{CodecError, ConfigWriter};
use stewart_control::{ControlInput, ControllerConfig, ControllerKind, LEG_COUNT};

/// `values.map(convert)` as a plain loop over the six legs, which the compiler unrolls or
/// vectorises (`array::map` goes through a generic `try_map` that it did not inline here).
#[inline(always)]
fn each<T: Copy, U: Copy + Default, const N: usize>(
    values: &[T; N],
    convert: impl Fn(T) -> U,
) -> [U; N] {
    let mut out = [U::default(); N];
    for (o, &v) in out.iter_mut().zip(values.iter()) {
        *o = convert(v);
    }
    out
}

/// Protocol version carried in `Handshake` and `HandshakeAck`.
pub const PROTOCOL_VERSION: u8 = 1;

/// Message type bytes (first payload byte).
pub mod message_type {
    /// Plant → controller: start a session.
    pub const HANDSHAKE: u8 = 0x01;
    /// Controller → plant: session accepted.
    pub const HANDSHAKE_ACK: u8 = 0x02;
    /// Plant → controller: measured and reference leg lengths of one sample.
    pub const PLANT_SAMPLE: u8 = 0x10;
    /// Plant → controller: measured pose of the sample that follows (optional stream).
    pub const PLANT_POSE: u8 = 0x11;
    /// Plant → controller: a compact sample of the pipelined mode (PROTOCOL.md §13).
    pub const COMPACT_SAMPLE: u8 = 0x12;
    /// Controller → plant: six voltages for one sample.
    pub const COMMAND: u8 = 0x20;
    /// Controller → plant: a compact command of the pipelined mode.
    pub const COMPACT_COMMAND: u8 = 0x21;
    /// Either direction: an error report.
    pub const ERROR: u8 = 0x7E;
    /// Plant → controller: drop the session, reset the controller.
    pub const RESET: u8 = 0x7F;
}

/// How the plant paces the loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pacing {
    /// The plant sends sample k, waits for command k, then advances one period (simulation time
    /// only; reproducible).
    Lockstep = 0,
    /// The plant advances in wall-clock time and sends a sample every period; the latest command
    /// received is applied (zero-order hold); late commands are counted as misses.
    RealTime = 1,
}

/// Plant → controller: opens (or re-opens) a session.
#[derive(Debug, Clone, PartialEq)]
pub struct Handshake {
    /// Loop period, µs.
    pub period_us: u32,
    /// Lockstep or real time.
    pub pacing: Pacing,
    /// When true, a `PlantPose` precedes every `PlantSample`.
    pub pose_stream: bool,
    /// The controller to build (kind byte + its configuration body).
    pub controller: ControllerConfig,
}

/// Controller → plant: the session is open.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HandshakeAck {
    /// The controller kind that was built.
    pub controller_kind: ControllerKind,
}

/// Plant → controller: one sample, in wire units.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PlantSample {
    /// Sample number k (wraps at 65536).
    pub sequence: u16,
    /// Simulation time, µs.
    pub time_us: u32,
    /// Measured leg lengths, µm (signed 24-bit on the wire).
    pub measured_leg_um: [i32; LEG_COUNT],
    /// Reference leg lengths, µm (signed 24-bit on the wire).
    pub reference_leg_um: [i32; LEG_COUNT],
}

impl PlantSample {
    /// Quantises SI values (see [`crate::quant`]).
    pub fn from_si(
        sequence: u16,
        time_s: f64,
        measured_leg_m: &[f64; LEG_COUNT],
        reference_leg_m: &[f64; LEG_COUNT],
    ) -> Self {
        PlantSample {
            sequence,
            time_us: quant::us_from_s(time_s),
            measured_leg_um: each(measured_leg_m, quant::um_from_m),
            reference_leg_um: each(reference_leg_m, quant::um_from_m),
        }
    }

    /// What the controller sees: lengths in metres (f32), time in seconds, the pose if given.
    pub fn to_control_input(&self, pose: Option<&PlantPose>) -> ControlInput {
        ControlInput {
            t_s: quant::s_f32_from_us(self.time_us),
            measured_leg_m: each(&self.measured_leg_um, quant::m_f32_from_um),
            reference_leg_m: each(&self.reference_leg_um, quant::m_f32_from_um),
            measured_pose: pose.map(PlantPose::to_si_f32),
        }
    }
}

/// Plant → controller: the measured pose of the sample with the same sequence number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PlantPose {
    /// Sequence number of the `PlantSample` it belongs to.
    pub sequence: u16,
    /// `x, y, z` in µm.
    pub position_um: [i32; 3],
    /// `roll, pitch, yaw` in µrad.
    pub orientation_urad: [i32; 3],
}

impl PlantPose {
    /// Quantises a pose `[x, y, z, roll, pitch, yaw]` (m, rad).
    pub fn from_si(sequence: u16, pose: &[f64; 6]) -> Self {
        PlantPose {
            sequence,
            position_um: [pose[0], pose[1], pose[2]].map(quant::um_from_m),
            orientation_urad: [pose[3], pose[4], pose[5]].map(quant::urad_from_rad),
        }
    }

    /// The pose as `[x, y, z, roll, pitch, yaw]` (m, rad) in f32.
    pub fn to_si_f32(&self) -> [f32; 6] {
        let p = self.position_um.map(quant::m_f32_from_um);
        let o = self.orientation_urad.map(quant::rad_f32_from_urad);
        [p[0], p[1], p[2], o[0], o[1], o[2]]
    }
}

/// Controller → plant: the voltages for one sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Command {
    /// The sequence number of the sample this answers.
    pub sequence: u16,
    /// Six voltages, mV (−32767..=32767).
    pub voltage_mv: [i16; LEG_COUNT],
    /// Time the controller spent in `update`, µs (saturates at 65535).
    pub compute_time_us: u16,
}

impl Command {
    /// Quantises a controller's output (see [`crate::quant`]).
    pub fn from_voltages(
        sequence: u16,
        voltage_v: &[f32; LEG_COUNT],
        compute_time_us: u32,
    ) -> Self {
        Command {
            sequence,
            voltage_mv: each(voltage_v, quant::mv_from_v_f32),
            compute_time_us: u16::try_from(compute_time_us).unwrap_or(u16::MAX),
        }
    }

    /// The voltages the plant applies, V.
    pub fn voltages_v(&self) -> [f64; LEG_COUNT] {
        each(&self.voltage_mv, quant::v_from_mv)
    }
}

/// Error codes of `Error` messages (PROTOCOL.md §7). Unknown codes are kept as they are.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ErrorCode(pub u8);

impl ErrorCode {
    /// The handshake's version is not supported; detail = the received version.
    pub const UNSUPPORTED_VERSION: ErrorCode = ErrorCode(1);
    /// The handshake names an unknown controller kind; detail = the kind byte.
    pub const UNKNOWN_CONTROLLER: ErrorCode = ErrorCode(2);
    /// The controller configuration is invalid; text says which field and why.
    pub const INVALID_CONFIG: ErrorCode = ErrorCode(3);
    /// A sample arrived before a successful handshake; detail = its sequence number.
    pub const NOT_READY: ErrorCode = ErrorCode(4);
    /// A sample is older than the last one processed; detail = its sequence number.
    pub const STALE_SEQUENCE: ErrorCode = ErrorCode(5);
    /// A frame failed to decode; detail = the `DecodeError` code.
    pub const DECODE_FAILED: ErrorCode = ErrorCode(6);
    /// A message that this side never accepts; detail = its type byte.
    pub const UNEXPECTED_MESSAGE: ErrorCode = ErrorCode(7);
    /// The plant gave up waiting; detail = the sequence number waited for.
    pub const TIMEOUT: ErrorCode = ErrorCode(8);

    /// A short name for logs.
    pub fn name(self) -> &'static str {
        match self.0 {
            1 => "unsupported_version",
            2 => "unknown_controller",
            3 => "invalid_config",
            4 => "not_ready",
            5 => "stale_sequence",
            6 => "decode_failed",
            7 => "unexpected_message",
            8 => "timeout",
            _ => "unknown",
        }
    }
}

/// Longest text of an `Error` message, bytes.
pub const ERROR_TEXT_MAX_BYTES: usize = 64;

/// Either direction: what went wrong, with a numeric detail and a short UTF-8 text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ErrorReport {
    /// What kind of error.
    pub code: ErrorCode,
    /// Code-specific number (see [`ErrorCode`]).
    pub detail: u32,
    text: [u8; ERROR_TEXT_MAX_BYTES],
    text_len: u8,
}

impl ErrorReport {
    /// A report without text.
    pub fn new(code: ErrorCode, detail: u32) -> Self {
        ErrorReport {
            code,
            detail,
            text: [0; ERROR_TEXT_MAX_BYTES],
            text_len: 0,
        }
    }

    /// A report whose text is `args` formatted, cut at a character boundary to
    /// [`ERROR_TEXT_MAX_BYTES`].
    pub fn with_text(code: ErrorCode, detail: u32, args: core::fmt::Arguments<'_>) -> Self {
        let mut report = ErrorReport::new(code, detail);
        let mut writer = TextWriter {
            report: &mut report,
        };
        // TextWriter never fails; it truncates instead.
        let _ = core::fmt::write(&mut writer, args);
        report
    }

    /// The text (empty if none).
    pub fn text(&self) -> &str {
        core::str::from_utf8(&self.text[..usize::from(self.text_len)]).unwrap_or("")
    }

    pub(crate) fn text_bytes(&self) -> &[u8] {
        &self.text[..usize::from(self.text_len)]
    }

    pub(crate) fn from_wire(code: u8, detail: u32, text: &[u8]) -> Option<Self> {
        if text.len() > ERROR_TEXT_MAX_BYTES || core::str::from_utf8(text).is_err() {
            return None;
        }
        let mut report = ErrorReport::new(ErrorCode(code), detail);
        report.text[..text.len()].copy_from_slice(text);
        report.text_len = text.len() as u8;
        Some(report)
    }
}

struct TextWriter<'a> {
    report: &'a mut ErrorReport,
}

impl core::fmt::Write for TextWriter<'_> {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        for c in s.chars() {
            let mut utf8 = [0u8; 4];
            let bytes = c.encode_utf8(&mut utf8).as_bytes();
            let start = usize::from(self.report.text_len);
            let end = start + bytes.len();
            if end > ERROR_TEXT_MAX_BYTES {
                return Ok(());
            }
            self.report.text[start..end].copy_from_slice(bytes);
            self.report.text_len = end as u8;
        }
        Ok(())
    }
}

/// Every message of the protocol.
#[derive(Debug, Clone, PartialEq)]
// No allocation, so no boxing: a handshake with a full schedule is a bounded ~0.4 kB.
#[allow(clippy::large_enum_variant)]
pub enum Message {
    /// See [`Handshake`].
    Handshake(Handshake),
    /// See [`HandshakeAck`].
    HandshakeAck(HandshakeAck),
    /// See [`PlantSample`].
    PlantSample(PlantSample),
    /// See [`PlantPose`].
    PlantPose(PlantPose),
    /// See [`Command`].
    Command(Command),
    /// See [`ErrorReport`].
    Error(ErrorReport),
    /// Drop the session and reset the controller; no reply (the plant handshakes again).
    Reset,
    /// A version-2 handshake: the pipelined mode (PROTOCOL.md §13).
    PipelinedHandshake(PipelinedHandshake),
    /// The acknowledgement of a version-2 handshake.
    PipelinedAck(HandshakeAck),
    /// See [`CompactSample`].
    CompactSample(CompactSample),
    /// See [`CompactCommand`].
    CompactCommand(CompactCommand),
}

impl Message {
    /// The message type byte.
    pub fn type_byte(&self) -> u8 {
        match self {
            Message::Handshake(_) => message_type::HANDSHAKE,
            Message::HandshakeAck(_) => message_type::HANDSHAKE_ACK,
            Message::PlantSample(_) => message_type::PLANT_SAMPLE,
            Message::PlantPose(_) => message_type::PLANT_POSE,
            Message::Command(_) => message_type::COMMAND,
            Message::Error(_) => message_type::ERROR,
            Message::Reset => message_type::RESET,
            Message::PipelinedHandshake(_) => message_type::HANDSHAKE,
            Message::PipelinedAck(_) => message_type::HANDSHAKE_ACK,
            Message::CompactSample(_) => message_type::COMPACT_SAMPLE,
            Message::CompactCommand(_) => message_type::COMPACT_COMMAND,
        }
    }
}

/// Why a message could not be encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EncodeError {
    /// The output buffer is too small; [`crate::MAX_FRAME_BYTES`] always suffices.
    BufferTooSmall,
    /// A length or angle is outside the signed 24-bit range; `field` names it.
    OutOfRange {
        /// Which field.
        field: &'static str,
    },
    /// The controller configuration could not be written.
    Config(CodecError),
}

impl core::fmt::Display for EncodeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            EncodeError::BufferTooSmall => write!(f, "frame buffer too small"),
            EncodeError::OutOfRange { field } => {
                write!(f, "`{field}` is outside the signed 24-bit range")
            }
            EncodeError::Config(e) => write!(f, "controller configuration: {e}"),
        }
    }
}

/// Appends fields to a payload buffer.
pub(crate) struct PayloadWriter<'a> {
    buffer: &'a mut [u8],
    len: usize,
}

impl<'a> PayloadWriter<'a> {
    pub(crate) fn new(buffer: &'a mut [u8]) -> Self {
        PayloadWriter { buffer, len: 0 }
    }

    pub(crate) fn len(&self) -> usize {
        self.len
    }

    pub(crate) fn bytes(&mut self, bytes: &[u8]) -> Result<(), EncodeError> {
        let end = self.len + bytes.len();
        self.buffer
            .get_mut(self.len..end)
            .ok_or(EncodeError::BufferTooSmall)?
            .copy_from_slice(bytes);
        self.len = end;
        Ok(())
    }

    fn i24(&mut self, value: i32, field: &'static str) -> Result<(), EncodeError> {
        if !(quant::I24_MIN..=quant::I24_MAX).contains(&value) {
            return Err(EncodeError::OutOfRange { field });
        }
        self.bytes(&value.to_le_bytes()[..3])
    }

    fn rest(&mut self) -> &mut [u8] {
        &mut self.buffer[self.len..]
    }
}

/// Writes the payload (type byte + body, without CRC) of `message`.
pub(crate) fn write_payload(
    message: &Message,
    writer: &mut PayloadWriter<'_>,
) -> Result<(), EncodeError> {
    writer.bytes(&[message.type_byte()])?;
    match message {
        Message::Handshake(handshake) => {
            writer.bytes(&[
                PROTOCOL_VERSION,
                u8::from(handshake.pose_stream),
                handshake.pacing as u8,
            ])?;
            writer.bytes(&handshake.period_us.to_le_bytes())?;
            write_controller(&handshake.controller, writer)?;
        }
        Message::PipelinedHandshake(pipelined) => {
            let handshake = &pipelined.base;
            if handshake.pose_stream {
                return Err(EncodeError::OutOfRange {
                    field: "pose_stream (not in the pipelined mode)",
                });
            }
            if !PipelinedHandshake::origin_in_range(pipelined.leg_origin_um) {
                return Err(EncodeError::OutOfRange {
                    field: "leg_origin_um",
                });
            }
            writer.bytes(&[PIPELINED_VERSION, 0, handshake.pacing as u8])?;
            writer.bytes(&handshake.period_us.to_le_bytes())?;
            writer.bytes(&[MODE_PIPELINED])?;
            writer.bytes(&pipelined.leg_origin_um.to_le_bytes())?;
            write_controller(&handshake.controller, writer)?;
        }
        Message::PipelinedAck(ack) => {
            writer.bytes(&[PIPELINED_VERSION, ack.controller_kind as u8])?;
        }
        Message::CompactSample(sample) => {
            writer.bytes(&[sample.sequence])?;
            writer.bytes(&sample.pack_legs())?;
        }
        Message::CompactCommand(command) => {
            writer.bytes(&[command.sequence])?;
            for &mv in &command.voltage_mv {
                writer.bytes(&mv.to_le_bytes())?;
            }
            writer.bytes(&[command.compute_time_us])?;
        }
        Message::HandshakeAck(ack) => {
            writer.bytes(&[PROTOCOL_VERSION, ack.controller_kind as u8])?;
        }
        Message::PlantSample(sample) => {
            writer.bytes(&sample.sequence.to_le_bytes())?;
            writer.bytes(&sample.time_us.to_le_bytes())?;
            for &um in &sample.measured_leg_um {
                writer.i24(um, "measured_leg_um")?;
            }
            for &um in &sample.reference_leg_um {
                writer.i24(um, "reference_leg_um")?;
            }
        }
        Message::PlantPose(pose) => {
            writer.bytes(&pose.sequence.to_le_bytes())?;
            for &um in &pose.position_um {
                writer.i24(um, "position_um")?;
            }
            for &urad in &pose.orientation_urad {
                writer.i24(urad, "orientation_urad")?;
            }
        }
        Message::Command(command) => {
            writer.bytes(&command.sequence.to_le_bytes())?;
            for &mv in &command.voltage_mv {
                writer.bytes(&mv.to_le_bytes())?;
            }
            writer.bytes(&command.compute_time_us.to_le_bytes())?;
        }
        Message::Error(report) => {
            writer.bytes(&[report.code.0])?;
            writer.bytes(&report.detail.to_le_bytes())?;
            writer.bytes(report.text_bytes())?;
        }
        Message::Reset => {}
    }
    Ok(())
}

/// The kind byte and configuration body of a handshake.
fn write_controller(
    controller: &ControllerConfig,
    writer: &mut PayloadWriter<'_>,
) -> Result<(), EncodeError> {
    writer.bytes(&[controller.kind() as u8])?;
    let mut config = ConfigWriter::new(writer.rest());
    controller.encode_body(&mut config).map_err(|e| match e {
        CodecError::Truncated => EncodeError::BufferTooSmall,
        other => EncodeError::Config(other),
    })?;
    writer.len += config.len();
    Ok(())
}

#[cfg(feature = "std")]
impl std::error::Error for EncodeError {}
