//! The step response of one signal: `overshoot`, `rise_time`, `settling_time`. A step runs from
//! the signal's value at `start_s` to `target`; without `target`, to the final value of the
//! matching reference (`reference.z` for `pose.z`, `reference_leg.3` for `leg_length.3` or
//! `measured_leg.3`), or to the signal's own final value for other signals — then a rise or
//! settling time keeps the response until the end gives the target.

use super::{outcome, BoundContext, BoundOutcome, Family, FinalReference, SpecAt};
use crate::error::InputError;
use crate::format::{sig4, with_unit};
use crate::signals::{SampleRow, SignalGroup, SignalId};
use serde::Deserialize;

/// The kinds as written. `signal` accepts a name (`pose.z`) or a group pattern (`voltage.*`,
/// every component must satisfy the bound).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum BoundSpec {
    /// Peak overshoot past the target, in percent of the step size `|target − start|`.
    Overshoot {
        signal: String,
        max_percent: f64,
        /// Default: the final value of the matching reference (`reference.z` for `pose.z`,
        /// `reference_leg.3` for `leg_length.3`), else the signal's final value.
        target: Option<f64>,
        /// When the step starts; default 0. The start value is the signal at this time.
        #[serde(default)]
        start_s: f64,
    },
    /// Time from `start_s` until the signal first covers `high_percent` of the step (after
    /// first covering `low_percent`), `≤ max_s`.
    RiseTime {
        signal: String,
        max_s: f64,
        target: Option<f64>,
        #[serde(default)]
        start_s: f64,
        #[serde(default = "default_low_percent")]
        low_percent: f64,
        #[serde(default = "default_high_percent")]
        high_percent: f64,
    },
    /// Time from `start_s` until the signal enters `target ± band` (absolute, or
    /// `band_percent` of the step) and stays there for at least `hold_s` (default: to the end).
    SettlingTime {
        signal: String,
        max_s: f64,
        target: Option<f64>,
        band: Option<f64>,
        band_percent: Option<f64>,
        hold_s: Option<f64>,
        #[serde(default)]
        start_s: f64,
    },
}

fn default_low_percent() -> f64 {
    10.0
}
fn default_high_percent() -> f64 {
    90.0
}

/// A resolved bound of this family on one signal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bound {
    Overshoot {
        signal: SignalId,
        max_percent: f64,
        target: Option<f64>,
        start_s: f64,
    },
    RiseTime {
        signal: SignalId,
        max_s: f64,
        target: Option<f64>,
        start_s: f64,
        low_percent: f64,
        high_percent: f64,
    },
    SettlingTime {
        signal: SignalId,
        max_s: f64,
        target: Option<f64>,
        band: SettlingBand,
        hold_s: Option<f64>,
        start_s: f64,
    },
}

/// Width of a settling band.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SettlingBand {
    Absolute(f64),
    PercentOfStep(f64),
}

/// What a bound of this family keeps of the samples (`column` is the signal's column).
#[derive(Debug, Clone)]
pub enum Check {
    /// `overshoot`: the highest and lowest value of the response (NaN while there is none).
    /// The overshoot is monotone in the value, so these give it for any target, and a target
    /// known only at the end needs no samples kept.
    Overshoot {
        column: usize,
        start: StepStart,
        target: Option<f64>,
        highest: f64,
        lowest: f64,
    },
    /// `rise_time`, `settling_time`: measured as the response comes when the target is known
    /// (`Some`), else on the response `deferred` until the end gives the target.
    Step {
        column: usize,
        start: StepStart,
        target: Option<f64>,
        measure: StepMeasure,
        deferred: Vec<(f64, f64)>,
    },
}

impl Family for Bound {
    type Spec = BoundSpec;
    type Check = Check;

