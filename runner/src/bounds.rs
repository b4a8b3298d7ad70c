//! Pass/fail criteria evaluated on a recorded [`Trace`] (simulation time only). Every outcome
//! carries the actual value, the expectation and a one-line message that states both.

use crate::format::{sig4, with_unit};
use crate::scenario::schema::Direction;
use crate::signals::{SignalGroup, SignalId, Trace};
use serde::{Deserialize, Serialize};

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

impl Bound {
    /// The signals [`Bound::evaluate`] reads besides `t` (what a run must keep for it).
    pub fn signals(&self) -> Vec<SignalId> {
        match self {
            Bound::Max { signal, .. }
            | Bound::Min { signal, .. }
            | Bound::MaxAbs { signal, .. }
            | Bound::Final { signal, .. }
            | Bound::Rms { signal, .. }
            | Bound::Monotonic { signal, .. } => vec![*signal],
            // Without a `target`, a step response aims at the reference's final value.
            Bound::Overshoot { signal, .. }
            | Bound::RiseTime { signal, .. }
            | Bound::SettlingTime { signal, .. } => std::iter::once(*signal)
                .chain(reference_of(*signal))
                .collect(),
            Bound::LegStroke => SignalId::of_group(SignalGroup::LegLength).collect(),
            Bound::VoltageSaturation { .. } => SignalId::of_group(SignalGroup::Voltage).collect(),
            Bound::NoDivergence => vec![],
        }
    }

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

