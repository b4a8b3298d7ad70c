//! Pass/fail criteria of a run (simulation time only), judged sample by sample as the run goes:
//! [`Bound::check`] starts a [`BoundCheck`], which keeps running figures (extremes, sums, the
//! step's start, a settling streak), never the run's samples — except a rise or settling time
//! whose target is the signal's own final value (no reference, no `target`), which keeps that
//! signal from `start_s` until the end. Every outcome carries the actual value, the
//! expectation and a one-line message that states both.

use crate::format::{sig4, with_unit};
use crate::scenario::schema::Direction;
use crate::signals::{SampleRow, SignalGroup, SignalId};
use serde::{Deserialize, Serialize};
use std::cmp::Ordering;

/// Time window `[from_s, to_s]`, inclusive; `None` ends are open.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Window {
    pub from_s: Option<f64>,
    pub to_s: Option<f64>,
}

impl Window {
    fn contains(&self, t_s: f64) -> bool {
        self.from_s.is_none_or(|from| t_s >= from - 1e-12)
            && self.to_s.is_none_or(|to| t_s <= to + 1e-12)
    }

    fn describe(&self) -> String {
        match (self.from_s, self.to_s) {
            (None, None) => String::new(),
            (from, to) => format!(
                " in [{}, {}] s",
                sig4(from.unwrap_or(0.0)),
                to.map_or("end".to_string(), sig4)
            ),
        }
    }
}

/// A resolved bound on one signal (patterns are expanded by the scenario resolver).
#[derive(Debug, Clone, PartialEq)]
pub enum Bound {
    Max {
        signal: SignalId,
        value: f64,
        window: Window,
        at_end: bool,
    },
    Min {
        signal: SignalId,
        value: f64,
        window: Window,
        at_end: bool,
    },
    MaxAbs {
        signal: SignalId,
        value: f64,
        window: Window,
    },
    Final {
        signal: SignalId,
        value: f64,
        tolerance: f64,
    },
    Rms {
        signal: SignalId,
        max: f64,
        window: Window,
    },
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
    Monotonic {
        signal: SignalId,
        direction: Direction,
        tolerance: f64,
        window: Window,
    },
    LegStroke,
    VoltageSaturation {
        max_fraction: f64,
    },
    NoDivergence,
}

/// Width of a settling band.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SettlingBand {
    Absolute(f64),
    PercentOfStep(f64),
}

/// Facts about the plant that some bounds compare against.
#[derive(Debug, Clone)]
pub struct BoundContext {
    pub stroke_min_m: f64,
    pub stroke_max_m: f64,
    pub supply_v: f64,
    /// `Some(description)` when the run stopped because the integrator diverged.
    pub divergence: Option<String>,
}

/// The verdict of one bound, as written to `summary.json` and `junit.xml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoundOutcome {
    pub name: String,
    /// The measured value (`null` when it could not be measured, e.g. never settled).
    pub actual: Option<f64>,
    pub expected: String,
    pub pass: bool,
    pub message: String,
}

/// The reference at a completed run's last sample, known before the run starts: that sample is
/// at t = periods × period, so its reference pose and leg lengths (eq. 7) are the same
/// `pose_at` and `inverse_kinematics` calls made in advance. A step without a `target` aims
/// at it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FinalReference {
    pub pose: [f64; 6],
    pub leg_m: [f64; 6],
}

impl FinalReference {
    /// The final value of a reference signal (`reference.*`, `reference_leg.*`).
    fn value(&self, signal: SignalId) -> Option<f64> {
        match signal.group {
            SignalGroup::Reference => Some(self.pose[signal.component]),
            SignalGroup::ReferenceLeg => Some(self.leg_m[signal.component]),
            _ => None,
        }
    }

    /// Whether `row` carries exactly (bit for bit) this reference.
    pub fn is_in(&self, row: &SampleRow) -> bool {
        SignalId::of_group(SignalGroup::Reference)
            .chain(SignalId::of_group(SignalGroup::ReferenceLeg))
            .all(|id| self.value(id).map(f64::to_bits) == Some(row[id.column()].to_bits()))
    }
}