    fn resolve(spec: &BoundSpec, at: &SpecAt) -> Result<Vec<Bound>, InputError> {
        match *spec {
            BoundSpec::Overshoot {
                ref signal,
                max_percent,
                target,
                start_s,
            } => {
                at.finite(&[
                    ("max_percent", Some(max_percent)),
                    ("target", target),
                    ("start_s", Some(start_s)),
                ])?;
                at.non_negative("max_percent", max_percent)?;
                at.each(signal, |signal| Bound::Overshoot {
                    signal,
                    max_percent,
                    target,
                    start_s,
                })
            }
            BoundSpec::RiseTime {
                ref signal,
                max_s,
                target,
                start_s,
                low_percent,
                high_percent,
            } => {
                at.finite(&[
                    ("max_s", Some(max_s)),
                    ("target", target),
                    ("start_s", Some(start_s)),
                    ("low_percent", Some(low_percent)),
                    ("high_percent", Some(high_percent)),
                ])?;
                at.non_negative("max_s", max_s)?;
                if !(0.0..100.0).contains(&low_percent)
                    || high_percent <= low_percent
                    || high_percent > 100.0
                {
                    return Err(at.error(format!("rise_time needs 0 ≤ low_percent < high_percent ≤ 100, got {low_percent} and {high_percent}")).help("the usual choice is 10 and 90"));
                }
                at.each(signal, |signal| Bound::RiseTime {
                    signal,
                    max_s,
                    target,
                    start_s,
                    low_percent,
                    high_percent,
                })
            }
            BoundSpec::SettlingTime {
                ref signal,
                max_s,
                target,
                band,
                band_percent,
                hold_s,
                start_s,
            } => {
                at.finite(&[
                    ("max_s", Some(max_s)),
                    ("target", target),
                    ("band", band),
                    ("band_percent", band_percent),
                    ("hold_s", hold_s),
                    ("start_s", Some(start_s)),
                ])?;
                at.non_negative("max_s", max_s)?;
                let band = match (band, band_percent) {
                    (Some(_), Some(_)) => {
                        return Err(at
                            .error("settling_time has both `band` and `band_percent`")
                            .help("keep one of them"))
                    }
                    (Some(b), None) => {
                        at.non_negative("band", b)?;
                        SettlingBand::Absolute(b)
                    }
                    (None, Some(p)) => {
                        at.non_negative("band_percent", p)?;
                        SettlingBand::PercentOfStep(p)
                    }
                    (None, None) => SettlingBand::PercentOfStep(2.0),
                };
                if let Some(h) = hold_s {
                    at.non_negative("hold_s", h)?;
                }
                at.each(signal, |signal| Bound::SettlingTime {
                    signal,
                    max_s,
                    target,
                    band,
                    hold_s,
                    start_s,
                })
            }
        }
    }

    fn name(&self) -> String {
        match self {
            Bound::Overshoot { signal, .. } => format!("overshoot {signal}"),
            Bound::RiseTime { signal, .. } => format!("rise_time {signal}"),
            Bound::SettlingTime { signal, .. } => format!("settling_time {signal}"),
        }
    }

    fn check(&self, final_reference: &FinalReference) -> Check {
        // Without a `target`, a step aims at its reference's final value (or, for a signal
        // without a reference, at its own final value: known only at the end).
        let step_target = |signal: SignalId, target: Option<f64>| {
            target.or_else(|| final_reference.value(reference_of(signal).unwrap_or(signal)))
        };
        match *self {
            Bound::Overshoot {
                signal,
                target,
                start_s,
                ..
            } => Check::Overshoot {
                column: signal.column(),
                start: StepStart::at(start_s),
                target: step_target(signal, target),
                highest: f64::NAN,
                lowest: f64::NAN,
            },
            Bound::RiseTime {
                signal,
                target,
                start_s,
                low_percent,
                high_percent,
                ..
            } => Check::Step {
                column: signal.column(),
                start: StepStart::at(start_s),
                target: step_target(signal, target),
                measure: StepMeasure::Rise {
                    low_percent,
                    high_percent,
                    low_s: None,
                    high_s: None,
                },
                deferred: Vec::new(),
            },
            Bound::SettlingTime {
                signal,
                target,
                band,
                hold_s,
                start_s,
                ..
            } => Check::Step {
                column: signal.column(),
                start: StepStart::at(start_s),
                target: step_target(signal, target),
                measure: StepMeasure::Settling {
                    band,
                    hold_s,
                    streak_start_s: None,
                    settled_s: None,
                },
                deferred: Vec::new(),
            },
        }
    }

