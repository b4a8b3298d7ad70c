//! Test-only oracle: the trace-based evaluation the runner used before it judged runs online
//! (kept verbatim but for `self` → `bound` and the trace accessors), against which the tests
//! prove the [`Judge`](super::Judge) gives bit-identical metrics and timing; the bounds' own
//! oracles are their families' `on_trace` (`stewart_scenario::bounds`).

use crate::metrics::Metrics;
use crate::target::timing::{
    pacing_name, wire_bytes_per_round_trip, wire_limited_rate_hz, Distribution, TimingSummary,
};
use std::collections::BTreeMap;
use stewart_protocol::Pacing;
use stewart_scenario::bounds::step::{self, SettlingBand};
use stewart_scenario::bounds::{Bound, BoundContext};
use stewart_scenario::signals::{SignalGroup, SignalId, Trace, POSE_AXES};

fn rms(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v * v, n + 1));
    if n == 0 {
        0.0
    } else {
        (sum / n as f64).sqrt()
    }
}

fn max_abs(values: impl Iterator<Item = f64>) -> f64 {
    values.fold(0.0, |m: f64, v| m.max(v.abs()))
}

/// The metrics of the whole trace, as the runner gave them before judging online.
pub fn metrics(trace: &Trace, context: &BoundContext) -> Option<Metrics> {
    if trace.is_empty() {
        return None;
    }
    let column = |g, c| SignalId::new(g, c);
    let last = |id: SignalId| trace.column(id).last().unwrap_or(f64::NAN);
    let first = |id: SignalId| trace.column(id).next().unwrap_or(f64::NAN);
    let final_pose = std::array::from_fn(|i| last(column(SignalGroup::Pose, i)));
    let rms_error_pose = std::array::from_fn(|i| rms(trace.column(column(SignalGroup::Error, i))));
    let max_error_pose =
        std::array::from_fn(|i| max_abs(trace.column(column(SignalGroup::Error, i))));
    let rms_error_leg_m =
        std::array::from_fn(|i| rms(trace.column(column(SignalGroup::LegError, i))));
    let max_error_leg_m =
        std::array::from_fn(|i| max_abs(trace.column(column(SignalGroup::LegError, i))));
    let mut settling_time_s = BTreeMap::new();
    let mut overshoot_percent = BTreeMap::new();
    for (axis, name) in POSE_AXES.iter().enumerate() {
        let reference = column(SignalGroup::Reference, axis);
        let moved = (last(reference) - first(reference)).abs();
        if moved <= 1e-6 {
            continue;
        }
        let pose = column(SignalGroup::Pose, axis);
        // The step starts when the reference first leaves its initial value.
        let start_s = trace
            .series(reference)
            .find(|(_, r)| (r - first(reference)).abs() > 1e-9)
            .map_or(0.0, |(t, _)| t);
        let settle = Bound::from(step::Bound::SettlingTime {
            signal: pose,
            max_s: f64::INFINITY,
            target: None,
            band: SettlingBand::PercentOfStep(2.0),
            hold_s: None,
            start_s,
        })
        .on_trace(trace, context);
        let overshoot = Bound::from(step::Bound::Overshoot {
            signal: pose,
            max_percent: f64::INFINITY,
            target: None,
            start_s,
        })
        .on_trace(trace, context);
        settling_time_s.insert(name.to_string(), settle.actual);
        overshoot_percent.insert(name.to_string(), overshoot.actual);
    }
    let peak_current_a = (0..6)
        .map(|leg| max_abs(trace.column(column(SignalGroup::Current, leg))))
        .fold(0.0, f64::max);
    let energy_in_j = last(column(SignalGroup::Energy, 3));
    Some(Metrics {
        final_pose,
        rms_error_pose,
        max_error_pose,
        rms_error_leg_m,
        max_error_leg_m,
        settling_time_s,
        overshoot_percent,
        peak_current_a,
        energy_in_j,
    })
}

/// Nearest-rank median/p95 and max of the finite values.
fn distribution(values: impl Iterator<Item = f64>) -> Option<Distribution> {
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

/// The timing summary of the whole trace, as the runner gave it before judging online.
pub fn timing(trace: &Trace, pacing: Pacing, baud: u32, measured: bool) -> Option<TimingSummary> {
    if trace.is_empty() {
        return None;
    }
    let column = |c| trace.column(SignalId::new(SignalGroup::Timing, c));
    let last = |c| {
        trace
            .column(SignalId::new(SignalGroup::Timing, c))
            .last()
            .unwrap_or(0.0)
    };
    // The first sample has no predecessor: its period is 0.
    let wall_s: f64 = column(0).sum();
    let achieved_rate_hz = (measured && wall_s > 0.0).then(|| (trace.len() - 1) as f64 / wall_s);
    Some(TimingSummary {
        pacing: pacing_name(pacing).to_string(),
        baud: measured.then_some(baud),
        round_trips: trace.len(),
        latency_s: distribution(column(2)),
        compute_s: distribution(column(3)),
        jitter_s: distribution(column(1)),
        retransmissions: last(4) as u32,
        misses: last(5) as u32,
        late_commands: last(6) as u32,
        backlog_bytes: distribution(column(7)),
        wire_bytes_per_round_trip: wire_bytes_per_round_trip(),
        wire_limited_rate_hz: measured.then(|| wire_limited_rate_hz(baud)),
        achieved_rate_hz,
        scheduling: None,
    })
}
