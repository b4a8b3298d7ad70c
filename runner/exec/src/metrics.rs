//! Summary metrics of a run (in `summary.json`): final pose, tracking errors, step-response
//! figures per pose axis that has a step in its reference, peak current and energy drawn —
//! accumulated sample by sample as the run goes ([`MetricsCheck`]).

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use stewart_scenario::bounds::step::{self, SettlingBand};
use stewart_scenario::bounds::{Bound, BoundCheck, BoundContext, FinalReference};
use stewart_scenario::signals::{SampleRow, SignalGroup, SignalId, POSE_AXES};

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

/// Σ value² and max |value| of one error signal.
#[derive(Debug, Clone, Copy, Default)]
struct ErrorFigures {
    sum_of_squares: f64,
    max_abs: f64,
}

impl ErrorFigures {
    fn push(&mut self, value: f64) {
        self.sum_of_squares += value * value;
        self.max_abs = self.max_abs.max(value.abs());
    }

    fn rms(&self, samples: usize) -> f64 {
        (self.sum_of_squares / samples as f64).sqrt()
    }
}

/// The step of one pose axis, judged from where its reference first leaves its first value.
#[derive(Debug, Clone)]
struct AxisStep {
    settling: BoundCheck,
    overshoot: BoundCheck,
}

impl AxisStep {
    fn starting(axis: usize, start_s: f64, final_reference: &FinalReference) -> AxisStep {
        let pose = SignalId::new(SignalGroup::Pose, axis);
        AxisStep {
            settling: Bound::from(step::Bound::SettlingTime {
                signal: pose,
                max_s: f64::INFINITY,
                target: None,
                band: SettlingBand::PercentOfStep(2.0),
                hold_s: None,
                start_s,
            })
            .check(final_reference),
            overshoot: Bound::from(step::Bound::Overshoot {
                signal: pose,
                max_percent: f64::INFINITY,
                target: None,
                start_s,
            })
            .check(final_reference),
        }
    }
}

/// The metrics of a run as it goes: fed every sample row ([`MetricsCheck::push`]), then
/// [`MetricsCheck::finish`]ed. Samples are more than 1e-12 s apart (periods are whole µs), so
/// an axis's step starts at the sample where its reference leaves its first value.
#[derive(Debug, Clone)]
pub struct MetricsCheck {
    final_reference: FinalReference,
    samples: usize,
    pose_error: [ErrorFigures; 6],
    leg_error: [ErrorFigures; 6],
    peak_current_a: [f64; 6],
    /// The reference pose at the first sample.
    first_reference: [f64; 6],
    steps: [Option<AxisStep>; 6],
}

impl MetricsCheck {
    pub fn new(final_reference: &FinalReference) -> MetricsCheck {
        MetricsCheck {
            final_reference: *final_reference,
            samples: 0,
            pose_error: Default::default(),
            leg_error: Default::default(),
            peak_current_a: [0.0; 6],
            first_reference: [f64::NAN; 6],
            steps: Default::default(),
        }
    }

    /// Takes the run's next sample row.
    pub fn push(&mut self, row: &SampleRow) {
        let group = |g: SignalGroup| &row[g.offset()..g.offset() + 6];
        let reference = group(SignalGroup::Reference);
        if self.samples == 0 {
            self.first_reference.copy_from_slice(reference);
        }
        for (axis, &r) in reference.iter().enumerate() {
            let first = self.first_reference[axis];
            // A NaN first or final reference starts at 0 s: `moved` is then NaN, which the
            // axis counts, and the step is measured from 0 s (its figures do not depend on
            // where it starts when the target is NaN).
            let start_s = if self.samples == 0
                && (first.is_nan() || self.final_reference.pose[axis].is_nan())
            {
                Some(0.0)
            } else {
                ((r - first).abs() > 1e-9).then_some(row[0])
            };
            if let (None, Some(start_s)) = (&self.steps[axis], start_s) {
                self.steps[axis] = Some(AxisStep::starting(axis, start_s, &self.final_reference));
            }
            if let Some(step) = &mut self.steps[axis] {
                step.settling.push(row);
                step.overshoot.push(row);
            }
        }
        for (figures, &e) in self.pose_error.iter_mut().zip(group(SignalGroup::Error)) {
            figures.push(e);
        }
        for (figures, &e) in self.leg_error.iter_mut().zip(group(SignalGroup::LegError)) {
            figures.push(e);
        }
        for (peak_a, &current_a) in self
            .peak_current_a
            .iter_mut()
            .zip(group(SignalGroup::Current))
        {
            *peak_a = peak_a.max(current_a.abs());
        }
        self.samples += 1;
    }

    /// The metrics, given the run's last row (`None`: no samples, no metrics) and how it
    /// ended (a diverged run's step figures are null).
    pub fn finish(self, last_row: Option<&SampleRow>, context: &BoundContext) -> Option<Metrics> {
        let last_row = last_row?;
        let last = |g: SignalGroup, c: usize| last_row[SignalId::new(g, c).column()];
        let mut settling_time_s = BTreeMap::new();
        let mut overshoot_percent = BTreeMap::new();
        for (axis, (name, step)) in POSE_AXES.iter().zip(self.steps).enumerate() {
            let moved = (last(SignalGroup::Reference, axis) - self.first_reference[axis]).abs();
            if moved <= 1e-6 {
                continue;
            }
            // A reference that moved has left its first value by the last sample (or started
            // at 0 s for being NaN), unless the run diverged with a NaN reference: then, as on
            // every diverged run, there are no step figures.
            let (settle, overshoot) = match step {
                Some(step) => (
                    step.settling.finish(Some(last_row), context).actual,
                    step.overshoot.finish(Some(last_row), context).actual,
                ),
                None => (None, None),
            };
            settling_time_s.insert(name.to_string(), settle);
            overshoot_percent.insert(name.to_string(), overshoot);
        }
        Some(Metrics {
            final_pose: std::array::from_fn(|i| last(SignalGroup::Pose, i)),
            rms_error_pose: self.pose_error.map(|e| e.rms(self.samples)),
            max_error_pose: self.pose_error.map(|e| e.max_abs),
            rms_error_leg_m: self.leg_error.map(|e| e.rms(self.samples)),
            max_error_leg_m: self.leg_error.map(|e| e.max_abs),
            settling_time_s,
            overshoot_percent,
            peak_current_a: self.peak_current_a.into_iter().fold(0.0, f64::max),
            energy_in_j: last(SignalGroup::Energy, 3),
        })
    }
}