    fn push(check: &mut Check, row: &SampleRow) {
        let t_s = row[0];
        match check {
            Check::Overshoot {
                column,
                start,
                highest,
                lowest,
                ..
            } => {
                let value = row[*column];
                if start.sample(t_s, value).is_some() {
                    *highest = highest.max(value);
                    *lowest = lowest.min(value);
                }
            }
            Check::Step {
                column,
                start,
                target,
                measure,
                deferred,
            } => {
                let value = row[*column];
                if let Some(start_value) = start.sample(t_s, value) {
                    match *target {
                        Some(target) => {
                            measure.push(t_s, value, &start.response(start_value, target))
                        }
                        None => deferred.push((t_s, value)),
                    }
                }
            }
        }
    }

    fn finish(&self, check: Check, last_row: &SampleRow, _: &BoundContext) -> BoundOutcome {
        let name = self.name();
        let final_value = |signal: SignalId| last_row[signal.column()];
        match (*self, check) {
            (
                Bound::Overshoot {
                    signal,
                    max_percent,
                    ..
                },
                Check::Overshoot {
                    start,
                    target,
                    highest,
                    lowest,
                    ..
                },
            ) => {
                let step = start.step_to(target.unwrap_or(final_value(signal)));
                overshoot(
                    name,
                    signal,
                    max_percent,
                    step.map(|step| {
                        let percent = step.overshoot_percent(highest, lowest);
                        (step, percent)
                    }),
                )
            }
            (
                Bound::RiseTime {
                    signal,
                    max_s,
                    low_percent,
                    high_percent,
                    ..
                },
                Check::Step {
                    start,
                    target,
                    measure,
                    deferred,
                    ..
                },
            ) => {
                let step = start.step_to(target.unwrap_or(final_value(signal)));
                rise_time(
                    name,
                    signal,
                    max_s,
                    low_percent,
                    high_percent,
                    step.map(|step| {
                        let rise_s = measure.replaying(&deferred, &step).time_s(&step);
                        (step, rise_s)
                    }),
                )
            }
            (
                Bound::SettlingTime {
                    signal,
                    max_s,
                    band,
                    hold_s,
                    ..
                },
                Check::Step {
                    start,
                    target,
                    measure,
                    deferred,
                    ..
                },
            ) => {
                let step = start.step_to(target.unwrap_or(final_value(signal)));
                settling_time(
                    name,
                    signal,
                    max_s,
                    band,
                    hold_s,
                    step.map(|step| {
                        let settle_s = measure.replaying(&deferred, &step).time_s(&step);
                        (step, settle_s)
                    }),
                )
            }
            (bound, check) => unreachable!("{bound:?} is never judged with {check:?}"),
        }
    }

