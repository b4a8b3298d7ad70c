//! Judges a run as it goes: its bounds, [`Metrics`] and [`TimingSummary`] are accumulated from
//! each sample row, so a run's memory does not grow with its samples (except for what needs
//! past values: the measured timing columns once they vary, and a rise or settling time whose
//! target is the signal's own final value).
//!
//! The default target of a step is the reference's value at the last sample. A bound is only
//! evaluated on a completed run (on a diverged one it is "not evaluated"), and a completed
//! run's last sample is at t = periods × period, where the reference is known before the run:
//! the [`FinalReference`] the judge is given. [`Judge::finish`] checks that the run did end
//! there.

use crate::metrics::{Metrics, MetricsCheck};
use crate::target::timing::{TimingCheck, TimingSummary};
use stewart_protocol::Pacing;
use stewart_scenario::bounds::{Bound, BoundCheck, BoundContext, BoundOutcome, FinalReference};
use stewart_scenario::signals::SampleRow;

/// The running judgement of one run: [`Judge::push`] every sample row in time order, then
/// [`Judge::finish`].
#[derive(Debug, Clone)]
pub struct Judge {
    bounds: Vec<BoundCheck>,
    metrics: MetricsCheck,
    timing: TimingCheck,
    final_reference: FinalReference,
    samples: usize,
    /// Time of the last row pushed.
    end_s: Option<f64>,
}

/// The verdict of a run: what its report shows.
#[derive(Debug, Clone, PartialEq)]
pub struct Judgement {
    pub bounds: Vec<BoundOutcome>,
    pub metrics: Option<Metrics>,
    pub timing: Option<TimingSummary>,
    pub samples: usize,
    /// Time of the last sample (0 without samples), s.
    pub simulated_s: f64,
}

impl Judge {
    /// A judge of `bounds` on a run whose reference ends at `final_reference`.
    pub fn new(bounds: &[Bound], final_reference: FinalReference) -> Judge {
        Judge {
            bounds: bounds.iter().map(|b| b.check(&final_reference)).collect(),
            metrics: MetricsCheck::new(&final_reference),
            timing: TimingCheck::default(),
            final_reference,
            samples: 0,
            end_s: None,
        }
    }

    /// Takes the run's next sample row.
    pub fn push(&mut self, row: &SampleRow) {
        for bound in &mut self.bounds {
            bound.push(row);
        }
        self.metrics.push(row);
        self.timing.push(row);
        self.samples += 1;
        self.end_s = Some(row[0]);
    }

    /// Time of the last sample so far.
    pub fn end_s(&self) -> Option<f64> {
        self.end_s
    }

    /// The verdict once the run has ended as `context` says (diverged or completed), given the
    /// last row pushed (the run's own buffer: the judge does not copy every row to keep it;
    /// ignored when no row was pushed). `pacing`, `baud` and `measured` (false for `sim`) go to
    /// the timing summary.
    ///
    /// # Panics
    /// If `last_row` is not the last row pushed, or a completed run's last row does not hold the
    /// final reference the judge was given: the runner then judged against a wrong row or
    /// target (a bug, which the run reports as its error).
    pub fn finish(
        self,
        last_row: &SampleRow,
        context: &BoundContext,
        pacing: Pacing,
        baud: u32,
        measured: bool,
    ) -> Judgement {
        let last_row = self.end_s.map(|end_s| {
            assert_eq!(
                last_row[0].to_bits(),
                end_s.to_bits(),
                "the row the run was finished with is not its last one (runner bug)"
            );
            last_row
        });
        let simulated_s = self.end_s.unwrap_or(0.0);
        if let (None, Some(row)) = (&context.divergence, last_row) {
            assert!(
                self.final_reference.is_in(row),
                "the run ended at t = {} s without the final reference it was judged against \
                 (runner bug: the final reference must be the reference at the last sample)",
                row[0]
            );
        }
        Judgement {
            bounds: self
                .bounds
                .into_iter()
                .map(|b| b.finish(last_row, context))
                .collect(),
            metrics: self.metrics.finish(last_row, context),
            timing: self.timing.finish(last_row, pacing, baud, measured),
            samples: self.samples,
            simulated_s,
        }
    }
}

