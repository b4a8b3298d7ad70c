//! Extremes and the final value of one signal: `max`, `min` (in a window, or at the last sample
//! with `at_end`), `max_abs` (|signal| in a window: the max tracking error with `error.*` /
//! `leg_error.*`), `peak_to_peak` (the swing max − min in a window within `[min, max]`: a limit
//! cycle's amplitude) and `final` (the last value within `value ± tolerance`).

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
    /// The swing `max − min` of the signal in the window within `[min, max]` (either may be
    /// left out, not both).
    PeakToPeak {
        signal: String,
        min: Option<f64>,
        max: Option<f64>,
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
    PeakToPeak {
        signal: SignalId,
        min: Option<f64>,
        max: Option<f64>,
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
    /// `peak_to_peak`: the window's lowest and highest samples `(t_s, value)`, the first of
    /// equals.
    Range {
        column: usize,
        window: Window,
        lowest: Option<(f64, f64)>,
        highest: Option<(f64, f64)>,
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
            BoundSpec::PeakToPeak {
                ref signal,
                min,
                max,
                from_s,
                to_s,
            } => {
                at.finite(&[("min", min), ("max", max)])?;
                for (key, v) in [("min", min), ("max", max)] {
                    if let Some(v) = v {
                        at.non_negative(key, v)?;
                    }
                }
                match (min, max) {
                    (None, None) => {
                        return Err(at
                            .error("bound `peak_to_peak` needs `min`, `max` or both")
                            .help("give the swing's lower bound `min`, its upper bound `max`, or both, in the signal's unit"));
                    }
                    (Some(low), Some(high)) if high < low => {
                        return Err(at
                            .error(format!(
                                "bound `peak_to_peak`: `max` = {high} is below `min` = {low}"
                            ))
                            .help("make max ≥ min"));
                    }
                    _ => {}
                }
                let window = at.window(from_s, to_s)?;
                at.each(signal, |signal| Bound::PeakToPeak {
                    signal,
                    min,
                    max,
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
            Bound::PeakToPeak { signal, .. } => format!("peak_to_peak {signal}"),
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
            Bound::PeakToPeak { signal, window, .. } => Check::Range {
                column: signal.column(),
                window,
                lowest: None,
                highest: None,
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
            Check::Range {
                column,
                window,
                lowest,
                highest,
            } => {
                if window.contains(t_s) {
                    let value = row[*column];
                    if lowest.is_none_or(|(_, low)| value < low) {
                        *lowest = Some((t_s, value));
                    }
                    if highest.is_none_or(|(_, high)| value > high) {
                        *highest = Some((t_s, value));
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
                Bound::PeakToPeak {
                    signal,
                    min,
                    max,
                    window,
                },
                Check::Range {
                    lowest, highest, ..
                },
            ) => peak_to_peak(name, signal, (min, max), window, lowest.zip(highest)),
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

    #[cfg(any(test, feature = "trace-oracle"))]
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
            Bound::PeakToPeak {
                signal,
                min,
                max,
                window,
            } => {
                let samples: Vec<(f64, f64)> = windowed(trace, signal, window).collect();
                let lowest = samples.iter().copied().reduce(|a, b| if b.1 < a.1 { b } else { a });
                let highest = samples.iter().copied().reduce(|a, b| if b.1 > a.1 { b } else { a });
                peak_to_peak(name, signal, (min, max), window, lowest.zip(highest))
            }
            Bound::Final {
                signal,
                value,
                tolerance,
            } => final_within(name, signal, value, tolerance, final_value(trace, signal)),
        }
    }

    #[cfg(any(test, feature = "trace-oracle"))]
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
                    Bound::PeakToPeak {
                        signal,
                        min: Some(0.01),
                        max: Some(1.0),
                        window,
                    },
                    Bound::PeakToPeak {
                        signal,
                        min: Some(0.5),
                        max: None,
                        window,
                    },
                    Bound::PeakToPeak {
                        signal,
                        min: None,
                        max: Some(0.001),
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

/// `peak_to_peak`: the swing between the window's `(lowest, highest)` samples `(t_s, value)`
/// within `[min, max]`.
fn peak_to_peak(
    name: String,
    signal: SignalId,
    (min, max): (Option<f64>, Option<f64>),
    window: Window,
    extremes: Option<((f64, f64), (f64, f64))>,
) -> BoundOutcome {
    let unit = signal.unit();
    let expected = match (min, max) {
        (Some(low), Some(high)) => {
            format!("in [{}, {}]", sig4(low), with_unit(high, unit))
        }
        (Some(low), None) => format!("≥ {}", with_unit(low, unit)),
        (None, Some(high)) => format!("≤ {}", with_unit(high, unit)),
        (None, None) => "any".to_string(),
    };
    let Some(((t_low, low), (t_high, high))) = extremes else {
        return empty_window(name, expected, window);
    };
    let swing = high - low;
    let pass = min.is_none_or(|m| swing >= m) && max.is_none_or(|m| swing <= m);
    let message = format!(
        "{signal} peak to peak = {} (min {} at t = {} s, max {} at t = {} s){}, expected {expected}",
        with_unit(swing, unit),
        with_unit(low, unit),
        sig4(t_low),
        with_unit(high, unit),
        sig4(t_high),
        window.describe()
    );
    outcome(name, Some(swing), &expected, pass, message)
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

#[cfg(test)]
mod tests {
    use super::super::{Bound as AnyBound, BoundSpec as AnySpec};
    use super::*;
    use crate::signals::{SignalGroup, SIGNAL_COUNT};
    use std::path::Path;

    const Z: SignalId = SignalId {
        group: SignalGroup::Pose,
        component: 2,
    };

    fn context() -> BoundContext {
        BoundContext {
            stroke_min_m: 0.0,
            stroke_max_m: 1.0,
            supply_v: 12.0,
            divergence: None,
        }
    }

    /// z = 0 until t = 1 s, then 0.3 m + 2 mm·sin(2π·5 Hz·t), sampled every 1 ms to 3 s (the
    /// sine's peaks and troughs fall on samples).
    fn rows() -> Vec<SampleRow> {
        (0..=3000)
            .map(|k| {
                let t = k as f64 * 1e-3;
                let mut row = [0.0; SIGNAL_COUNT];
                row[0] = t;
                if t >= 1.0 {
                    row[Z.column()] = 0.3 + 0.002 * (2.0 * std::f64::consts::PI * 5.0 * t).sin();
                }
                row
            })
            .collect()
    }

    fn swing(min: Option<f64>, max: Option<f64>, from_s: Option<f64>) -> BoundOutcome {
        let window = Window { from_s, to_s: None };
        AnyBound::from(Bound::PeakToPeak {
            signal: Z,
            min,
            max,
            window,
        })
        .judged(&rows(), &context())
    }

    /// The swing of a sine is twice its amplitude; `min` and `max` each bound it on their side,
    /// and the window leaves the step at t = 1 s out.
    #[test]
    fn peak_to_peak_of_a_sine_is_twice_its_amplitude() {
        let late = Some(1.0);
        let inside = swing(Some(0.0039), Some(0.0041), late);
        assert!(inside.pass, "{inside:?}");
        assert!((inside.actual.unwrap() - 0.004).abs() < 1e-12, "{inside:?}");
        assert_eq!(inside.name, "peak_to_peak pose.z");
        assert_eq!(inside.expected, "in [0.003900, 0.004100 m]");
        assert_eq!(
            inside.message,
            "pose.z peak to peak = 0.004000 m (min 0.2980 m at t = 1.150 s, max 0.3020 m at \
             t = 1.050 s) in [1.000, end] s, expected in [0.003900, 0.004100 m]"
        );
        assert!(swing(Some(0.0039), None, late).pass);
        assert!(!swing(Some(0.0041), None, late).pass);
        assert!(swing(None, Some(0.0041), late).pass);
        assert!(!swing(None, Some(0.0039), late).pass);
        // Over the whole run the swing includes the step from 0 to 0.3 m.
        let whole = swing(None, Some(0.0041), None);
        assert!(!whole.pass && (whole.actual.unwrap() - 0.302).abs() < 1e-12);
        let after_end = swing(Some(0.0), None, Some(10.0));
        assert!(!after_end.pass && after_end.actual.is_none());
        assert!(after_end.message.contains("no samples in [10.00, end] s"));
    }

    fn resolved(yaml: &str) -> Result<Vec<AnyBound>, String> {
        let spec: AnySpec = serde_saphyr::from_str(yaml).map_err(|e| e.to_string())?;
        let at = super::super::SpecAt {
            file: Path::new("s.yaml"),
            line: 3,
            column: 5,
        };
        spec.resolve(&at).map_err(|e| e.to_string())
    }

    /// Patterns expand to one bound per signal; bad fields are errors that name the place
    /// and what to do.
    #[test]
    fn peak_to_peak_resolution_checks_its_fields() {
        let bounds = resolved("peak_to_peak: {signal: leg_error.*, min: 0.0001, from_s: 2}")
            .unwrap();
        assert_eq!(bounds.len(), 6);
        assert_eq!(bounds[0].name(), "peak_to_peak leg_error.1");
        for (yaml, message) in [
            (
                "peak_to_peak: {signal: pose.z}",
                "s.yaml:3:5: error: bound `peak_to_peak` needs `min`, `max` or both",
            ),
            (
                "peak_to_peak: {signal: pose.z, min: 0.2, max: 0.1}",
                "`max` = 0.1 is below `min` = 0.2",
            ),
            (
                "peak_to_peak: {signal: pose.z, min: -0.1}",
                "bound `min` must not be negative, got -0.1",
            ),
            (
                "peak_to_peak: {signal: pose.z, max: .nan}",
                "bound `max` is NaN, not a finite number",
            ),
            (
                "peak_to_peak: {signal: pose.z, max: 1, from_s: 2, to_s: 1}",
                "window ends (to_s = 1) before it starts (from_s = 2)",
            ),
            ("peak_to_peak: {signal: pose.w, max: 1}", "pose.w"),
        ] {
            let error = resolved(yaml).unwrap_err();
            assert!(error.contains(message), "{yaml}: {error}");
            assert!(error.contains("help:"), "{yaml}: {error}");
        }
        let unknown = resolved("peak_to_peak: {signal: pose.z, max: 1, start_s: 2}").unwrap_err();
        assert!(unknown.contains("unknown field `start_s`"), "{unknown}");
    }
}