    #[cfg(any(test, feature = "trace-oracle"))]
    fn on_trace(&self, trace: &crate::signals::Trace, _: &BoundContext) -> BoundOutcome {
        let name = self.name();
        match *self {
            Bound::Overshoot {
                signal,
                max_percent,
                target,
                start_s,
            } => {
                let step = oracle::step_response(trace, signal, target, start_s);
                overshoot(
                    name,
                    signal,
                    max_percent,
                    step.map(|step| {
                        let percent = oracle::overshoot_percent(&step, trace, signal);
                        (step, percent)
                    }),
                )
            }
            Bound::RiseTime {
                signal,
                max_s,
                target,
                start_s,
                low_percent,
                high_percent,
            } => {
                let step = oracle::step_response(trace, signal, target, start_s);
                rise_time(
                    name,
                    signal,
                    max_s,
                    low_percent,
                    high_percent,
                    step.map(|step| {
                        let low = oracle::first_time_reaching(&step, trace, signal, low_percent);
                        let high = oracle::first_time_reaching(&step, trace, signal, high_percent);
                        let rise_s = match (low, high) {
                            (Some(t_low), Some(t_high)) => Some(t_high - t_low),
                            _ => None,
                        };
                        (step, rise_s)
                    }),
                )
            }
            Bound::SettlingTime {
                signal,
                max_s,
                target,
                band,
                hold_s,
                start_s,
            } => {
                let step = oracle::step_response(trace, signal, target, start_s);
                settling_time(
                    name,
                    signal,
                    max_s,
                    band,
                    hold_s,
                    step.map(|step| {
                        let band_abs = match band {
                            SettlingBand::Absolute(b) => b,
                            SettlingBand::PercentOfStep(p) => p / 100.0 * step.size().abs(),
                        };
                        let settle_s = oracle::settling_time(
                            trace,
                            signal,
                            step.target,
                            band_abs,
                            hold_s,
                            start_s,
                        );
                        (step, settle_s)
                    }),
                )
            }
        }
    }

    #[cfg(any(test, feature = "trace-oracle"))]
    fn examples() -> Vec<Bound> {
        use super::oracle::examples::{ERROR_Z, LEG3, MEASURED4, PITCH, ROLL, X, Z};
        let mut bounds = vec![];
        for (signal, start_s) in [
            (Z, 0.1),
            (Z, 0.0),
            (ROLL, 0.2),
            (LEG3, 0.1),
            (MEASURED4, 0.1),
            (ERROR_Z, 0.1),
            (X, 0.0),
            (PITCH, 0.0),
            (Z, 10.0),
        ] {
            for target in [None, Some(0.9), Some(-0.2)] {
                bounds.push(Bound::Overshoot {
                    signal,
                    max_percent: 10.0,
                    target,
                    start_s,
                });
                for (low_percent, high_percent) in [(10.0, 90.0), (5.0, 150.0)] {
                    bounds.push(Bound::RiseTime {
                        signal,
                        max_s: 0.05,
                        target,
                        start_s,
                        low_percent,
                        high_percent,
                    });
                }
                for band in [
                    SettlingBand::PercentOfStep(2.0),
                    SettlingBand::PercentOfStep(20.0),
                    SettlingBand::Absolute(1e-3),
                    SettlingBand::Absolute(1e-12),
                ] {
                    for hold_s in [None, Some(0.05), Some(10.0)] {
                        bounds.push(Bound::SettlingTime {
                            signal,
                            max_s: 0.2,
                            target,
                            band,
                            hold_s,
                            start_s,
                        });
                    }
                }
            }
        }
        bounds
    }
}

/// `overshoot`, given the step and the overshoot measured on it (or why there is no step).
fn overshoot(
    name: String,
    signal: SignalId,
    max_percent: f64,
    measured: Result<(StepResponse, f64), Unmeasurable>,
) -> BoundOutcome {
    let expected = format!("≤ {}%", sig4(max_percent));
    match measured {
        Err(why) => outcome(name, None, &expected, false, format!("{signal}: {why}")),
        Ok((step, percent)) => {
            let message = format!(
                "{signal} overshoot = {}% of a {} step to {}, expected {expected}",
                sig4(percent),
                with_unit(step.size(), signal.unit()),
                sig4(step.target)
            );
            outcome(
                name,
                Some(percent),
                &expected,
                percent <= max_percent,
                message,
            )
        }
    }
}