#[cfg(test)]
mod trace_oracle;

#[cfg(test)]
mod tests {
    use super::*;
    use stewart_scenario::signals::{SignalGroup, SignalId, Trace, SIGNAL_COUNT};

    fn signal(group: SignalGroup, component: usize) -> SignalId {
        SignalId::new(group, component)
    }

    /// How the synthetic run's timing columns look.
    #[derive(Clone, Copy)]
    enum Timing {
        /// All zeros, as `sim` records them.
        Lockstep,
        /// Varying latencies and compute times, real-time misses (NaN) and growing counts.
        RealTimeWithMisses,
    }

    /// A synthetic run of `samples` rows, one per ms: the reference steps z 0 → 1 at 0.1 s and
    /// roll 0 → −0.3 at 0.2 s and holds x at 0.2; the pose follows with damped oscillation,
    /// rounded so that extremes repeat (z knocked out of its band and back at 0.3 s); every
    /// other column is a different function of time.
    fn synthetic_rows(samples: usize, timing: Timing) -> Vec<SampleRow> {
        let mut noise = 0x2545_f491_4f6c_dd1d_u64;
        (0..samples)
            .map(|k| {
                noise ^= noise << 13;
                noise ^= noise >> 7;
                noise ^= noise << 17;
                let jitter = (noise >> 11) as f64 / (1u64 << 53) as f64;
                let t = k as f64 * 1e-3;
                let mut row: SampleRow = std::array::from_fn(|c| {
                    (c as f64 * 0.37 + t * (1.0 + c as f64)).sin() * (c as f64 + 1.0)
                });
                row[0] = t;
                let follow = |step_s: f64, size: f64, tau_s: f64| {
                    if t < step_s {
                        0.0
                    } else {
                        let s = t - step_s;
                        let v = size * (1.0 - (-s / tau_s).exp() * (60.0 * s).cos());
                        (v * 1e3).round() / 1e3
                    }
                };
                let mut reference = [0.2, 0.0, 0.0, 0.0, 0.0, 0.0];
                reference[2] = if t >= 0.1 { 1.0 } else { 0.0 };
                reference[3] = if t >= 0.2 { -0.3 } else { 0.0 };
                let pose = [
                    0.2 + 1e-7 * (jitter - 0.5),
                    0.01 * (7.0 * t).sin(),
                    // A knock at 0.3 s leaves the settling band for 20 ms.
                    follow(0.1, 1.0, 0.03) + if (0.3..0.32).contains(&t) { 0.05 } else { 0.0 },
                    follow(0.2, -0.3, 0.05),
                    0.0,
                    1e-3 * t,
                ];
                for axis in 0..6 {
                    row[SignalGroup::Reference.offset() + axis] = reference[axis];
                    row[SignalGroup::Pose.offset() + axis] = pose[axis];
                    row[SignalGroup::Error.offset() + axis] = reference[axis] - pose[axis];
                }
                for leg in 0..6 {
                    let length_m = 0.5 + 0.02 * pose[2] + 0.001 * leg as f64;
                    let reference_m = 0.5 + 0.02 * reference[2] + 0.001 * leg as f64;
                    let measured_m = length_m + 1e-6 * (jitter - 0.5);
                    row[SignalGroup::LegLength.offset() + leg] = length_m;
                    row[SignalGroup::ReferenceLeg.offset() + leg] = reference_m;
                    row[SignalGroup::MeasuredLeg.offset() + leg] = measured_m;
                    row[SignalGroup::LegError.offset() + leg] = reference_m - measured_m;
                    // Legs 2 and 5 peak at the same |v|, at different times.
                    let phase = if leg == 4 { 0.5 } else { 0.0 };
                    let voltage_v = (12.0 * (9.0 * t + phase).sin()).round();
                    row[SignalGroup::Voltage.offset() + leg] = match leg {
                        1 | 4 => voltage_v,
                        _ => 0.5 * voltage_v,
                    };
                }
                row[signal(SignalGroup::Energy, 3).column()] = 2.0 * t;
                let timing_row = match timing {
                    Timing::Lockstep => [0.0; 8],
                    Timing::RealTimeWithMisses => {
                        let missed = k % 37 == 5;
                        let late = |v: f64| if missed { f64::NAN } else { v };
                        [
                            if k == 0 { 0.0 } else { 1e-3 + 1e-5 * jitter },
                            late(2e-6 * jitter),
                            late(4e-4 + 1e-4 * jitter),
                            late(5e-5 + ((k / 10) % 3) as f64 * 1e-6),
                            (k / 100) as f64,
                            (k / 37) as f64,
                            (k / 41) as f64,
                            if missed {
                                47.0 * (k % 3 + 1) as f64
                            } else {
                                0.0
                            },
                        ]
                    }
                };
                row[SignalGroup::Timing.offset()..][..8].copy_from_slice(&timing_row);
                row
            })
            .collect()
    }

