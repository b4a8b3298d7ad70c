//! A signal that only rises or only falls: `monotonic`, no step against `direction` larger than
//! `tolerance` between consecutive samples in the window.

use super::{
    empty_window, outcome, BoundContext, BoundOutcome, Family, FinalReference, SpecAt, Window,
};
use crate::error::InputError;
use crate::format::{sig4, with_unit};
use crate::signals::{SampleRow, SignalId};
use serde::Deserialize;

/// Direction of a `monotonic` bound.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    Increasing,
    Decreasing,
}

/// The kind as written; the window `from_s`/`to_s` defaults to the whole run.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum BoundSpec {
    /// Never decreases (increasing) or never increases (decreasing) by more than `tolerance`
    /// between consecutive samples in the window.
    Monotonic {
        signal: String,
        direction: Direction,
        #[serde(default)]
        tolerance: f64,
        from_s: Option<f64>,
        to_s: Option<f64>,
    },
}

/// `monotonic` on one signal.
#[derive(Debug, Clone, PartialEq)]
pub struct Bound {
    pub signal: SignalId,
    pub direction: Direction,
    pub tolerance: f64,
    pub window: Window,
}

/// The window's samples so far, the previous value and the largest step against the direction
/// `(t_s, size)`.
#[derive(Debug, Clone)]
pub struct Check {
    column: usize,
    window: Window,
    sign: f64,
    samples: usize,
    previous: f64,
    worst: (f64, f64),
}

impl Family for Bound {
    type Spec = BoundSpec;
    type Check = Check;

    fn resolve(spec: &BoundSpec, at: &SpecAt) -> Result<Vec<Bound>, InputError> {
        let BoundSpec::Monotonic {
            ref signal,
            direction,
            tolerance,
            from_s,
            to_s,
        } = *spec;
        at.finite(&[("tolerance", Some(tolerance))])?;
        at.non_negative("tolerance", tolerance)?;
        let window = at.window(from_s, to_s)?;
        at.each(signal, |signal| Bound {
            signal,
            direction,
            tolerance,
            window,
        })
    }

    fn name(&self) -> String {
        format!("monotonic {}", self.signal)
    }

    fn check(&self, _: &FinalReference) -> Check {
        Check {
            column: self.signal.column(),
            window: self.window,
            sign: self.sign(),
            samples: 0,
            previous: f64::NAN,
            worst: (f64::NAN, 0.0),
        }
    }

    fn push(check: &mut Check, row: &SampleRow) {
        let t_s = row[0];
        if check.window.contains(t_s) {
            let value = row[check.column];
            if check.samples == 0 {
                check.worst = (t_s, 0.0);
            } else {
                let reversal = (-(value - check.previous) * check.sign).max(0.0);
                if reversal > check.worst.1 {
                    check.worst = (t_s, reversal);
                }
            }
            check.previous = value;
            check.samples += 1;
        }
    }

    fn finish(&self, check: Check, _: &SampleRow, _: &BoundContext) -> BoundOutcome {
        if check.samples < 2 {
            return empty_window(self.name(), self.expected(), self.window);
        }
        self.verdict(check.worst, &self.window.describe())
    }

    #[cfg(any(test, feature = "trace-oracle"))]
    fn on_trace(&self, trace: &crate::signals::Trace, _: &BoundContext) -> BoundOutcome {
        use super::oracle::{describe, empty_window, windowed};
        let samples: Vec<(f64, f64)> = windowed(trace, self.signal, self.window).collect();
        if samples.len() < 2 {
            return empty_window(self.name(), self.expected(), self.window);
        }
        // Largest step against the direction (0 when monotonic).
        let sign = self.sign();
        let worst = samples
            .windows(2)
            .map(|w| (w[1].0, (-(w[1].1 - w[0].1) * sign).max(0.0)))
            .fold(
                (samples[0].0, 0.0),
                |best, x| if x.1 > best.1 { x } else { best },
            );
        self.verdict(worst, &describe(&self.window))
    }

    #[cfg(any(test, feature = "trace-oracle"))]
    fn examples() -> Vec<Bound> {
        use super::oracle::examples::{windows, CURRENT2, ONE_SAMPLE, ROLL, Z};
        let mut bounds = vec![];
        for window in windows().into_iter().chain([ONE_SAMPLE]) {
            for direction in [Direction::Increasing, Direction::Decreasing] {
                for signal in [Z, ROLL, CURRENT2] {
                    bounds.push(Bound {
                        signal,
                        direction,
                        tolerance: 0.01,
                        window,
                    });
                }
            }
        }
        bounds
    }
}

impl Bound {
    /// +1 for increasing, −1 for decreasing.
    fn sign(&self) -> f64 {
        match self.direction {
            Direction::Increasing => 1.0,
            Direction::Decreasing => -1.0,
        }
    }

    fn word(&self) -> &'static str {
        match self.direction {
            Direction::Increasing => "increasing",
            Direction::Decreasing => "decreasing",
        }
    }

    fn expected(&self) -> String {
        format!(
            "{} (reversal ≤ {})",
            self.word(),
            with_unit(self.tolerance, self.signal.unit())
        )
    }

    /// The outcome for the largest reversal `(t_s, size)` (`in_window`: the window as the
    /// message says it).
    fn verdict(&self, (worst_t, worst_reversal): (f64, f64), in_window: &str) -> BoundOutcome {
        let signal = self.signal;
        let expected = self.expected();
        let pass = worst_reversal <= self.tolerance;
        let message = if worst_reversal > 0.0 {
            format!(
                "{signal} largest reversal = {} at t = {} s{in_window}, expected {expected}",
                with_unit(worst_reversal, signal.unit()),
                sig4(worst_t),
            )
        } else {
            format!(
                "{signal} is {}{in_window}, expected {expected}",
                self.word()
            )
        };
        outcome(self.name(), Some(worst_reversal), &expected, pass, message)
    }
}