/// `rise_time`, given the step and the rise time measured on it (`None`: never reached).
fn rise_time(
    name: String,
    signal: SignalId,
    max_s: f64,
    low_percent: f64,
    high_percent: f64,
    measured: Result<(StepResponse, Option<f64>), Unmeasurable>,
) -> BoundOutcome {
    let expected = format!("≤ {} s", sig4(max_s));
    let label = format!("{low_percent}–{high_percent}% rise time");
    match measured {
        Err(why) => outcome(name, None, &expected, false, format!("{signal}: {why}")),
        Ok((_, Some(rise_s))) => {
            let message = format!(
                "{signal} {label} = {} s, expected {expected}",
                sig4(rise_s)
            );
            outcome(name, Some(rise_s), &expected, rise_s <= max_s, message)
        }
        Ok((step, None)) => outcome(
            name,
            None,
            &expected,
            false,
            format!(
                "{signal} never reached {high_percent}% of the step to {}, expected {label} {expected}",
                sig4(step.target)
            ),
        ),
    }
}

/// `settling_time`, given the step and the settling time measured on it (`None`: never).
fn settling_time(
    name: String,
    signal: SignalId,
    max_s: f64,
    band: SettlingBand,
    hold_s: Option<f64>,
    measured: Result<(StepResponse, Option<f64>), Unmeasurable>,
) -> BoundOutcome {
    let expected = format!("≤ {} s", sig4(max_s));
    match measured {
        Err(why) => outcome(name, None, &expected, false, format!("{signal}: {why}")),
        Ok((step, settle_s)) => {
            let band_text = format!(
                "{} ± {}",
                sig4(step.target),
                with_unit(step.band_width(band), signal.unit())
            );
            match settle_s {
                Some(settle_s) => {
                    let message = format!(
                        "{signal} settling time into {band_text} = {} s, expected {expected}",
                        sig4(settle_s)
                    );
                    outcome(name, Some(settle_s), &expected, settle_s <= max_s, message)
                }
                None => outcome(
                    name,
                    None,
                    &expected,
                    false,
                    format!(
                        "{signal} never settled into {band_text}{}, expected settling time {expected}",
                        hold_s.map_or(String::new(), |h| format!(" for {} s", sig4(h)))
                    ),
                ),
            }
        }
    }
}

/// Where a step response starts: the first sample at or after `start_s` (within 1e-12 s).
#[derive(Debug, Clone, Copy)]
pub struct StepStart {
    start_s: f64,
    value: Option<f64>,
}

impl StepStart {
    fn at(start_s: f64) -> StepStart {
        StepStart {
            start_s,
            value: None,
        }
    }

    /// Takes a sample; the step's start value when the sample belongs to the response
    /// (t ≥ `start_s`).
    fn sample(&mut self, t_s: f64, value: f64) -> Option<f64> {
        if self.value.is_none() && t_s >= self.start_s - 1e-12 {
            self.value = Some(value);
        }
        self.value.filter(|_| t_s >= self.start_s)
    }

    fn response(&self, start: f64, target: f64) -> StepResponse {
        StepResponse {
            start,
            target,
            start_s: self.start_s,
        }
    }

    /// The step to `target`, or why there is none to measure.
    fn step_to(&self, target: f64) -> Result<StepResponse, Unmeasurable> {
        let start = self.value.ok_or(Unmeasurable::NoSamples {
            start_s: self.start_s,
        })?;
        self.response(start, target).measurable()
    }
}

/// Why a step response cannot be measured: the bound fails with this reason.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
enum Unmeasurable {
    /// The run has no sample at or after the step's `start_s`.
    #[error("no samples after start_s = {} s", sig4(*start_s))]
    NoSamples { start_s: f64 },
    /// The signal starts at its target: the step has no size.
    #[error("no step to measure: start {} equals target {} (set `target` or `start_s`)", sig4(*start), sig4(*target))]
    NoStep { start: f64, target: f64 },
}

/// A step from `start` (the signal at `start_s`) to `target`.
struct StepResponse {
    start: f64,
    target: f64,
    start_s: f64,
}

impl StepResponse {
    fn size(&self) -> f64 {
        self.target - self.start
    }