impl Bound {
    /// A short, stable name such as `final pose.z` or `settling_time error.z`.
    pub fn name(&self) -> String {
        match self {
            Bound::Max { signal, .. } => format!("max {signal}"),
            Bound::Min { signal, .. } => format!("min {signal}"),
            Bound::MaxAbs { signal, .. } => format!("max_abs {signal}"),
            Bound::Final { signal, .. } => format!("final {signal}"),
            Bound::Rms { signal, .. } => format!("rms {signal}"),
            Bound::Overshoot { signal, .. } => format!("overshoot {signal}"),
            Bound::RiseTime { signal, .. } => format!("rise_time {signal}"),
            Bound::SettlingTime { signal, .. } => format!("settling_time {signal}"),
            Bound::Monotonic { signal, .. } => format!("monotonic {signal}"),
            Bound::LegStroke => "leg_stroke".to_string(),
            Bound::VoltageSaturation { .. } => "voltage_saturation".to_string(),
            Bound::NoDivergence => "no_divergence".to_string(),
        }
    }

    /// Starts judging the bound on a run whose reference ends at `final_reference`.
    pub fn check(&self, final_reference: &FinalReference) -> BoundCheck {
        // Without a `target`, a step aims at its reference's final value (or, for a signal
        // without a reference, at its own final value: known only at the end).
        let step_target = |signal: SignalId, target: Option<f64>| {
            target.or_else(|| final_reference.value(reference_of(signal).unwrap_or(signal)))
        };
        let figures = match *self {
            Bound::Max {
                signal,
                window,
                at_end: false,
                ..
            } => Figures::Extreme {
                column: signal.column(),
                window,
                kind: Extreme::Max,
                best: None,
            },
            Bound::Min {
                signal,
                window,
                at_end: false,
                ..
            } => Figures::Extreme {
                column: signal.column(),
                window,
                kind: Extreme::Min,
                best: None,
            },
            Bound::Max { .. } | Bound::Min { .. } | Bound::Final { .. } | Bound::NoDivergence => {
                Figures::LastRow
            }
            Bound::MaxAbs { signal, window, .. } => Figures::MaxAbs {
                column: signal.column(),
                window,
                best: None,
            },
            Bound::Rms { signal, window, .. } => Figures::Rms {
                column: signal.column(),
                window,
                sum_of_squares: 0.0,
                samples: 0,
            },
            Bound::Overshoot {
                signal,
                target,
                start_s,
                ..
            } => Figures::Overshoot {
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
            } => Figures::Step {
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
            } => Figures::Step {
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
            Bound::Monotonic {
                signal,
                direction,
                window,
                ..
            } => Figures::Monotonic {
                column: signal.column(),
                window,
                sign: match direction {
                    Direction::Increasing => 1.0,
                    Direction::Decreasing => -1.0,
                },
                samples: 0,
                previous: f64::NAN,
                worst: (f64::NAN, 0.0),
            },
            Bound::LegStroke => Figures::LegStroke {
                lowest_m: [f64::INFINITY; 6],
                highest_m: [f64::NEG_INFINITY; 6],
            },
            Bound::VoltageSaturation { .. } => Figures::VoltageSaturation {
                worst: [(0.0, 0.0); 6],
            },
        };
        BoundCheck {
            bound: self.clone(),
            figures,
        }
    }
}

/// One bound being judged: fed every sample row of the run in time order ([`BoundCheck::push`]),
/// then [`BoundCheck::finish`]ed with the last row.
#[derive(Debug, Clone)]
pub struct BoundCheck {
    bound: Bound,
    figures: Figures,
}

/// What a bound keeps of the samples so far (`column` is the signal's column in the row).
#[derive(Debug, Clone)]
enum Figures {
    /// `final`, `max`/`min` with `at_end` and `no_divergence` need only the last row.
    LastRow,
    /// `max` / `min`: the extreme sample `(t_s, value)` in the window, the first of equals.
    Extreme {
        column: usize,
        window: Window,
        kind: Extreme,
        best: Option<(f64, f64)>,
    },
    /// `max_abs`: the sample `(t_s, value)` with the largest |value| in the window, the last
    /// of equals.
    MaxAbs {
        column: usize,
        window: Window,
        best: Option<(f64, f64)>,
    },
    /// `rms`: Σ value² and the number of samples in the window.
    Rms {
        column: usize,
        window: Window,
        sum_of_squares: f64,
        samples: usize,
    },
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
    /// `monotonic`: the window's samples so far, the previous value and the largest step
    /// against the direction `(t_s, size)`.
    Monotonic {
        column: usize,
        window: Window,
        sign: f64,
        samples: usize,
        previous: f64,
        worst: (f64, f64),
    },
    /// `leg_stroke`: each leg's lowest and highest length.
    LegStroke {
        lowest_m: [f64; 6],
        highest_m: [f64; 6],
    },
    /// `voltage_saturation`: each leg's first largest `(|v|, t_s)`.
    VoltageSaturation { worst: [(f64, f64); 6] },
}

impl BoundCheck {
    /// Takes the run's next sample row.
    pub fn push(&mut self, row: &SampleRow) {
        let t_s = row[0];
        match &mut self.figures {
            Figures::LastRow => {}
            Figures::Extreme {
                column,
                window,
                kind,
                best,
            } => {
                if window.contains(t_s) {
                    let value = row[*column];
                    let better = |b: f64| match kind {
                        Extreme::Max => value > b,
                        Extreme::Min => value < b,
                    };
                    if best.is_none_or(|(_, b)| better(b)) {
                        *best = Some((t_s, value));
                    }
                }
            }
            Figures::MaxAbs {
                column,
                window,
                best,
            } => {
                if window.contains(t_s) {
                    let value = row[*column];
                    if best
                        .is_none_or(|(_, b)| b.abs().total_cmp(&value.abs()) != Ordering::Greater)
                    {
                        *best = Some((t_s, value));
                    }
                }
            }
            Figures::Rms {
                column,
                window,
                sum_of_squares,
                samples,
            } => {
                if window.contains(t_s) {
                    let value = row[*column];
                    *sum_of_squares += value * value;
                    *samples += 1;
                }
            }
            Figures::Overshoot {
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
            Figures::Step {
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
            Figures::Monotonic {
                column,
                window,
                sign,
                samples,
                previous,
                worst,
            } => {
                if window.contains(t_s) {
                    let value = row[*column];
                    if *samples == 0 {
                        *worst = (t_s, 0.0);
                    } else {
                        let reversal = (-(value - *previous) * *sign).max(0.0);
                        if reversal > worst.1 {
                            *worst = (t_s, reversal);
                        }
                    }
                    *previous = value;
                    *samples += 1;
                }
            }
            Figures::LegStroke {
                lowest_m,
                highest_m,
            } => {
                let first = SignalGroup::LegLength.offset();
                for (leg, &length_m) in row[first..first + 6].iter().enumerate() {
                    lowest_m[leg] = lowest_m[leg].min(length_m);
                    highest_m[leg] = highest_m[leg].max(length_m);
                }
            }
            Figures::VoltageSaturation { worst } => {
                let first = SignalGroup::Voltage.offset();
                for (leg, voltage_v) in row[first..first + 6].iter().enumerate() {
                    if voltage_v.abs() > worst[leg].0 {
                        worst[leg] = (voltage_v.abs(), t_s);
                    }
                }
            }
        }
    }

    /// The verdict, given the run's last row (`None`: no samples) and how it ended.
    pub fn finish(self, last_row: Option<&SampleRow>, context: &BoundContext) -> BoundOutcome {
        let name = self.bound.name();
        if let Bound::NoDivergence = self.bound {
            return match &context.divergence {
                None => outcome(
                    name,
                    Some(0.0),
                    "no divergence",
                    true,
                    "no divergence".into(),
                ),
                Some(why) => outcome(
                    name,
                    None,
                    "no divergence",
                    false,
                    format!("the plant diverged: {why}"),
                ),
            };
        }
        if context.divergence.is_some() {
            let stopped_s = last_row.map_or(0.0, |row| row[0]);
            return outcome(
                name.clone(),
                None,
                "a completed run",
                false,
                format!(
                    "{name} not evaluated: the run stopped at t = {} s when the plant diverged (see no_divergence)",
                    sig4(stopped_s)
                ),
            );
        }
        let Some(last_row) = last_row else {
            return outcome(name, None, "samples", false, "no samples recorded".into());
        };
        let final_value = |signal: SignalId| last_row[signal.column()];
        match (self.bound, self.figures) {
            (
                Bound::Max { signal, value, .. } | Bound::Min { signal, value, .. },
                Figures::Extreme {
                    window, kind, best, ..
                },
            ) => extreme(name, signal, value, window, kind, best),
            (Bound::Max { signal, value, .. }, Figures::LastRow) => {
                extreme_at_end(name, signal, value, Extreme::Max, final_value(signal))
            }
            (Bound::Min { signal, value, .. }, Figures::LastRow) => {
                extreme_at_end(name, signal, value, Extreme::Min, final_value(signal))
            }
            (
                Bound::MaxAbs {
                    signal,
                    value,
                    window,
                },
                Figures::MaxAbs { best, .. },
            ) => {
                let unit = signal.unit();
                let expected = format!("≤ {}", with_unit(value, unit));
                match best {
                    None => empty_window(name, expected, window),
                    Some((t, v)) => {
                        let pass = v.abs() <= value;
                        let message = format!(
                            "{signal} max |·| = {} at t = {} s{}, expected {expected}",
                            with_unit(v.abs(), unit),
                            sig4(t),
                            window.describe()
                        );
                        outcome(name, Some(v.abs()), &expected, pass, message)
                    }
                }
            }
            (
                Bound::Final {
                    signal,
                    value,
                    tolerance,
                },
                Figures::LastRow,
            ) => {
                let unit = signal.unit();
                let actual = final_value(signal);
                let expected = format!("{} ± {}", sig4(value), with_unit(tolerance, unit));
                let pass = (actual - value).abs() <= tolerance;
                let message = format!(
                    "{signal} final = {}, expected {expected}",
                    with_unit(actual, unit)
                );
                outcome(name, Some(actual), &expected, pass, message)
            }
            (
                Bound::Rms {
                    signal,
                    max,
                    window,
                },
                Figures::Rms {
                    sum_of_squares,
                    samples,
                    ..
                },
            ) => {
                let unit = signal.unit();
                let expected = format!("≤ {}", with_unit(max, unit));
                if samples == 0 {
                    return empty_window(name, expected, window);
                }
                let rms = (sum_of_squares / samples as f64).sqrt();
                let message = format!(
                    "{signal} rms = {}{}, expected {expected}",
                    with_unit(rms, unit),
                    window.describe()
                );
                outcome(name, Some(rms), &expected, rms <= max, message)
            }
            (
                Bound::Overshoot {
                    signal,
                    max_percent,
                    ..
                },
                Figures::Overshoot {
                    start,
                    target,
                    highest,
                    lowest,
                    ..
                },
            ) => {
                let expected = format!("≤ {}%", sig4(max_percent));
                match start.step_to(target.unwrap_or(final_value(signal))) {
                    Err(why) => outcome(name, None, &expected, false, format!("{signal}: {why}")),
                    Ok(step) => {
                        let percent = step.overshoot_percent(highest, lowest);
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
            (
                Bound::RiseTime {
                    signal,
                    max_s,
                    low_percent,
                    high_percent,
                    ..
                },
                Figures::Step {
                    start,
                    target,
                    measure,
                    deferred,
                    ..
                },
            ) => {
                let expected = format!("≤ {} s", sig4(max_s));
                let label = format!("{low_percent}–{high_percent}% rise time");
                match start.step_to(target.unwrap_or(final_value(signal))) {
                    Err(why) => outcome(name, None, &expected, false, format!("{signal}: {why}")),
                    Ok(step) => match measure.replaying(&deferred, &step).time_s(&step) {
                        Some(rise_s) => {
                            let message = format!(
                                "{signal} {label} = {} s, expected {expected}",
                                sig4(rise_s)
                            );
                            outcome(name, Some(rise_s), &expected, rise_s <= max_s, message)
                        }
                        None => outcome(
                            name,
                            None,
                            &expected,
                            false,
                            format!(
                                "{signal} never reached {high_percent}% of the step to {}, expected {label} {expected}",
                                sig4(step.target)
                            ),
                        ),
                    },
                }
            }
            (
                Bound::SettlingTime {
                    signal,
                    max_s,
                    band,
                    hold_s,
                    ..
                },
                Figures::Step {
                    start,
                    target,
                    measure,
                    deferred,
                    ..
                },
            ) => {
                let expected = format!("≤ {} s", sig4(max_s));
                match start.step_to(target.unwrap_or(final_value(signal))) {
                    Err(why) => outcome(name, None, &expected, false, format!("{signal}: {why}")),
                    Ok(step) => {
                        let band_text = format!(
                            "{} ± {}",
                            sig4(step.target),
                            with_unit(step.band_width(band), signal.unit())
                        );
                        match measure.replaying(&deferred, &step).time_s(&step) {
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
            (
                Bound::Monotonic {
                    signal,
                    direction,
                    tolerance,
                    window,
                },
                Figures::Monotonic {
                    samples,
                    worst: (worst_t, worst_reversal),
                    ..
                },
            ) => {
                let unit = signal.unit();
                let word = match direction {
                    Direction::Increasing => "increasing",
                    Direction::Decreasing => "decreasing",
                };
                let expected = format!("{word} (reversal ≤ {})", with_unit(tolerance, unit));
                if samples < 2 {
                    return empty_window(name, expected, window);
                }
                let pass = worst_reversal <= tolerance;
                let message = if worst_reversal > 0.0 {
                    format!(
                        "{signal} largest reversal = {} at t = {} s{}, expected {expected}",
                        with_unit(worst_reversal, unit),
                        sig4(worst_t),
                        window.describe()
                    )
                } else {
                    format!(
                        "{signal} is {word}{}, expected {expected}",
                        window.describe()
                    )
                };
                outcome(name, Some(worst_reversal), &expected, pass, message)
            }
            (
                Bound::LegStroke,
                Figures::LegStroke {
                    lowest_m,
                    highest_m,
                },
            ) => {
                let lowest = lowest_m.into_iter().fold(f64::INFINITY, f64::min);
                let highest = highest_m.into_iter().fold(f64::NEG_INFINITY, f64::max);
                let margin_m = (lowest - context.stroke_min_m).min(context.stroke_max_m - highest);
                let expected = format!(
                    "within [{}, {}] m",
                    sig4(context.stroke_min_m),
                    sig4(context.stroke_max_m)
                );
                let message = format!(
                    "leg lengths span [{}, {}] m, expected {expected}",
                    sig4(lowest),
                    sig4(highest)
                );
                outcome(name, Some(margin_m), &expected, margin_m >= 0.0, message)
            }
            (Bound::VoltageSaturation { max_fraction }, Figures::VoltageSaturation { worst }) => {
                let limit_v = max_fraction * context.supply_v;
                // The first leg with the largest |v| (legs in order, the first time in each).
                let mut overall = (0.0_f64, 0usize, 0.0_f64);
                for (leg, (voltage_v, t_s)) in worst.into_iter().enumerate() {
                    if voltage_v > overall.0 {
                        overall = (voltage_v, leg, t_s);
                    }
                }
                let expected = format!(
                    "≤ {} V ({} × supply {} V)",
                    sig4(limit_v),
                    sig4(max_fraction),
                    sig4(context.supply_v)
                );
                let message = format!(
                    "voltage max |v| = {} V (leg {} at t = {} s), expected {expected}",
                    sig4(overall.0),
                    overall.1 + 1,
                    sig4(overall.2)
                );
                outcome(
                    name,
                    Some(overall.0),
                    &expected,
                    overall.0 <= limit_v,
                    message,
                )
            }
            (bound, figures) => unreachable!("{bound:?} is never judged with {figures:?}"),
        }
    }
}

fn outcome(
    name: String,
    actual: Option<f64>,
    expected: &str,
    pass: bool,
    message: String,
) -> BoundOutcome {
    BoundOutcome {
        name,
        actual,
        expected: expected.to_string(),
        pass,
        message,
    }
}

fn empty_window(name: String, expected: String, window: Window) -> BoundOutcome {
    let message = format!(
        "{name}: no samples{}, expected {expected}",
        window.describe()
    );
    outcome(name, None, &expected, false, message)
}

#[derive(Debug, Clone, Copy)]
enum Extreme {
    Max,
    Min,
}

impl Extreme {
    /// The word and the relation of a bound of this kind (`max`, `≤`).
    fn words(self) -> (&'static str, &'static str) {
        match self {
            Extreme::Max => ("max", "≤"),
            Extreme::Min => ("min", "≥"),
        }
    }

    fn holds(self, actual: f64, value: f64) -> bool {
        match self {
            Extreme::Max => actual <= value,
            Extreme::Min => actual >= value,
        }
    }
}

/// `max` / `min` of the window: `best` is its extreme sample `(t_s, value)`.
fn extreme(
    name: String,
    signal: SignalId,
    value: f64,
    window: Window,
    kind: Extreme,
    best: Option<(f64, f64)>,
) -> BoundOutcome {
    let unit = signal.unit();
    let (word, relation) = kind.words();
    let expected = format!("{relation} {}", with_unit(value, unit));
    match best {
        None => empty_window(name, expected, window),
        Some((t, actual)) => {
            let message = format!(
                "{signal} {word} = {} at t = {} s{}, expected {expected}",
                with_unit(actual, unit),
                sig4(t),
                window.describe()
            );
            outcome(
                name,
                Some(actual),
                &expected,
                kind.holds(actual, value),
                message,
            )
        }
    }
}

/// `max` / `min` with `at_end`: on the signal's final value.
fn extreme_at_end(
    name: String,
    signal: SignalId,
    value: f64,
    kind: Extreme,
    actual: f64,
) -> BoundOutcome {
    let unit = signal.unit();
    let expected = format!("{} {}", kind.words().1, with_unit(value, unit));
    let message = format!(
        "{signal} final = {}, expected {expected}",
        with_unit(actual, unit)
    );
    outcome(
        name,
        Some(actual),
        &expected,
        kind.holds(actual, value),
        message,
    )
}

/// Where a step response starts: the first sample at or after `start_s` (within 1e-12 s).
#[derive(Debug, Clone, Copy)]
struct StepStart {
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
    fn step_to(&self, target: f64) -> Result<StepResponse, String> {
        let start = self
            .value
            .ok_or_else(|| format!("no samples after start_s = {} s", sig4(self.start_s)))?;
        let step = self.response(start, target);
        if step.size().abs() < 1e-12 {
            return Err(format!(
                "no step to measure: start {} equals target {} (set `target` or `start_s`)",
                sig4(start),
                sig4(target)
            ));
        }
        Ok(step)
    }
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
enum StepMeasure {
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
#[cfg(test)]
mod tests {
    use super::*;
    use crate::signals::SIGNAL_COUNT;

    impl Bound {
        /// The verdict on a completed run of these rows.
        fn judged(&self, rows: &[SampleRow], context: &BoundContext) -> BoundOutcome {
            let last = rows.last();
            let final_reference = FinalReference {
                pose: last.map_or([0.0; 6], |r| {
                    std::array::from_fn(|i| r[SignalGroup::Reference.offset() + i])
                }),
                leg_m: last.map_or([0.0; 6], |r| {
                    std::array::from_fn(|i| r[SignalGroup::ReferenceLeg.offset() + i])
                }),
            };
            let mut check = self.check(&final_reference);
            rows.iter().for_each(|row| check.push(row));
            check.finish(last, context)
        }
    }

    const Z: SignalId = SignalId {
        group: SignalGroup::Pose,
        component: 2,
    };

    /// A first-order step response z(t) = 1 − e^(−t/τ) sampled every 1 ms, reference 1.
    fn first_order(tau_s: f64) -> Vec<SampleRow> {
        let mut trace = Vec::new();
        for k in 0..=5000 {
            let t = k as f64 * 1e-3;
            let mut row = [0.0; SIGNAL_COUNT];
            row[0] = t;
            row[Z.column()] = 1.0 - (-t / tau_s).exp();
            row[SignalId::new(SignalGroup::Reference, 2).column()] = 1.0;
            trace.push(row);
        }
        trace
    }

    fn context() -> BoundContext {
        BoundContext {
            stroke_min_m: 0.0,
            stroke_max_m: 1.0,
            supply_v: 12.0,
            divergence: None,
        }
    }

    #[test]
    fn first_order_step_metrics_match_closed_form() {
        let tau = 0.2;
        let trace = first_order(tau);
        // 10–90 % rise time of a first-order lag: τ ln 9.
        let rise = Bound::RiseTime {
            signal: Z,
            max_s: 1.0,
            target: None,
            start_s: 0.0,
            low_percent: 10.0,
            high_percent: 90.0,
        }
        .judged(&trace, &context());
        assert!(
            (rise.actual.unwrap() - tau * 9f64.ln()).abs() < 2e-3,
            "{rise:?}"
        );
        // 2 % settling time: τ ln 50.
        let settle = Bound::SettlingTime {
            signal: Z,
            max_s: 1.0,
            target: None,
            band: SettlingBand::PercentOfStep(2.0),
            hold_s: None,
            start_s: 0.0,
        }
        .judged(&trace, &context());
        assert!(
            (settle.actual.unwrap() - tau * 50f64.ln()).abs() < 2e-3,
            "{settle:?}"
        );
        assert!(settle.pass);
        let overshoot = Bound::Overshoot {
            signal: Z,
            max_percent: 0.0,
            target: None,
            start_s: 0.0,
        }
        .judged(&trace, &context());
        assert_eq!(overshoot.actual, Some(0.0));
        let mono = Bound::Monotonic {
            signal: Z,
            direction: Direction::Increasing,
            tolerance: 0.0,
            window: Window::default(),
        }
        .judged(&trace, &context());
        assert!(mono.pass, "{mono:?}");
        let mono_down = Bound::Monotonic {
            signal: Z,
            direction: Direction::Decreasing,
            tolerance: 0.0,
            window: Window::default(),
        }
        .judged(&trace, &context());
        assert!(!mono_down.pass);
    }

    #[test]
    fn violated_final_bound_states_actual_and_expected() {
        let trace = first_order(0.2);
        let result = Bound::Final {
            signal: Z,
            value: 0.5,
            tolerance: 0.001,
        }
        .judged(&trace, &context());
        assert!(!result.pass);
        assert_eq!(
            result.message,
            "pose.z final = 1.000 m, expected 0.5000 ± 0.001000 m"
        );
    }

    #[test]
    fn rms_of_a_constant_is_its_magnitude_and_windows_restrict_samples() {
        let trace = first_order(0.2);
        let late = Bound::Rms {
            signal: Z,
            max: 1.0,
            window: Window {
                from_s: Some(4.9),
                to_s: None,
            },
        }
        .judged(&trace, &context());
        assert!((late.actual.unwrap() - 1.0).abs() < 1e-9);
        let max_early = Bound::Max {
            signal: Z,
            value: 0.5,
            window: Window {
                from_s: None,
                to_s: Some(0.1),
            },
            at_end: false,
        }
        .judged(&trace, &context());
        assert!(
            max_early.pass && (max_early.actual.unwrap() - (1.0 - (-0.5f64).exp())).abs() < 1e-12
        );
    }

    #[test]
    fn divergence_fails_every_bound() {
        let trace = first_order(0.2);
        let mut ctx = context();
        ctx.divergence = Some("current not finite at t = 0.1 s".into());
        assert!(!Bound::NoDivergence.judged(&trace, &ctx).pass);
        assert!(!Bound::LegStroke.judged(&trace, &ctx).pass);
    }

    /// z(t) = 1 − e^(−t/τ) as an error signal e = −e^(−t/τ), which has no reference: the step
    /// aims at its own final value, known only at the end.
    #[test]
    fn a_step_without_reference_aims_at_its_final_value() {
        let tau = 0.2;
        let error_z = SignalId::new(SignalGroup::Error, 2);
        let rows: Vec<SampleRow> = first_order(tau)
            .into_iter()
            .map(|mut row| {
                row[error_z.column()] = row[Z.column()] - 1.0;
                row
            })
            .collect();
        let settle = Bound::SettlingTime {
            signal: error_z,
            max_s: 1.0,
            target: None,
            band: SettlingBand::PercentOfStep(2.0),
            hold_s: Some(0.5),
            start_s: 0.0,
        }
        .judged(&rows, &context());
        // The final value is −e^(−25), so the band is 2 % of a step of about 1: τ ln 50.
        assert!(
            (settle.actual.unwrap() - tau * 50f64.ln()).abs() < 2e-3,
            "{settle:?}"
        );
        let never = Bound::SettlingTime {
            signal: error_z,
            max_s: 1.0,
            target: Some(0.5),
            band: SettlingBand::Absolute(0.01),
            hold_s: None,
            start_s: 0.0,
        }
        .judged(&rows, &context());
        assert_eq!(never.actual, None);
        assert!(
            never
                .message
                .contains("never settled into 0.5000 ± 0.01000"),
            "{never:?}"
        );
    }
}