    /// Evaluates the bound on the trace.
    pub fn evaluate(&self, trace: &Trace, context: &BoundContext) -> BoundOutcome {
        let name = self.name();
        if let Bound::NoDivergence = self {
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
            let stopped_s = trace.end_s().unwrap_or(0.0);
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
        if trace.is_empty() {
            return outcome(name, None, "samples", false, "no samples recorded".into());
        }
        match *self {
            Bound::Max {
                signal,
                value,
                window,
                at_end,
            } => extreme(name, trace, signal, value, window, at_end, Extreme::Max),
            Bound::Min {
                signal,
                value,
                window,
                at_end,
            } => extreme(name, trace, signal, value, window, at_end, Extreme::Min),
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
                            window.describe()
                        );
                        outcome(name, Some(v.abs()), &expected, pass, message)
                    }
                }
            }
            Bound::Final {
                signal,
                value,
                tolerance,
            } => {
                let unit = signal.unit();
                let actual = final_value(trace, signal);
                let expected = format!("{} ± {}", sig4(value), with_unit(tolerance, unit));
                let pass = (actual - value).abs() <= tolerance;
                let message = format!(
                    "{signal} final = {}, expected {expected}",
                    with_unit(actual, unit)
                );
                outcome(name, Some(actual), &expected, pass, message)
            }
            Bound::Rms {
                signal,
                max,
                window,
            } => {
                let unit = signal.unit();
                let expected = format!("≤ {}", with_unit(max, unit));
                let values: Vec<f64> = windowed(trace, signal, window).map(|(_, v)| v).collect();
                if values.is_empty() {
                    return empty_window(name, expected, window);
                }
                let rms = (values.iter().map(|v| v * v).sum::<f64>() / values.len() as f64).sqrt();
                let message = format!(
                    "{signal} rms = {}{}, expected {expected}",
                    with_unit(rms, unit),
                    window.describe()
                );
                outcome(name, Some(rms), &expected, rms <= max, message)
            }
            Bound::Overshoot {
                signal,
                max_percent,
                target,
                start_s,
            } => {
                let expected = format!("≤ {}%", sig4(max_percent));
                match step_response(trace, signal, target, start_s) {
                    Err(why) => outcome(name, None, &expected, false, format!("{signal}: {why}")),
                    Ok(step) => {
                        let percent = step.overshoot_percent(trace, signal);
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
            Bound::RiseTime {
                signal,
                max_s,
                target,
                start_s,
                low_percent,
                high_percent,
            } => {
                let expected = format!("≤ {} s", sig4(max_s));
                let label = format!("{low_percent}–{high_percent}% rise time");
                match step_response(trace, signal, target, start_s) {
                    Err(why) => outcome(name, None, &expected, false, format!("{signal}: {why}")),
                    Ok(step) => {
                        let low = step.first_time_reaching(trace, signal, low_percent);
                        let high = step.first_time_reaching(trace, signal, high_percent);
                        match (low, high) {
                            (Some(t_low), Some(t_high)) => {
                                let rise_s = t_high - t_low;
                                let message = format!(
                                    "{signal} {label} = {} s, expected {expected}",
                                    sig4(rise_s)
                                );
                                outcome(name, Some(rise_s), &expected, rise_s <= max_s, message)
                            }
                            _ => outcome(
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
                }
            }
            Bound::SettlingTime {
                signal,
                max_s,
                target,
                band,
                hold_s,
                start_s,
            } => {
                let expected = format!("≤ {} s", sig4(max_s));
                match step_response(trace, signal, target, start_s) {
                    Err(why) => outcome(name, None, &expected, false, format!("{signal}: {why}")),
                    Ok(step) => {
                        let band_abs = match band {
                            SettlingBand::Absolute(b) => b,
                            SettlingBand::PercentOfStep(p) => p / 100.0 * step.size().abs(),
                        };
                        let band_text = format!(
                            "{} ± {}",
                            sig4(step.target),
                            with_unit(band_abs, signal.unit())
                        );
                        match settling_time(trace, signal, step.target, band_abs, hold_s, start_s) {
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
            Bound::Monotonic {
                signal,
                direction,
                tolerance,
                window,
            } => {
                let unit = signal.unit();
                let sign = match direction {
                    Direction::Increasing => 1.0,
                    Direction::Decreasing => -1.0,
                };
                let word = match direction {
                    Direction::Increasing => "increasing",
                    Direction::Decreasing => "decreasing",
                };
                let expected = format!("{word} (reversal ≤ {})", with_unit(tolerance, unit));
                let samples: Vec<(f64, f64)> = windowed(trace, signal, window).collect();
                if samples.len() < 2 {
                    return empty_window(name, expected, window);
                }
                // Largest step against the direction (0 when monotonic).
                let (worst_t, worst_reversal) = samples
                    .windows(2)
                    .map(|w| (w[1].0, (-(w[1].1 - w[0].1) * sign).max(0.0)))
                    .fold(
                        (samples[0].0, 0.0),
                        |best, x| if x.1 > best.1 { x } else { best },
                    );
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
            Bound::LegStroke => {
                let legs = (0..6).map(|c| SignalId::new(SignalGroup::LegLength, c));
                let (mut lowest, mut highest) = (f64::INFINITY, f64::NEG_INFINITY);
                for leg in legs {
                    for v in trace.column(leg) {
                        lowest = lowest.min(v);
                        highest = highest.max(v);
                    }
                }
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
            Bound::VoltageSaturation { max_fraction } => {
                let limit_v = max_fraction * context.supply_v;
                let mut worst = (0.0_f64, 0usize, 0.0_f64);
                for leg in 0..6 {
                    for (t, v) in trace.series(SignalId::new(SignalGroup::Voltage, leg)) {
                        if v.abs() > worst.0 {
                            worst = (v.abs(), leg, t);
                        }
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
                    sig4(worst.0),
                    worst.1 + 1,
                    sig4(worst.2)
                );
                outcome(name, Some(worst.0), &expected, worst.0 <= limit_v, message)
            }
            Bound::NoDivergence => unreachable!("handled above"),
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

fn windowed(
    trace: &Trace,
    signal: SignalId,
    window: Window,
) -> impl Iterator<Item = (f64, f64)> + '_ {
    trace
        .series(signal)
        .filter(move |(t, _)| window.contains(*t))
}

fn final_value(trace: &Trace, signal: SignalId) -> f64 {
    trace.last(signal).unwrap_or(f64::NAN)
}

#[derive(Clone, Copy)]
enum Extreme {
    Max,
    Min,
}

fn extreme(
    name: String,
    trace: &Trace,
    signal: SignalId,
    value: f64,
    window: Window,
    at_end: bool,
    kind: Extreme,
) -> BoundOutcome {
    let unit = signal.unit();
    let (word, relation) = match kind {
        Extreme::Max => ("max", "≤"),
        Extreme::Min => ("min", "≥"),
    };
    let expected = format!("{relation} {}", with_unit(value, unit));
    if at_end {
        let actual = final_value(trace, signal);
        let pass = match kind {
            Extreme::Max => actual <= value,
            Extreme::Min => actual >= value,
        };
        let message = format!(
            "{signal} final = {}, expected {expected}",
            with_unit(actual, unit)
        );
        return outcome(name, Some(actual), &expected, pass, message);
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
        None => empty_window(name, expected, window),
        Some((t, actual)) => {
            let pass = match kind {
                Extreme::Max => actual <= value,
                Extreme::Min => actual >= value,
            };
            let message = format!(
                "{signal} {word} = {} at t = {} s{}, expected {expected}",
                with_unit(actual, unit),
                sig4(t),
                window.describe()
            );
            outcome(name, Some(actual), &expected, pass, message)
        }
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

    fn overshoot_percent(&self, trace: &Trace, signal: SignalId) -> f64 {
        trace
            .series(signal)
            .filter(|(t, _)| *t >= self.start_s)
            .map(|(_, v)| self.progress_percent(v) - 100.0)
            .fold(0.0, f64::max)
    }

    fn first_time_reaching(&self, trace: &Trace, signal: SignalId, percent: f64) -> Option<f64> {
        trace
            .series(signal)
            .find(|(t, v)| *t >= self.start_s && self.progress_percent(*v) >= percent)
            .map(|(t, _)| t)
    }
}

/// The matching reference signal of a tracked signal (`pose.z` → `reference.z`,
/// `leg_length.3`/`measured_leg.3` → `reference_leg.3`).
pub fn reference_of(signal: SignalId) -> Option<SignalId> {
    let group = match signal.group {
        SignalGroup::Pose => SignalGroup::Reference,
        SignalGroup::LegLength | SignalGroup::MeasuredLeg => SignalGroup::ReferenceLeg,
        _ => return None,
    };
    Some(SignalId::new(group, signal.component))
}

fn step_response(
    trace: &Trace,
    signal: SignalId,
    target: Option<f64>,
    start_s: f64,
) -> Result<StepResponse, String> {
    let start = trace
        .series(signal)
        .find(|(t, _)| *t >= start_s - 1e-12)
        .map(|(_, v)| v)
        .ok_or_else(|| format!("no samples after start_s = {} s", sig4(start_s)))?;
    let target = target
        .or_else(|| reference_of(signal).map(|r| final_value(trace, r)))
        .unwrap_or_else(|| final_value(trace, signal));
    let step = StepResponse {
        start,
        target,
        start_s,
    };
    if step.size().abs() < 1e-12 {
        return Err(format!(
            "no step to measure: start {} equals target {} (set `target` or `start_s`)",
            sig4(start),
            sig4(target)
        ));
    }
    Ok(step)
}

/// Time after `start_s` at which the signal enters `target ± band` and then stays in it for
/// `hold_s` (or, without `hold_s`, until the end of the run).
fn settling_time(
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signals::SIGNAL_COUNT;

    const Z: SignalId = SignalId {
        group: SignalGroup::Pose,
        component: 2,
    };

    /// A first-order step response z(t) = 1 − e^(−t/τ) sampled every 1 ms, reference 1.
    fn first_order(tau_s: f64) -> Trace {
        let mut trace = Trace::default();
        for k in 0..=5000 {
            let t = k as f64 * 1e-3;
            let mut row = [0.0; SIGNAL_COUNT];
            row[0] = t;
            row[Z.column()] = 1.0 - (-t / tau_s).exp();
            row[SignalId::new(SignalGroup::Reference, 2).column()] = 1.0;
            trace.push(&row);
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
        .evaluate(&trace, &context());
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
        .evaluate(&trace, &context());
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
        .evaluate(&trace, &context());
        assert_eq!(overshoot.actual, Some(0.0));
        let mono = Bound::Monotonic {
            signal: Z,
            direction: Direction::Increasing,
            tolerance: 0.0,
            window: Window::default(),
        }
        .evaluate(&trace, &context());
        assert!(mono.pass, "{mono:?}");
        let mono_down = Bound::Monotonic {
            signal: Z,
            direction: Direction::Decreasing,
            tolerance: 0.0,
            window: Window::default(),
        }
        .evaluate(&trace, &context());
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
        .evaluate(&trace, &context());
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
        .evaluate(&trace, &context());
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
        .evaluate(&trace, &context());
        assert!(
            max_early.pass && (max_early.actual.unwrap() - (1.0 - (-0.5f64).exp())).abs() < 1e-12
        );
    }

    #[test]
    fn divergence_fails_every_bound() {
        let trace = first_order(0.2);
        let mut ctx = context();
        ctx.divergence = Some("current not finite at t = 0.1 s".into());
        assert!(!Bound::NoDivergence.evaluate(&trace, &ctx).pass);
        assert!(!Bound::LegStroke.evaluate(&trace, &ctx).pass);
    }

    /// Every column a different function of time, pose.z a first-order step to reference.z = 1.
    fn distinct_columns(rows: usize, keep: Option<Vec<SignalId>>) -> Trace {
        let mut trace = match keep {
            Some(signals) => Trace::keeping(rows, signals),
            None => Trace::with_capacity(rows),
        };
        for k in 0..rows {
            let t = k as f64 * 1e-3;
            let row: [f64; SIGNAL_COUNT] = std::array::from_fn(|c| match c {
                0 => t,
                _ if c == Z.column() => 1.0 - (-t / 0.05).exp() + 0.02 * (40.0 * t).sin(),
                _ if c == SignalId::new(SignalGroup::Reference, 2).column() => 1.0,
                _ => (c as f64 * 0.37 + t * (1.0 + c as f64)).sin() * (c as f64 + 1.0),
            });
            trace.push(&row);
        }
        trace
    }

    #[test]
    fn a_trace_of_the_signals_a_bound_names_judges_it_as_the_whole_trace() {
        let whole = Window::default();
        let window = Window {
            from_s: Some(0.1),
            to_s: Some(0.4),
        };
        let leg3 = SignalId::new(SignalGroup::LegLength, 2);
        let bounds = [
            Bound::Max {
                signal: Z,
                value: 0.9,
                window,
                at_end: false,
            },
            Bound::Min {
                signal: leg3,
                value: -1.0,
                window: whole,
                at_end: true,
            },
            Bound::MaxAbs {
                signal: leg3,
                value: 2.0,
                window,
            },
            Bound::Final {
                signal: Z,
                value: 1.0,
                tolerance: 0.01,
            },
            Bound::Rms {
                signal: leg3,
                max: 1.0,
                window: whole,
            },
            Bound::Overshoot {
                signal: Z,
                max_percent: 1.0,
                target: None,
                start_s: 0.0,
            },
            Bound::RiseTime {
                signal: Z,
                max_s: 0.2,
                target: None,
                start_s: 0.0,
                low_percent: 10.0,
                high_percent: 90.0,
            },
            Bound::SettlingTime {
                signal: Z,
                max_s: 0.3,
                target: None,
                band: SettlingBand::PercentOfStep(5.0),
                hold_s: Some(0.05),
                start_s: 0.0,
            },
            Bound::Monotonic {
                signal: Z,
                direction: Direction::Increasing,
                tolerance: 0.001,
                window: whole,
            },
            Bound::LegStroke,
            Bound::VoltageSaturation { max_fraction: 0.5 },
            Bound::NoDivergence,
        ];
        let full = distinct_columns(500, None);
        for bound in &bounds {
            let kept = distinct_columns(500, Some(bound.signals()));
            assert_eq!(
                bound.evaluate(&kept, &context()),
                bound.evaluate(&full, &context()),
                "{}",
                bound.name()
            );
        }
        let kept = distinct_columns(500, Some(crate::metrics::Metrics::signals().collect()));
        assert_eq!(
            crate::metrics::Metrics::of(&kept, &context()),
            crate::metrics::Metrics::of(&full, &context())
        );
    }

    #[test]
    #[should_panic(expected = "signal pose.z was not kept")]
    fn reading_a_signal_the_trace_did_not_keep_is_a_loud_bug() {
        let trace = distinct_columns(10, Some(vec![SignalId::new(SignalGroup::Voltage, 0)]));
        let _ = final_value(&trace, Z);
    }
}