    /// The reference at the run's last sample, as the runner computes it in advance.
    fn final_reference_of(row: &SampleRow) -> FinalReference {
        FinalReference {
            pose: std::array::from_fn(|i| row[SignalGroup::Reference.offset() + i]),
            leg_m: std::array::from_fn(|i| row[SignalGroup::ReferenceLeg.offset() + i]),
        }
    }

    fn context(divergence: Option<&str>) -> BoundContext {
        BoundContext {
            stroke_min_m: 0.49,
            stroke_max_m: 0.53,
            supply_v: 12.0,
            divergence: divergence.map(str::to_string),
        }
    }

    /// `{:?}` of a verdict: equal strings mean bit-identical numbers (NaN included).
    fn exactly<T: std::fmt::Debug>(value: &T) -> String {
        format!("{value:?}")
    }

    /// Judges `rows` online and with the trace-based oracle; asserts both agree exactly.
    fn assert_same_verdicts(
        rows: &[SampleRow],
        final_reference: FinalReference,
        context: &BoundContext,
        pacing: Pacing,
        measured: bool,
    ) -> Judgement {
        let bounds = Bound::examples();
        let mut judge = Judge::new(&bounds, final_reference);
        let mut trace = Trace::with_capacity(rows.len());
        for row in rows {
            judge.push(row);
            trace.push(row);
        }
        // An empty run hands over the row buffer as it was made: any row, ignored.
        let last_row = rows.last().copied().unwrap_or([0.0; SIGNAL_COUNT]);
        let judgement = judge.finish(&last_row, context, pacing, 115_200, measured);
        for (bound, online) in bounds.iter().zip(&judgement.bounds) {
            let oracle = bound.on_trace(&trace, context);
            assert_eq!(exactly(online), exactly(&oracle), "{bound:?}");
        }
        assert_eq!(
            exactly(&judgement.metrics),
            exactly(&trace_oracle::metrics(&trace, context))
        );
        assert_eq!(
            exactly(&judgement.timing),
            exactly(&trace_oracle::timing(&trace, pacing, 115_200, measured))
        );
        assert_eq!(judgement.samples, trace.len());
        judgement
    }

