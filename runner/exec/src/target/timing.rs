//! The link-timing summary of a run (in `summary.json`): distributions of the recorded round-trip
//! latency, controller compute time and real-time jitter, the retransmission, miss and
//! late-command counts, how far behind the link fell (the real-time backlog in bytes), and the
//! achieved loop rate beside the one the wire allows at the chosen baud rate —
//! accumulated sample by sample as the run goes ([`TimingCheck`]).

use serde::{Deserialize, Serialize};
use stewart_protocol::{
    encode_frame, Command, CompactCommand, CompactSample, Message, Pacing, PlantSample,
    MAX_FRAME_BYTES,
};
use stewart_scenario::signals::{SampleRow, SignalGroup, SignalId};

/// Bit times per byte on an 8N1 UART (start bit, 8 data bits, stop bit).
pub const BITS_PER_BYTE_8N1: u32 = 10;

/// The pacing as written in summaries and MCAP metadata.
pub fn pacing_name(pacing: Pacing) -> &'static str {
    match pacing {
        Pacing::Lockstep => "lockstep",
        Pacing::RealTime => "realtime",
    }
}

/// The pacing as written in summaries and MCAP metadata, with the mode: `lockstep` and
/// `realtime` (lockstep v1), `pipelined` (real time) and `pipelined-lockstep` (PROTOCOL.md §13).
pub fn mode_pacing_name(pacing: Pacing, pipelined: bool) -> &'static str {
    match (pacing, pipelined) {
        (pacing, false) => pacing_name(pacing),
        (Pacing::RealTime, true) => "pipelined",
        (Pacing::Lockstep, true) => "pipelined-lockstep",
    }
}

/// Median, 95th percentile and maximum of a measured quantity.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct Distribution {
    pub median: f64,
    pub p95: f64,
    pub max: f64,
}

impl Distribution {
    /// Of finite values; `None` when there are none. Percentiles are the nearest-rank values
    /// of the sorted samples.
    fn of_finite(mut sorted: Vec<f64>) -> Option<Distribution> {
        if sorted.is_empty() {
            return None;
        }
        sorted.sort_by(f64::total_cmp);
        let rank =
            |p: f64| sorted[((p * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len()) - 1];
        Some(Distribution {
            median: rank(0.5),
            p95: rank(0.95),
            max: sorted[sorted.len() - 1],
        })
    }
}

/// The finite values of a measured column (real-time misses are NaN), in O(1) memory while
/// they are all the same (bit for bit, as `sim`'s zeros are): the values are stored only once
/// one differs.
#[derive(Debug, Clone, Default)]
enum FiniteValues {
    #[default]
    None,
    Repeated {
        value: f64,
        count: usize,
    },
    Stored(Vec<f64>),
}

impl FiniteValues {
    fn push(&mut self, value: f64) {
        if !value.is_finite() {
            return;
        }
        match self {
            FiniteValues::None => *self = FiniteValues::Repeated { value, count: 1 },
            FiniteValues::Repeated {
                value: repeated,
                count,
            } if repeated.to_bits() == value.to_bits() => *count += 1,
            FiniteValues::Repeated {
                value: repeated,
                count,
            } => {
                let mut stored = vec![*repeated; *count];
                stored.push(value);
                *self = FiniteValues::Stored(stored);
            }
            FiniteValues::Stored(stored) => stored.push(value),
        }
    }

