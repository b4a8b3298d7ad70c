//! The pipelined full-duplex mode (PROTOCOL.md §13): a version-2 handshake, compact fixed-point
//! samples and commands, and the plant-side conversions between them and the lockstep messages.
//!
//! A `CompactSample` carries the six measured legs as 17-bit µm offsets above the handshake's
//! `leg_origin_um` and the reference of one leg (`sequence mod 6`); a `CompactCommand` the six
//! voltages in mV. Sequence numbers count modulo [`SEQUENCE_MODULUS`] so that the reference leg
//! cycles through all six without a break at the wrap.

use crate::message::{Command, Handshake, PlantSample};
use crate::quant;
use stewart_control::LEG_COUNT;

/// Version byte of the pipelined handshake and its acknowledgement.
pub const PIPELINED_VERSION: u8 = 2;
/// The `mode` byte of a version-2 handshake: pipelined full duplex.
pub const MODE_PIPELINED: u8 = 1;
/// Sequence numbers of compact frames run 0..=251 and wrap (252 = 42 · 6).
pub const SEQUENCE_MODULUS: u8 = 252;
/// Bits of one leg field (offset above the origin, µm): 0..=131 071 µm covers a 120 mm stroke.
pub const LEG_FIELD_BITS: u32 = 17;
/// Largest leg offset, µm.
pub const LEG_OFFSET_MAX_UM: u32 = (1 << LEG_FIELD_BITS) - 1;
/// Bytes of the packed leg fields of a compact sample (7 × 17 = 119 bits and one reserved 0 bit).
pub const PACKED_LEG_BYTES: usize = 15;
/// Largest compute time a compact command carries, µs (saturates).
pub const COMPUTE_TIME_MAX_US: u8 = u8::MAX;

/// Plant → controller: the version-2 handshake, a v1 handshake plus the leg origin.
#[derive(Debug, Clone, PartialEq)]
pub struct PipelinedHandshake {
    /// Period, pacing and controller as in v1 (`pose_stream` must be false).
    pub base: Handshake,
    /// Leg length that the 17-bit offsets count from, µm (the stroke's shortest length).
    pub leg_origin_um: i32,
}

impl PipelinedHandshake {
    /// Whether `leg_origin_um` keeps every leg `origin + offset` in the signed 24-bit range.
    pub fn origin_in_range(leg_origin_um: i32) -> bool {
        leg_origin_um >= quant::I24_MIN
            && i64::from(leg_origin_um) + i64::from(LEG_OFFSET_MAX_UM) <= i64::from(quant::I24_MAX)
    }
}

/// Plant → controller: one sample in the pipelined mode (type `0x12`, 21 bytes on the wire).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CompactSample {
    /// Sample number modulo 252.
    pub sequence: u8,
    /// Measured leg lengths above the origin, µm (0..=131 071).
    pub measured_offset_um: [u32; LEG_COUNT],
    /// Reference of leg `sequence mod 6` above the origin, µm (0..=131 071).
    pub reference_offset_um: u32,
}

/// Controller → plant: the voltages for one compact sample (type `0x21`, 19 bytes on the wire).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CompactCommand {
    /// Echo of the sample's sequence.
    pub sequence: u8,
    /// Six voltages, mV.
    pub voltage_mv: [i16; LEG_COUNT],
    /// Compute time, µs, saturated at 255.
    pub compute_time_us: u8,
}

/// The leg whose reference sample `sequence` carries.
pub fn reference_leg(sequence: u8) -> usize {
    usize::from(sequence % LEG_COUNT as u8)
}

/// The compact sequence number of sample `k` (counted from 0 since the handshake).
pub fn sequence_of(k: u64) -> u8 {
    (k % u64::from(SEQUENCE_MODULUS)) as u8
}

/// `(k − l) mod 252`, the number of steps from `l` to `k`.
pub fn steps_between(l: u8, k: u8) -> u8 {
    ((u16::from(k) + u16::from(SEQUENCE_MODULUS) - u16::from(l)) % u16::from(SEQUENCE_MODULUS))
        as u8
}

/// True when `k` is newer than `l`: `(k − l − 1) mod 252 < 126`.
pub fn is_newer(k: u8, l: u8) -> bool {
    let steps = steps_between(l, k);
    steps != 0 && steps - 1 < SEQUENCE_MODULUS / 2
}

/// A length in µm as an offset above `origin_um`, saturated to the 17-bit field.
pub fn offset_from_um(length_um: i32, origin_um: i32) -> u32 {
    (i64::from(length_um) - i64::from(origin_um)).clamp(0, i64::from(LEG_OFFSET_MAX_UM)) as u32
}

impl CompactSample {
    /// The compact form of the lockstep sample `sample`, numbered `sequence` (mod 252).
    pub fn from_sample(sample: &PlantSample, sequence: u8, origin_um: i32) -> Self {
        let mut measured_offset_um = [0u32; LEG_COUNT];
        for (o, &um) in measured_offset_um.iter_mut().zip(&sample.measured_leg_um) {
            *o = offset_from_um(um, origin_um);
        }
        CompactSample {
            sequence,
            measured_offset_um,
            reference_offset_um: offset_from_um(
                sample.reference_leg_um[reference_leg(sequence)],
                origin_um,
            ),
        }
    }

