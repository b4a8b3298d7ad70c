//! Extremes and the final value of one signal: `max`, `min` (in a window, or at the last sample
//! with `at_end`), `max_abs` (|signal| in a window: the max tracking error with `error.*` /
//! `leg_error.*`) and `final` (the last value within `value ± tolerance`).

use super::{
    empty_window, outcome, BoundContext, BoundOutcome, Family, FinalReference, SpecAt, Window,
};
use crate::error::InputError;
use crate::format::{sig4, with_unit};
use crate::signals::{SampleRow, SignalId};
use serde::Deserialize;
use std::cmp::Ordering;

/// The kinds as written. `signal` accepts a name (`pose.z`) or a group pattern (`voltage.*`,
/// every component must satisfy the bound). Windows `from_s`/`to_s` default to the whole run.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum BoundSpec {
    /// `signal ≤ value` at every sample in the window, or at the last sample with `at_end`.
    Max {
        signal: String,
        value: f64,
        from_s: Option<f64>,
        to_s: Option<f64>,
        #[serde(default)]
        at_end: bool,
    },
    /// `signal ≥ value`, like `max`.
    Min {
        signal: String,
        value: f64,
        from_s: Option<f64>,
        to_s: Option<f64>,
        #[serde(default)]
        at_end: bool,
    },
    /// `|signal| ≤ value` in the window (max tracking error with `error.*`/`leg_error.*`).
    MaxAbs {
        signal: String,
        value: f64,
        from_s: Option<f64>,
        to_s: Option<f64>,
    },
    /// Final value within `value ± tolerance`.
    Final {
        signal: String,
        value: f64,
        tolerance: f64,
    },
}

/// A resolved bound of this family on one signal.
#[derive(Debug, Clone, Copy, PartialEq)]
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
}

/// What a bound of this family keeps of the samples.
#[derive(Debug, Clone)]
pub enum Check {
    /// `final` and `max`/`min` with `at_end` need only the last row.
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
}

impl Family for Bound {
    type Spec = BoundSpec;
    type Check = Check;

    fn resolve(spec: &BoundSpec, at: &SpecAt) -> Result<Vec<Bound>, InputError> {
        match *spec {
            BoundSpec::Max {
                ref signal,
                value,
                from_s,
                to_s,
                at_end,
            } => {
                at.finite(&[("value", Some(value))])?;
                let window = at.window(from_s, to_s)?;
                at.each(signal, |signal| Bound::Max {
                    signal,
                    value,
                    window,
                    at_end,
                })
            }
            BoundSpec::Min {
                ref signal,
                value,
                from_s,
                to_s,
                at_end,
            } => {
                at.finite(&[("value", Some(value))])?;
                let window = at.window(from_s, to_s)?;
                at.each(signal, |signal| Bound::Min {
                    signal,
                    value,
                    window,
                    at_end,
                })
            }
            BoundSpec::MaxAbs {
                ref signal,
                value,
                from_s,
                to_s,
            } => {
                at.finite(&[("value", Some(value))])?;
                at.non_negative("value", value)?;
                let window = at.window(from_s, to_s)?;
                at.each(signal, |signal| Bound::MaxAbs {
                    signal,
                    value,
                    window,
                })
            }
            BoundSpec::Final {
                ref signal,
                value,
                tolerance,
            } => {
                at.finite(&[("value", Some(value)), ("tolerance", Some(tolerance))])?;
                at.non_negative("tolerance", tolerance)?;
                at.each(signal, |signal| Bound::Final {
                    signal,
                    value,
                    tolerance,
                })
            }
        }
    }

    fn name(&self) -> String {
        match self {
            Bound::Max { signal, .. } => format!("max {signal}"),
            Bound::Min { signal, .. } => format!("min {signal}"),
            Bound::MaxAbs { signal, .. } => format!("max_abs {signal}"),
            Bound::Final { signal, .. } => format!("final {signal}"),
        }
    }

    fn check(&self, _: &FinalReference) -> Check {
        match *self {
            Bound::Max {
                signal,
                window,
                at_end: false,
                ..
            } => Check::Extreme {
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
            } => Check::Extreme {
                column: signal.column(),
                window,
                kind: Extreme::Min,
                best: None,
            },
            Bound::Max { .. } | Bound::Min { .. } | Bound::Final { .. } => Check::LastRow,
            Bound::MaxAbs { signal, window, .. } => Check::MaxAbs {
                column: signal.column(),
                window,
                best: None,
            },
        }
    }