    fn distribution(self) -> Option<Distribution> {
        match self {
            FiniteValues::None => None,
            // Every rank of n equal values is that value.
            FiniteValues::Repeated { value, .. } => Some(Distribution {
                median: value,
                p95: value,
                max: value,
            }),
            FiniteValues::Stored(values) => Distribution::of_finite(values),
        }
    }
}

/// Bytes of one round trip on the wire: a PlantSample frame and a Command frame (PROTOCOL.md §8).
pub fn wire_bytes_per_round_trip() -> usize {
    let mut frame = [0u8; MAX_FRAME_BYTES];
    let mut len = |message: &Message| encode_frame(message, &mut frame).expect("fixed-size frame");
    let sample = PlantSample::from_si(0, 0.0, &[0.0; 6], &[0.0; 6]);
    let command = Command::from_voltages(0, &[0.0; 6], 0);
    len(&Message::PlantSample(sample)) + len(&Message::Command(command))
}

/// Round trips per second a UART at `baud` 8N1 can carry (frames back to back).
pub fn wire_limited_rate_hz(baud: u32) -> f64 {
    f64::from(baud) / f64::from(BITS_PER_BYTE_8N1) / wire_bytes_per_round_trip() as f64
}

/// Bytes of the fuller direction of one pipelined period: a CompactSample frame (21) against a
/// CompactCommand frame (19), sent at once in both directions (PROTOCOL.md §13.7).
pub fn pipelined_wire_bytes_per_period() -> usize {
    let mut frame = [0u8; MAX_FRAME_BYTES];
    let mut len = |message: &Message| encode_frame(message, &mut frame).expect("fixed-size frame");
    let sample =
        CompactSample::from_sample(&PlantSample::from_si(0, 0.0, &[0.0; 6], &[0.0; 6]), 0, 0);
    let command = CompactCommand::from_voltages(0, &[0.0; 6], 0);
    len(&Message::CompactSample(sample)).max(len(&Message::CompactCommand(command)))
}

/// The bytes a period costs on the wire: the round trip of lockstep v1, or the fuller direction
/// of the pipelined mode.
pub fn wire_bytes_per_period(pipelined: bool) -> usize {
    if pipelined {
        pipelined_wire_bytes_per_period()
    } else {
        wire_bytes_per_round_trip()
    }
}

/// Periods per second the wire allows at `baud` 8N1 in the mode.
pub fn wire_limited_rate_hz_in(pipelined: bool, baud: u32) -> f64 {
    f64::from(baud) / f64::from(BITS_PER_BYTE_8N1) / wire_bytes_per_period(pipelined) as f64
}

/// The shortest period, whole µs, that fits the mode's bytes per period at `baud` 8N1 (5903 µs
/// for lockstep v1, 1823 µs pipelined, at 115200).
pub fn shortest_period_us_in(pipelined: bool, baud: u32) -> u64 {
    wire_time_us(wire_bytes_per_period(pipelined), baud)
}

/// The time `bytes` take on a UART at `baud` 8N1, whole µs rounded up.
pub fn wire_time_us(bytes: usize, baud: u32) -> u64 {
    let bits = bytes as u64 * u64::from(BITS_PER_BYTE_8N1);
    (bits * 1_000_000).div_ceil(u64::from(baud.max(1)))
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct TimingSummary {
    /// `lockstep` or `realtime`.
    pub pacing: String,
    /// The serial link's baud rate (hardware targets; `null` for `sim`, which has no link).
    pub baud: Option<u32>,
    /// Samples exchanged with the controller.
    pub round_trips: usize,
    /// Sample sent → command received, wall clock on the host, s.
    pub latency_s: Option<Distribution>,
    /// The controller's compute time as it reports it in each Command, s.
    pub compute_s: Option<Distribution>,
    /// Real time: how late samples left against their schedule, s (0 in lockstep).
    pub jitter_s: Option<Distribution>,
    pub retransmissions: u32,
    pub misses: u32,
    /// Real time: commands that arrived after their sample's deadline (0 in lockstep).
    pub late_commands: u32,
    /// Real time: bytes of the samples sent whose command had not arrived by each sample's
    /// deadline — how far behind a link slower than the loop fell (0 in lockstep).
    pub backlog_bytes: Option<Distribution>,
    /// PlantSample + Command frames, bytes (68 without the pose stream); in the pipelined mode
    /// the fuller direction's frame (21: the sample and the command travel at once).
    pub wire_bytes_per_round_trip: usize,
    /// What the UART allows at `baud` (169.4 Hz at 115200 8N1; `null` for `sim`). QEMU's UART
    /// model does not pace bytes at the baud rate, so the qemu target can exceed it.
    pub wire_limited_rate_hz: Option<f64>,
    /// Round trips per second of wall time over the run (hardware targets; `null` for `sim`,
    /// whose timing columns are deterministic zeros).
    pub achieved_rate_hz: Option<f64>,
    /// Real time on a hardware target: the plant loop thread's scheduling, `fifo-50` or
    /// `normal` (crate::scheduling); absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scheduling: Option<String>,
}

impl TimingSummary {
    /// A run in the pipelined mode: its pacing name, and the bytes per period and wire limit
    /// of its fuller direction (21 bytes, 548.6 Hz at 115200) instead of lockstep v1's.
    pub fn set_pipelined(&mut self, pacing: Pacing, baud: u32) {
        self.pacing = mode_pacing_name(pacing, true).to_string();
        self.wire_bytes_per_round_trip = wire_bytes_per_period(true);
        if self.wire_limited_rate_hz.is_some() {
            self.wire_limited_rate_hz = Some(wire_limited_rate_hz_in(true, baud));
        }
    }
}

/// The timing summary of a run as it goes: fed every sample row ([`TimingCheck::push`]),
/// then [`TimingCheck::finish`]ed.
#[derive(Debug, Clone, Default)]
pub struct TimingCheck {
    samples: usize,
    /// Σ of the wall-clock periods (the first sample has no predecessor: its period is 0).
    wall_s: f64,
    jitter_s: FiniteValues,
    latency_s: FiniteValues,
    compute_s: FiniteValues,
    backlog_bytes: FiniteValues,
}

impl TimingCheck {
    /// Takes the run's next sample row.
    pub fn push(&mut self, row: &SampleRow) {
        let timing = |c| row[SignalId::new(SignalGroup::Timing, c).column()];
        self.samples += 1;
        self.wall_s += timing(0);
        self.jitter_s.push(timing(1));
        self.latency_s.push(timing(2));
        self.compute_s.push(timing(3));
        self.backlog_bytes.push(timing(7));
    }

    /// The summary, given the run's last row (`None`: no samples, no summary). `measured` is
    /// false for `sim`.
    pub fn finish(
        self,
        last_row: Option<&SampleRow>,
        pacing: Pacing,
        baud: u32,
        measured: bool,
    ) -> Option<TimingSummary> {
        let last_row = last_row?;
        let last = |c| last_row[SignalId::new(SignalGroup::Timing, c).column()];
        let achieved_rate_hz =
            (measured && self.wall_s > 0.0).then(|| (self.samples - 1) as f64 / self.wall_s);
        Some(TimingSummary {
            pacing: pacing_name(pacing).to_string(),
            baud: measured.then_some(baud),
            round_trips: self.samples,
            latency_s: self.latency_s.distribution(),
            compute_s: self.compute_s.distribution(),
            jitter_s: self.jitter_s.distribution(),
            retransmissions: last(4) as u32,
            misses: last(5) as u32,
            late_commands: last(6) as u32,
            backlog_bytes: self.backlog_bytes.distribution(),
            wire_bytes_per_round_trip: wire_bytes_per_round_trip(),
            wire_limited_rate_hz: measured.then(|| wire_limited_rate_hz(baud)),
            achieved_rate_hz,
            scheduling: None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wire_rate_at_115200_is_the_protocols_169_hz() {
        // PROTOCOL.md §8: 47 + 21 bytes, 680 bit times = 5.903 ms per round trip.
        assert_eq!(wire_bytes_per_round_trip(), 68);
        assert!((wire_limited_rate_hz(115_200) - 115_200.0 / 680.0).abs() < 1e-9);
        assert!((wire_limited_rate_hz(115_200) - 169.41).abs() < 0.01);
        // 680 bit times at 115200 baud: 5902.78 µs, rounded up to whole µs.
        assert_eq!(shortest_period_us_in(false, 115_200), 5903);
        assert_eq!(shortest_period_us_in(false, 921_600), 738);
        assert!(
            1e6 / shortest_period_us_in(false, 230_400) as f64 <= wire_limited_rate_hz(230_400)
        );
    }

    #[test]
    fn pipelined_wire_limits_are_those_of_protocol_md_13_7() {
        assert_eq!(wire_bytes_per_period(true), 21);
        assert_eq!(wire_bytes_per_period(false), 68);
        for (baud, hz, us) in [
            (115_200, 548.571, 1823),
            (230_400, 1097.143, 912),
            (921_600, 4388.571, 228),
        ] {
            assert!(
                (wire_limited_rate_hz_in(true, baud) - hz).abs() < 1e-3,
                "{baud}"
            );
            assert_eq!(shortest_period_us_in(true, baud), us, "{baud}");
        }
    }

    fn distribution(values: impl IntoIterator<Item = f64>) -> Option<Distribution> {
        let mut column = FiniteValues::default();
        values.into_iter().for_each(|v| column.push(v));
        column.distribution()
    }

    #[test]
    fn nearest_rank_percentiles_skip_misses() {
        let values = (1..=100).rev().map(f64::from).chain([f64::NAN]);
        let d = distribution(values).unwrap();
        assert_eq!((d.median, d.p95, d.max), (50.0, 95.0, 100.0));
        assert_eq!(distribution([f64::NAN]), None);
        let one = distribution([3.0]).unwrap();
        assert_eq!((one.median, one.p95, one.max), (3.0, 3.0, 3.0));
    }

    #[test]
    fn equal_values_are_stored_once_until_one_differs() {
        let mut column = FiniteValues::default();
        for v in [0.0, f64::NAN, 0.0, 0.0] {
            column.push(v);
        }
        assert!(matches!(
            column,
            FiniteValues::Repeated {
                value: 0.0,
                count: 3
            }
        ));
        // −0 is not the same value: the column is stored, and −0 sorts below +0.
        column.push(-0.0);
        let FiniteValues::Stored(stored) = &column else {
            panic!("{column:?}");
        };
        assert_eq!(stored.len(), 4);
        let d = column.distribution().unwrap();
        assert_eq!(d.median.to_bits(), 0.0f64.to_bits());
        let mut column = FiniteValues::default();
        (0..10).for_each(|_| column.push(2.5));
        column.push(1.0);
        let d = column.distribution().unwrap();
        assert_eq!((d.median, d.p95, d.max), (2.5, 2.5, 2.5));
    }
}