    /// The seven 17-bit fields (measured 0..5, then the reference) as 15 bytes, LSB first.
    pub fn pack_legs(&self) -> [u8; PACKED_LEG_BYTES] {
        let mut bits: u128 = 0;
        for (i, &offset) in self.measured_offset_um.iter().enumerate() {
            bits |= u128::from(offset & LEG_OFFSET_MAX_UM) << (LEG_FIELD_BITS as usize * i);
        }
        bits |= u128::from(self.reference_offset_um & LEG_OFFSET_MAX_UM)
            << (LEG_FIELD_BITS as usize * LEG_COUNT);
        let mut out = [0u8; PACKED_LEG_BYTES];
        out.copy_from_slice(&bits.to_le_bytes()[..PACKED_LEG_BYTES]);
        out
    }

    /// The fields of 15 packed bytes; `None` when the reserved bit 119 is set.
    pub fn unpack_legs(sequence: u8, packed: &[u8; PACKED_LEG_BYTES]) -> Option<Self> {
        let mut bytes = [0u8; 16];
        bytes[..PACKED_LEG_BYTES].copy_from_slice(packed);
        let bits = u128::from_le_bytes(bytes);
        if bits >> 119 != 0 {
            return None;
        }
        let field = |i: usize| (bits >> (LEG_FIELD_BITS as usize * i)) as u32 & LEG_OFFSET_MAX_UM;
        Some(CompactSample {
            sequence,
            measured_offset_um: core::array::from_fn(field),
            reference_offset_um: field(LEG_COUNT),
        })
    }
}

impl CompactCommand {
    /// Quantises a controller's output (mV as in v1, compute time saturated at 255 µs).
    pub fn from_voltages(sequence: u8, voltage_v: &[f32; LEG_COUNT], compute_time_us: u32) -> Self {
        let v1 = Command::from_voltages(0, voltage_v, 0);
        CompactCommand {
            sequence,
            voltage_mv: v1.voltage_mv,
            compute_time_us: u8::try_from(compute_time_us).unwrap_or(COMPUTE_TIME_MAX_US),
        }
    }

    /// The lockstep `Command` the plant applies, numbered `sequence` (the plant's own count).
    pub fn to_command(&self, sequence: u16) -> Command {
        Command {
            sequence,
            voltage_mv: self.voltage_mv,
            compute_time_us: u16::from(self.compute_time_us),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn packing_round_trips_the_extremes_and_keeps_fields_apart() {
        for (measured, reference) in [
            ([0u32; 6], 0u32),
            ([LEG_OFFSET_MAX_UM; 6], LEG_OFFSET_MAX_UM),
            ([1, 2, 4, 8, 16, 65536], 131070),
            (
                [
                    LEG_OFFSET_MAX_UM,
                    0,
                    LEG_OFFSET_MAX_UM,
                    0,
                    LEG_OFFSET_MAX_UM,
                    0,
                ],
                1,
            ),
        ] {
            let sample = CompactSample {
                sequence: 7,
                measured_offset_um: measured,
                reference_offset_um: reference,
            };
            let packed = sample.pack_legs();
            assert_eq!(CompactSample::unpack_legs(7, &packed), Some(sample));
            assert_eq!(packed[14] & 0x80, 0, "bit 119 is reserved");
        }
        // Field 0 is the low 17 bits: 0x1ffff → ff ff 01.
        let sample = CompactSample {
            sequence: 0,
            measured_offset_um: [LEG_OFFSET_MAX_UM, 0, 0, 0, 0, 0],
            reference_offset_um: 0,
        };
        assert_eq!(sample.pack_legs()[..3], [0xff, 0xff, 0x01]);
        let mut reserved = [0u8; PACKED_LEG_BYTES];
        reserved[14] = 0x80;
        assert_eq!(CompactSample::unpack_legs(0, &reserved), None);
    }

    #[test]
    fn sequences_wrap_at_252_and_compare_by_half_the_circle() {
        assert_eq!(sequence_of(251), 251);
        assert_eq!(sequence_of(252), 0);
        assert!(is_newer(0, 251));
        assert!(is_newer(125, 251));
        assert!(!is_newer(126, 251));
        assert!(!is_newer(5, 5));
        assert!(!is_newer(4, 5));
        assert!(is_newer(5 + 125, 5) && !is_newer(5 + 127, 5));
        // The reference leg cycles 0..5 without a break across the wrap.
        let legs: std::vec::Vec<usize> = (246..258u64)
            .map(|k| reference_leg(sequence_of(k)))
            .collect();
        assert_eq!(legs, [0, 1, 2, 3, 4, 5, 0, 1, 2, 3, 4, 5]);
    }

    #[test]
    fn offsets_saturate_to_the_field() {
        assert_eq!(offset_from_um(230_000, 230_000), 0);
        assert_eq!(offset_from_um(229_999, 230_000), 0);
        assert_eq!(offset_from_um(350_000, 230_000), 120_000);
        assert_eq!(offset_from_um(400_000, 230_000), LEG_OFFSET_MAX_UM);
        assert!(PipelinedHandshake::origin_in_range(230_000));
        assert!(!PipelinedHandshake::origin_in_range(quant::I24_MAX - 100));
    }
}