    fn push(check: &mut Check, row: &SampleRow) {
        let t_s = row[0];
        match check {
            Check::LastRow => {}
            Check::Extreme {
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
            Check::MaxAbs {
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
        }
    }

    fn finish(&self, check: Check, last_row: &SampleRow, _: &BoundContext) -> BoundOutcome {
        let name = self.name();
        let final_value = |signal: SignalId| last_row[signal.column()];
        match (*self, check) {
            (
                Bound::Max { signal, value, .. } | Bound::Min { signal, value, .. },
                Check::Extreme {
                    window, kind, best, ..
                },
            ) => extreme(name, signal, value, window, kind, best),
            (Bound::Max { signal, value, .. }, Check::LastRow) => {
                extreme_at_end(name, signal, value, Extreme::Max, final_value(signal))
            }
            (Bound::Min { signal, value, .. }, Check::LastRow) => {
                extreme_at_end(name, signal, value, Extreme::Min, final_value(signal))
            }
            (
                Bound::MaxAbs {
                    signal,
                    value,
                    window,
                },
                Check::MaxAbs { best, .. },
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
                Check::LastRow,
            ) => final_within(name, signal, value, tolerance, final_value(signal)),
            (bound, check) => unreachable!("{bound:?} is never judged with {check:?}"),
        }
    }

    #[cfg(test)]
    fn on_trace(&self, trace: &crate::signals::Trace, _: &BoundContext) -> BoundOutcome {
        use super::oracle::{describe, empty_window, final_value, windowed};
        let name = self.name();
        let extreme = |signal: SignalId, value: f64, window, at_end, kind: Extreme| {
            let unit = signal.unit();
            let (word, relation) = kind.words();
            let expected = format!("{relation} {}", with_unit(value, unit));
            if at_end {
                let actual = final_value(trace, signal);
                let message = format!(
                    "{signal} final = {}, expected {expected}",
                    with_unit(actual, unit)
                );
                let pass = kind.holds(actual, value);
                return outcome(name.clone(), Some(actual), &expected, pass, message);
            }
            let best = windowed(trace, signal, window).reduce(|a, b| match kind {
                Extreme::Max => {
                    if b.1 > a.1 {
                        b
                    } else {
                        a
                    }
                }
                Extreme::Min => {
                    if b.1 < a.1 {
                        b
                    } else {
                        a
                    }
                }
            });
            match best {
                None => empty_window(name.clone(), expected, window),
                Some((t, actual)) => {
                    let message = format!(
                        "{signal} {word} = {} at t = {} s{}, expected {expected}",
                        with_unit(actual, unit),
                        sig4(t),
                        describe(&window)
                    );
                    let pass = kind.holds(actual, value);
                    outcome(name.clone(), Some(actual), &expected, pass, message)
                }
            }
        };
        match *self {
            Bound::Max {
                signal,
                value,
                window,
                at_end,
            } => extreme(signal, value, window, at_end, Extreme::Max),
            Bound::Min {
                signal,
                value,
                window,
                at_end,
            } => extreme(signal, value, window, at_end, Extreme::Min),
            Bound::MaxAbs {
                signal,
                value,
                window,
            } => {
                let unit = signal.unit();
                let expected = format!("≤ {}", with_unit(value, unit));
                match windowed(trace, signal, window).max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
                {
                    None => empty_window(name, expected, window),
                    Some((t, v)) => {
                        let pass = v.abs() <= value;
                        let message = format!(
                            "{signal} max |·| = {} at t = {} s{}, expected {expected}",
                            with_unit(v.abs(), unit),
                            sig4(t),
                            describe(&window)
                        );
                        outcome(name, Some(v.abs()), &expected, pass, message)
                    }
                }
            }
            Bound::Final {
                signal,
                value,
                tolerance,
            } => final_within(name, signal, value, tolerance, final_value(trace, signal)),
        }
    }

    #[cfg(test)]
    fn examples() -> Vec<Bound> {
        use super::oracle::examples::{windows, CURRENT2, ROLL, Z};
        let mut bounds = vec![];
        for window in windows() {
            for signal in [Z, ROLL, CURRENT2] {
                bounds.extend([
                    Bound::Max {
                        signal,
                        value: 1.0,
                        window,
                        at_end: false,
                    },
                    Bound::Min {
                        signal,
                        value: -0.1,
                        window,
                        at_end: false,
                    },
                    Bound::MaxAbs {
                        signal,
                        value: 1.0,
                        window,
                    },
                ]);
            }
        }
        let whole = Window::default();
        bounds.extend([
            Bound::Max {
                signal: Z,
                value: 1.0,
                window: whole,
                at_end: true,
            },
            Bound::Min {
                signal: ROLL,
                value: -0.29,
                window: whole,
                at_end: true,
            },
            Bound::Final {
                signal: Z,
                value: 1.0,
                tolerance: 1e-3,
            },
            Bound::Final {
                signal: CURRENT2,
                value: 0.0,
                tolerance: 1e-3,
            },
        ]);
        bounds
    }
}

/// `final`: the last value `actual` within `value ± tolerance`.
fn final_within(
    name: String,
    signal: SignalId,
    value: f64,
    tolerance: f64,
    actual: f64,
) -> BoundOutcome {
    let unit = signal.unit();
    let expected = format!("{} ± {}", sig4(value), with_unit(tolerance, unit));
    let pass = (actual - value).abs() <= tolerance;
    let message = format!(
        "{signal} final = {}, expected {expected}",
        with_unit(actual, unit)
    );
    outcome(name, Some(actual), &expected, pass, message)
}

#[derive(Debug, Clone, Copy)]
pub enum Extreme {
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
