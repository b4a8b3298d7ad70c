//! The link-timing summary of a run (in `summary.json`): distributions of the recorded round-trip
//! latency, controller compute time and real-time jitter, the retransmission and miss counts,
//! and the achieved loop rate beside the one the wire allows at the chosen baud rate.

use crate::signals::{SignalGroup, SignalId, Trace};
use serde::{Deserialize, Serialize};
use stewart_protocol::{encode_frame, Command, Message, Pacing, PlantSample, MAX_FRAME_BYTES};

/// Bit times per byte on an 8N1 UART (start bit, 8 data bits, stop bit).
pub const BITS_PER_BYTE_8N1: u32 = 10;

/// The pacing as written in summaries and MCAP metadata.
pub fn pacing_name(pacing: Pacing) -> &'static str {
    match pacing {
        Pacing::Lockstep => "lockstep",
        Pacing::RealTime => "realtime",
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
    /// Of the finite values (real-time misses are NaN); `None` when there are none.
    /// Percentiles are the nearest-rank values of the sorted samples.
    pub fn of(values: impl Iterator<Item = f64>) -> Option<Distribution> {
        let mut sorted: Vec<f64> = values.filter(|v| v.is_finite()).collect();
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

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct TimingSummary {
    /// `lockstep` or `realtime`.
    pub pacing: String,
    pub baud: u32,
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
    /// PlantSample + Command frames, bytes (68 without the pose stream).
    pub wire_bytes_per_round_trip: usize,
    /// What the UART allows at `baud` (169.4 Hz at 115200 8N1). QEMU's UART model does not
    /// pace bytes at the baud rate, so the qemu target can exceed it.
    pub wire_limited_rate_hz: f64,
    /// Round trips per second of wall time over the run (hardware targets; `null` for `sim`,
    /// whose timing columns are deterministic zeros).
    pub achieved_rate_hz: Option<f64>,
}

impl TimingSummary {
    /// The signals [`TimingSummary::of`] reads besides `t`.
    pub fn signals() -> impl Iterator<Item = SignalId> {
        SignalId::of_group(SignalGroup::Timing)
    }

    /// From the `timing.*` columns of the recorded trace. `measured` is false for `sim`.
    pub fn of(trace: &Trace, pacing: Pacing, baud: u32, measured: bool) -> Option<TimingSummary> {
        if trace.is_empty() {
            return None;
        }
        let column = |c| trace.column(SignalId::new(SignalGroup::Timing, c));
        let last = |c| {
            trace
                .last(SignalId::new(SignalGroup::Timing, c))
                .unwrap_or(0.0)
        };
        // The first sample has no predecessor: its period is 0.
        let wall_s: f64 = column(0).sum();
        let achieved_rate_hz =
            (measured && wall_s > 0.0).then(|| (trace.len() - 1) as f64 / wall_s);
        Some(TimingSummary {
            pacing: pacing_name(pacing).to_string(),
            baud,
            round_trips: trace.len(),
            latency_s: Distribution::of(column(2)),
            compute_s: Distribution::of(column(3)),
            jitter_s: Distribution::of(column(1)),
            retransmissions: last(4) as u32,
            misses: last(5) as u32,
            wire_bytes_per_round_trip: wire_bytes_per_round_trip(),
            wire_limited_rate_hz: wire_limited_rate_hz(baud),
            achieved_rate_hz,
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
    }

    #[test]
    fn nearest_rank_percentiles_skip_misses() {
        let values = (1..=100).map(f64::from).chain([f64::NAN]);
        let d = Distribution::of(values).unwrap();
        assert_eq!((d.median, d.p95, d.max), (50.0, 95.0, 100.0));
        assert_eq!(Distribution::of([f64::NAN].into_iter()), None);
        let one = Distribution::of([3.0].into_iter()).unwrap();
        assert_eq!((one.median, one.p95, one.max), (3.0, 3.0, 3.0));
    }
}
