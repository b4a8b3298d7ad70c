//! Summary metrics of a run (in `summary.json`): final pose, tracking errors, step-response
//! figures per pose axis that has a step in its reference, peak current and energy drawn.

use crate::bounds::{Bound, BoundContext, SettlingBand};
use crate::signals::{SignalGroup, SignalId, Trace, POSE_AXES};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Metrics {
    /// `[x, y, z, roll, pitch, yaw]` at the last sample, m and rad.
    pub final_pose: [f64; 6],
    /// RMS and max |reference − pose| per pose axis over the run.
    pub rms_error_pose: [f64; 6],
    pub max_error_pose: [f64; 6],
    /// RMS and max |reference leg − measured leg| per leg, m.
    pub rms_error_leg_m: [f64; 6],
    pub max_error_leg_m: [f64; 6],
    /// Per pose axis whose reference moves by more than 1 µm / 1 µrad: 2 % settling time
    /// (null if it never settled) and overshoot in percent of the reference change.
    pub settling_time_s: BTreeMap<String, Option<f64>>,
    pub overshoot_percent: BTreeMap<String, Option<f64>>,
    /// Largest |current| of any leg, A.
    pub peak_current_a: f64,
    /// Electrical energy delivered to the motors over the run, J.
    pub energy_in_j: f64,
}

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

impl Metrics {
    /// The signals [`Metrics::of`] reads besides `t`.
    pub fn signals() -> impl Iterator<Item = SignalId> {
        [
            SignalGroup::Pose,
            SignalGroup::Reference,
            SignalGroup::Error,
            SignalGroup::LegError,
            SignalGroup::Current,
        ]
        .into_iter()
        .flat_map(SignalId::of_group)
        .chain([SignalId::new(SignalGroup::Energy, 3)])
    }

    pub fn of(trace: &Trace, context: &BoundContext) -> Option<Metrics> {
        if trace.is_empty() {
            return None;
        }
        let column = |g, c| SignalId::new(g, c);
        let last = |id: SignalId| trace.last(id).unwrap_or(f64::NAN);
        let first = |id: SignalId| trace.first(id).unwrap_or(f64::NAN);
        let final_pose = std::array::from_fn(|i| last(column(SignalGroup::Pose, i)));
        let rms_error_pose =
            std::array::from_fn(|i| rms(trace.column(column(SignalGroup::Error, i))));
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
            let settle = Bound::SettlingTime {
                signal: pose,
                max_s: f64::INFINITY,
                target: None,
                band: SettlingBand::PercentOfStep(2.0),
                hold_s: None,
                start_s,
            }
            .evaluate(trace, context);
            let overshoot = Bound::Overshoot {
                signal: pose,
                max_percent: f64::INFINITY,
                target: None,
                start_s,
            }
            .evaluate(trace, context);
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
}
