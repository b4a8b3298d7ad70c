//! Compact binary encoding of controller configurations.
//!
//! The protocol's `Handshake` carries the controller configuration so that the firmware builds the
//! very controller the runner asked for. Every configuration type implements [`ConfigCodec`] with
//! these little-endian primitives: `f32` as IEEE-754 binary32 (4 bytes, LE), `u8`/`bool` as one byte,
//! `u16` as 2 bytes LE. The byte layout of each law is documented on its `ConfigCodec` impl and in
//! `firmware/protocol/PROTOCOL.md`.

use core::fmt;

/// Why a configuration could not be encoded or decoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CodecError {
    /// The output buffer is too small (encode) or the input ended early (decode).
    Truncated,
    /// Bytes were left over after the configuration was decoded.
    TrailingBytes,
    /// An enumeration byte has no meaning; `field` names the field.
    BadEnum { field: &'static str, value: u8 },
    /// A count is larger than the fixed capacity; `field` names the field.
    TooMany { field: &'static str, count: u8 },
    /// The controller kind byte names no known control law.
    UnknownKind(u8),
}

impl fmt::Display for CodecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CodecError::Truncated => {
                write!(f, "configuration bytes end early (or buffer too small)")
            }
            CodecError::TrailingBytes => write!(f, "bytes left over after the configuration"),
            CodecError::BadEnum { field, value } => {
                write!(f, "field `{field}` has no variant with code {value}")
            }
            CodecError::TooMany { field, count } => {
                write!(
                    f,
                    "field `{field}` holds {count} entries, more than its capacity"
                )
            }
            CodecError::UnknownKind(kind) => write!(f, "unknown controller kind {kind}"),
        }
    }
}

/// Writes little-endian primitives into a caller-provided buffer.
pub struct ConfigWriter<'a> {
    buffer: &'a mut [u8],
    len: usize,
}

impl<'a> ConfigWriter<'a> {
    /// A writer that starts at the beginning of `buffer`.
    pub fn new(buffer: &'a mut [u8]) -> Self {
        ConfigWriter { buffer, len: 0 }
    }

    /// Number of bytes written so far.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when nothing has been written.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Appends raw bytes.
    pub fn bytes(&mut self, bytes: &[u8]) -> Result<(), CodecError> {
        let end = self
            .len
            .checked_add(bytes.len())
            .ok_or(CodecError::Truncated)?;
        let target = self
            .buffer
            .get_mut(self.len..end)
            .ok_or(CodecError::Truncated)?;
        target.copy_from_slice(bytes);
        self.len = end;
        Ok(())
    }

    /// Appends one byte.
    pub fn u8(&mut self, value: u8) -> Result<(), CodecError> {
        self.bytes(&[value])
    }

    /// Appends a `u16`, little-endian.
    pub fn u16(&mut self, value: u16) -> Result<(), CodecError> {
        self.bytes(&value.to_le_bytes())
    }

    /// Appends an `f32` (IEEE-754 binary32 bits, little-endian).
    pub fn f32(&mut self, value: f32) -> Result<(), CodecError> {
        self.bytes(&value.to_bits().to_le_bytes())
    }

    /// Appends six `f32`, leg 1 first.
    pub fn f32x6(&mut self, values: &[f32; 6]) -> Result<(), CodecError> {
        values.iter().try_for_each(|value| self.f32(*value))
    }
}

/// Reads little-endian primitives from a byte slice.
pub struct ConfigReader<'a> {
    bytes: &'a [u8],
}

impl<'a> ConfigReader<'a> {
    /// A reader over `bytes`.
    pub fn new(bytes: &'a [u8]) -> Self {
        ConfigReader { bytes }
    }

    /// Fails with [`CodecError::TrailingBytes`] unless every byte was consumed.
    pub fn finish(&self) -> Result<(), CodecError> {
        if self.bytes.is_empty() {
            Ok(())
        } else {
            Err(CodecError::TrailingBytes)
        }
    }

    fn take<const N: usize>(&mut self) -> Result<[u8; N], CodecError> {
        if self.bytes.len() < N {
            return Err(CodecError::Truncated);
        }
        let (head, rest) = self.bytes.split_at(N);
        let mut out = [0u8; N];
        out.copy_from_slice(head);
        self.bytes = rest;
        Ok(out)
    }

    /// Reads one byte.
    pub fn u8(&mut self) -> Result<u8, CodecError> {
        Ok(self.take::<1>()?[0])
    }

    /// Reads a little-endian `u16`.
    pub fn u16(&mut self) -> Result<u16, CodecError> {
        Ok(u16::from_le_bytes(self.take::<2>()?))
    }

    /// Reads an `f32` (IEEE-754 binary32 bits, little-endian).
    pub fn f32(&mut self) -> Result<f32, CodecError> {
        Ok(f32::from_bits(u32::from_le_bytes(self.take::<4>()?)))
    }

    /// Reads six `f32`, leg 1 first.
    pub fn f32x6(&mut self) -> Result<[f32; 6], CodecError> {
        let mut out = [0.0f32; 6];
        for value in out.iter_mut() {
            *value = self.f32()?;
        }
        Ok(out)
    }
}

/// A configuration that travels in the handshake.
pub trait ConfigCodec: Sized {
    /// Appends the configuration's bytes.
    fn encode(&self, writer: &mut ConfigWriter<'_>) -> Result<(), CodecError>;
    /// Reads the configuration back; the inverse of [`ConfigCodec::encode`].
    fn decode(reader: &mut ConfigReader<'_>) -> Result<Self, CodecError>;
}

#[cfg(feature = "std")]
impl std::error::Error for CodecError {}