    /// The step, unless it has no size to measure against.
    fn measurable(self) -> Result<StepResponse, Unmeasurable> {
        if self.size().abs() < 1e-12 {
            return Err(Unmeasurable::NoStep {
                start: self.start,
                target: self.target,
            });
        }
        Ok(self)
    }

    /// Fraction of the step covered by `value`, in percent.
    fn progress_percent(&self, value: f64) -> f64 {
        (value - self.start) / self.size() * 100.0
    }

    /// The largest progress beyond 100 % (at least 0) of a response whose highest and lowest
    /// values are given: the progress is monotone in the value (rising for an upward step), so
    /// it peaks at the extreme in the step's direction (NaN values count as none).
    fn overshoot_percent(&self, highest: f64, lowest: f64) -> f64 {
        let extreme = if self.size() < 0.0 { lowest } else { highest };
        0.0_f64.max(self.progress_percent(extreme) - 100.0)
    }

    /// Half-width of a settling band around the target.
    fn band_width(&self, band: SettlingBand) -> f64 {
        match band {
            SettlingBand::Absolute(b) => b,
            SettlingBand::PercentOfStep(p) => p / 100.0 * self.size().abs(),
        }
    }
}

/// A rise or settling time, measured on the response sample by sample.
#[derive(Debug, Clone)]
pub enum StepMeasure {
    /// The first times the response reaches `low_percent` and `high_percent` of the step.
    Rise {
        low_percent: f64,
        high_percent: f64,
        low_s: Option<f64>,
        high_s: Option<f64>,
    },
    /// The time the response entered the band and has stayed since (`streak_start_s`), and,
    /// with `hold_s`, the settling time once it stayed that long.
    Settling {
        band: SettlingBand,
        hold_s: Option<f64>,
        streak_start_s: Option<f64>,
        settled_s: Option<f64>,
    },
}

impl StepMeasure {
    /// Takes a sample of the response (t ≥ `start_s`).
    fn push(&mut self, t_s: f64, value: f64, step: &StepResponse) {
        match self {
            StepMeasure::Rise {
                low_percent,
                high_percent,
                low_s,
                high_s,
            } => {
                let progress = step.progress_percent(value);
                if low_s.is_none() && progress >= *low_percent {
                    *low_s = Some(t_s);
                }
                if high_s.is_none() && progress >= *high_percent {
                    *high_s = Some(t_s);
                }
            }
            StepMeasure::Settling {
                band,
                hold_s,
                streak_start_s,
                settled_s,
            } => {
                if settled_s.is_some() {
                    return;
                }
                if (value - step.target).abs() <= step.band_width(*band) {
                    let entered_s = *streak_start_s.get_or_insert(t_s);
                    if let Some(hold) = *hold_s {
                        if t_s - entered_s >= hold - 1e-12 {
                            *settled_s = Some(entered_s - step.start_s);
                        }
                    }
                } else {
                    *streak_start_s = None;
                }
            }
        }
    }

    /// The measure after the `deferred` response samples too.
    fn replaying(mut self, deferred: &[(f64, f64)], step: &StepResponse) -> StepMeasure {
        for &(t_s, value) in deferred {
            self.push(t_s, value, step);
        }
        self
    }

    /// The measured time: the rise time (from reaching `low_percent` to reaching
    /// `high_percent`), or the settling time after `start_s` (entered the band and stayed in it
    /// for `hold_s`, or without `hold_s` until the end of the run); `None` if never reached.
    fn time_s(&self, step: &StepResponse) -> Option<f64> {
        match *self {
            StepMeasure::Rise {
                low_s: Some(low_s),
                high_s: Some(high_s),
                ..
            } => Some(high_s - low_s),
            StepMeasure::Rise { .. } => None,
            StepMeasure::Settling {
                hold_s: Some(_),
                settled_s,
                ..
            } => settled_s,
            StepMeasure::Settling {
                hold_s: None,
                streak_start_s,
                ..
            } => streak_start_s.map(|entered_s| entered_s - step.start_s),
        }
    }
}

