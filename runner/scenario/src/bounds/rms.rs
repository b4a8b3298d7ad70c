//! The root mean square of one signal over a window: `rms` (the RMS tracking error with
//! `error.*` / `leg_error.*`).

use super::{
    empty_window, outcome, BoundContext, BoundOutcome, Family, FinalReference, SpecAt, Window,
};
use crate::error::InputError;
use crate::format::with_unit;
use crate::signals::{SampleRow, SignalId};
use serde::Deserialize;

/// The kind as written; the window `from_s`/`to_s` defaults to the whole run.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum BoundSpec {
    /// Root mean square over the window `≤ max` (RMS tracking error with `error.*`).
    Rms {
        signal: String,
        max: f64,
        from_s: Option<f64>,
        to_s: Option<f64>,
    },
}

/// `rms`: √(Σ value² / n) over the window's samples `≤ max`.
#[derive(Debug, Clone, PartialEq)]
pub struct Bound {
    pub signal: SignalId,
    pub max: f64,
    pub window: Window,
}

/// Σ value² and the number of samples in the window.
#[derive(Debug, Clone)]
pub struct Check {
    column: usize,
    window: Window,
    sum_of_squares: f64,
    samples: usize,
}

impl Family for Bound {
    type Spec = BoundSpec;
    type Check = Check;

    fn resolve(spec: &BoundSpec, at: &SpecAt) -> Result<Vec<Bound>, InputError> {
        let BoundSpec::Rms {
            ref signal,
            max,
            from_s,
            to_s,
        } = *spec;
        at.finite(&[("max", Some(max))])?;
        at.non_negative("max", max)?;
        let window = at.window(from_s, to_s)?;
        at.each(signal, |signal| Bound {
            signal,
            max,
            window,
        })
    }

    fn name(&self) -> String {
        format!("rms {}", self.signal)
    }

    fn check(&self, _: &FinalReference) -> Check {
        Check {
            column: self.signal.column(),
            window: self.window,
            sum_of_squares: 0.0,
            samples: 0,
        }
    }

    fn push(check: &mut Check, row: &SampleRow) {
        if check.window.contains(row[0]) {
            let value = row[check.column];
            check.sum_of_squares += value * value;
            check.samples += 1;
        }
    }

    fn finish(&self, check: Check, _: &SampleRow, _: &BoundContext) -> BoundOutcome {
        if check.samples == 0 {
            return empty_window(self.name(), self.expected(), self.window);
        }
        self.verdict(
            (check.sum_of_squares / check.samples as f64).sqrt(),
            &self.window.describe(),
        )
    }

    #[cfg(test)]
    fn on_trace(&self, trace: &crate::signals::Trace, _: &BoundContext) -> BoundOutcome {
        use super::oracle::{describe, empty_window, windowed};
        let values: Vec<f64> = windowed(trace, self.signal, self.window)
            .map(|(_, v)| v)
            .collect();
        if values.is_empty() {
            return empty_window(self.name(), self.expected(), self.window);
        }
        let rms = (values.iter().map(|v| v * v).sum::<f64>() / values.len() as f64).sqrt();
        self.verdict(rms, &describe(&self.window))
    }

    #[cfg(test)]
    fn examples() -> Vec<Bound> {
        use super::oracle::examples::{windows, CURRENT2, ROLL, Z};
        let mut bounds = vec![];
        for window in windows() {
            for signal in [Z, ROLL, CURRENT2] {
                bounds.push(Bound {
                    signal,
                    max: 0.5,
                    window,
                });
            }
        }
        bounds
    }
}

impl Bound {
    fn expected(&self) -> String {
        format!("≤ {}", with_unit(self.max, self.signal.unit()))
    }

    /// The outcome for the window's RMS `rms` (`in_window`: the window as the message says it).
    fn verdict(&self, rms: f64, in_window: &str) -> BoundOutcome {
        let expected = self.expected();
        let message = format!(
            "{} rms = {}{in_window}, expected {expected}",
            self.signal,
            with_unit(rms, self.signal.unit()),
        );
        outcome(self.name(), Some(rms), &expected, rms <= self.max, message)
    }
}