    #[test]
    fn a_completed_run_is_judged_as_its_whole_trace_was() {
        let rows = synthetic_rows(400, Timing::Lockstep);
        let judgement = assert_same_verdicts(
            &rows,
            final_reference_of(rows.last().unwrap()),
            &context(None),
            Pacing::Lockstep,
            false,
        );
        // The cases compared are the ones meant: passes and failures, measured and not.
        let outcomes = &judgement.bounds;
        assert!(outcomes.iter().any(|o| o.pass) && outcomes.iter().any(|o| !o.pass));
        for needle in [
            "no samples in [10.00, end] s",
            "never settled",
            "never reached",
            "no step to measure",
            "no samples after start_s",
            "largest reversal",
            "settling time into",
            "rise time =",
        ] {
            assert!(
                outcomes.iter().any(|o| o.message.contains(needle)),
                "no outcome says `{needle}`"
            );
        }
        let metrics = judgement.metrics.unwrap();
        assert_eq!(
            metrics.settling_time_s.keys().collect::<Vec<_>>(),
            ["roll", "z"]
        );
        assert!(metrics.overshoot_percent["z"].unwrap() > 0.0);
        assert_eq!(judgement.simulated_s, 0.399);
    }

    #[test]
    fn a_diverged_run_is_judged_as_its_truncated_trace_was() {
        let rows = synthetic_rows(400, Timing::Lockstep);
        // The judge knew the reference at the planned end; the run stopped at 0.15 s.
        let judgement = assert_same_verdicts(
            &rows[..151],
            final_reference_of(rows.last().unwrap()),
            &context(Some("current not finite at t = 0.15 s")),
            Pacing::Lockstep,
            false,
        );
        assert!(judgement.bounds.iter().all(|o| !o.pass));
        let metrics = judgement.metrics.unwrap();
        assert_eq!(metrics.settling_time_s.get("z"), Some(&None));
        assert!(!metrics.settling_time_s.contains_key("roll"));
    }

    #[test]
    fn real_time_misses_are_summarised_as_from_the_trace() {
        let rows = synthetic_rows(400, Timing::RealTimeWithMisses);
        let judgement = assert_same_verdicts(
            &rows,
            final_reference_of(rows.last().unwrap()),
            &context(None),
            Pacing::RealTime,
            true,
        );
        let timing = judgement.timing.unwrap();
        assert_eq!((timing.misses, timing.retransmissions), (10, 3));
        assert!(timing.achieved_rate_hz.is_some() && timing.latency_s.is_some());
    }

    #[test]
    fn a_run_without_samples_has_only_failed_bounds() {
        let rows = synthetic_rows(1, Timing::Lockstep);
        let judgement = assert_same_verdicts(
            &[],
            final_reference_of(&rows[0]),
            &context(None),
            Pacing::Lockstep,
            false,
        );
        assert_eq!((judgement.metrics, judgement.timing), (None, None));
    }

    #[test]
    fn a_nan_reference_is_judged_as_from_the_trace() {
        let mut rows = synthetic_rows(300, Timing::Lockstep);
        // y's reference is NaN from the start, yaw's from 0.25 s on (so at the end).
        for row in &mut rows {
            row[signal(SignalGroup::Reference, 1).column()] = f64::NAN;
            if row[0] >= 0.25 {
                row[signal(SignalGroup::Reference, 5).column()] = f64::NAN;
            }
        }
        let judgement = assert_same_verdicts(
            &rows,
            final_reference_of(rows.last().unwrap()),
            &context(None),
            Pacing::Lockstep,
            false,
        );
        let metrics = judgement.metrics.unwrap();
        assert!(metrics.settling_time_s.contains_key("y"));
        assert!(metrics.settling_time_s.contains_key("yaw"));
    }

    #[test]
    #[should_panic(expected = "without the final reference it was judged against")]
    fn a_completed_run_ending_elsewhere_is_a_loud_bug() {
        let rows = synthetic_rows(300, Timing::Lockstep);
        let mut judge = Judge::new(&[], final_reference_of(&rows[100]));
        rows.iter().for_each(|row| judge.push(row));
        let _ = judge.finish(
            rows.last().unwrap(),
            &context(None),
            Pacing::Lockstep,
            115_200,
            false,
        );
    }
}