/// The matching reference signal of a tracked signal (`pose.z` → `reference.z`,
/// `leg_length.3`/`measured_leg.3` → `reference_leg.3`).
fn reference_of(signal: SignalId) -> Option<SignalId> {
    let group = match signal.group {
        SignalGroup::Pose => SignalGroup::Reference,
        SignalGroup::LegLength | SignalGroup::MeasuredLeg => SignalGroup::ReferenceLeg,
        _ => return None,
    };
    Some(SignalId::new(group, signal.component))
}

/// The step response measured on the whole trace, as the runner did before judging online.
#[cfg(any(test, feature = "trace-oracle"))]
mod oracle {
    use super::{reference_of, StepResponse, Unmeasurable};
    use crate::bounds::oracle::final_value;
    use crate::signals::{SignalId, Trace};

    pub fn step_response(
        trace: &Trace,
        signal: SignalId,
        target: Option<f64>,
        start_s: f64,
    ) -> Result<StepResponse, Unmeasurable> {
        let start = trace
            .series(signal)
            .find(|(t, _)| *t >= start_s - 1e-12)
            .map(|(_, v)| v)
            .ok_or(Unmeasurable::NoSamples { start_s })?;
        let target = target
            .or_else(|| reference_of(signal).map(|r| final_value(trace, r)))
            .unwrap_or_else(|| final_value(trace, signal));
        StepResponse {
            start,
            target,
            start_s,
        }
        .measurable()
    }

    pub fn overshoot_percent(step: &StepResponse, trace: &Trace, signal: SignalId) -> f64 {
        trace
            .series(signal)
            .filter(|(t, _)| *t >= step.start_s)
            .map(|(_, v)| step.progress_percent(v) - 100.0)
            .fold(0.0, f64::max)
    }

    pub fn first_time_reaching(
        step: &StepResponse,
        trace: &Trace,
        signal: SignalId,
        percent: f64,
    ) -> Option<f64> {
        trace
            .series(signal)
            .find(|(t, v)| *t >= step.start_s && step.progress_percent(*v) >= percent)
            .map(|(t, _)| t)
    }

    /// Time after `start_s` at which the signal enters `target ± band` and then stays in it
    /// for `hold_s` (or, without `hold_s`, until the end of the run).
    pub fn settling_time(
        trace: &Trace,
        signal: SignalId,
        target: f64,
        band: f64,
        hold_s: Option<f64>,
        start_s: f64,
    ) -> Option<f64> {
        let mut streak_start: Option<f64> = None;
        let mut last_t = start_s;
        for (t, v) in trace.series(signal).filter(|(t, _)| *t >= start_s) {
            last_t = t;
            if (v - target).abs() <= band {
                let entered = *streak_start.get_or_insert(t);
                if let Some(hold) = hold_s {
                    if t - entered >= hold - 1e-12 {
                        return Some(entered - start_s);
                    }
                }
            } else {
                streak_start = None;
            }
        }
        match (hold_s, streak_start) {
            (None, Some(entered)) if entered <= last_t => Some(entered - start_s),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_unmeasurable_step_says_why() {
        let no_samples = StepStart::at(1.5).step_to(0.3).err();
        assert_eq!(no_samples, Some(Unmeasurable::NoSamples { start_s: 1.5 }));
        assert_eq!(
            no_samples.unwrap().to_string(),
            "no samples after start_s = 1.500 s"
        );
        let mut start = StepStart::at(0.0);
        assert_eq!(start.sample(0.0, 0.25), Some(0.25));
        let no_step = start.step_to(0.25).err();
        assert_eq!(
            no_step,
            Some(Unmeasurable::NoStep {
                start: 0.25,
                target: 0.25
            })
        );
        assert_eq!(
            no_step.unwrap().to_string(),
            "no step to measure: start 0.2500 equals target 0.2500 (set `target` or `start_s`)"
        );
        assert!(start.step_to(0.3).is_ok());
    }
}
