//! Test-only oracle: the trace-based evaluation the runner used before it judged runs online
//! (kept verbatim but for `self` → `bound` and the trace accessors), against which the tests
//! prove the [`Judge`](super::Judge) gives bit-identical verdicts, metrics and timing.

use crate::metrics::Metrics;
use crate::target::timing::{
    pacing_name, wire_bytes_per_round_trip, wire_limited_rate_hz, Distribution, TimingSummary,
};
use std::collections::BTreeMap;
use stewart_protocol::Pacing;
use stewart_scenario::bounds::{Bound, BoundContext, BoundOutcome, SettlingBand, Window};
use stewart_scenario::format::{sig4, with_unit};
use stewart_scenario::scenario::schema::Direction;
use stewart_scenario::signals::{SignalGroup, SignalId, Trace, POSE_AXES};

const T: SignalId = SignalId {
    group: SignalGroup::Time,
    component: 0,
};

/// The verdict of `bound` on the whole trace, as the runner gave it before judging online.
pub fn evaluate(bound: &Bound, trace: &Trace, context: &BoundContext) -> BoundOutcome {
    let name = bound.name();
    if let Bound::NoDivergence = bound {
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
        let stopped_s = trace.column(T).last().unwrap_or(0.0);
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
    match *bound {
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
            match windowed(trace, signal, window).max_by(|a, b| a.1.abs().total_cmp(&b.1.abs())) {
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
                describe(&window)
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
                    describe(&window)
                )
            } else {
                format!(
                    "{signal} is {word}{}, expected {expected}",
                    describe(&window)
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

fn contains(window: &Window, t_s: f64) -> bool {
    window.from_s.is_none_or(|from| t_s >= from - 1e-12)
        && window.to_s.is_none_or(|to| t_s <= to + 1e-12)
}

fn describe(window: &Window) -> String {
    match (window.from_s, window.to_s) {
        (None, None) => String::new(),
        (from, to) => format!(
            " in [{}, {}] s",
            sig4(from.unwrap_or(0.0)),
            to.map_or("end".to_string(), sig4)
        ),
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
        describe(&window)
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
        .filter(move |(t, _)| contains(&window, *t))
}

fn final_value(trace: &Trace, signal: SignalId) -> f64 {
    trace.column(signal).last().unwrap_or(f64::NAN)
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
                describe(&window)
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
fn reference_of(signal: SignalId) -> Option<SignalId> {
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

/// The metrics of the whole trace, as the runner gave them before judging online.
pub fn metrics(trace: &Trace, context: &BoundContext) -> Option<Metrics> {
    if trace.is_empty() {
        return None;
    }
    let column = |g, c| SignalId::new(g, c);
    let last = |id: SignalId| trace.column(id).last().unwrap_or(f64::NAN);
    let first = |id: SignalId| trace.column(id).next().unwrap_or(f64::NAN);
    let final_pose = std::array::from_fn(|i| last(column(SignalGroup::Pose, i)));
    let rms_error_pose = std::array::from_fn(|i| rms(trace.column(column(SignalGroup::Error, i))));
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
        let settle = evaluate(
            &Bound::SettlingTime {
                signal: pose,
                max_s: f64::INFINITY,
                target: None,
                band: SettlingBand::PercentOfStep(2.0),
                hold_s: None,
                start_s,
            },
            trace,
            context,
        );
        let overshoot = evaluate(
            &Bound::Overshoot {
                signal: pose,
                max_percent: f64::INFINITY,
                target: None,
                start_s,
            },
            trace,
            context,
        );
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

/// Nearest-rank median/p95 and max of the finite values.
fn distribution(values: impl Iterator<Item = f64>) -> Option<Distribution> {
    let mut sorted: Vec<f64> = values.filter(|v| v.is_finite()).collect();
    if sorted.is_empty() {
        return None;
    }
    sorted.sort_by(f64::total_cmp);
    let rank =
        |p: f64| sorted[((p * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len()) - 1];
    Some(Distribution {
        median: rank(0.5),
        p95: rank(0.95),
        max: sorted[sorted.len() - 1],
    })
}

/// The timing summary of the whole trace, as the runner gave it before judging online.
pub fn timing(trace: &Trace, pacing: Pacing, baud: u32, measured: bool) -> Option<TimingSummary> {
    if trace.is_empty() {
        return None;
    }
    let column = |c| trace.column(SignalId::new(SignalGroup::Timing, c));
    let last = |c| {
        trace
            .column(SignalId::new(SignalGroup::Timing, c))
            .last()
            .unwrap_or(0.0)
    };
    // The first sample has no predecessor: its period is 0.
    let wall_s: f64 = column(0).sum();
    let achieved_rate_hz = (measured && wall_s > 0.0).then(|| (trace.len() - 1) as f64 / wall_s);
    Some(TimingSummary {
        pacing: pacing_name(pacing).to_string(),
        baud: measured.then_some(baud),
        round_trips: trace.len(),
        latency_s: distribution(column(2)),
        compute_s: distribution(column(3)),
        jitter_s: distribution(column(1)),
        retransmissions: last(4) as u32,
        misses: last(5) as u32,
        late_commands: last(6) as u32,
        backlog_bytes: distribution(column(7)),
        wire_bytes_per_round_trip: wire_bytes_per_round_trip(),
        wire_limited_rate_hz: measured.then(|| wire_limited_rate_hz(baud)),
        achieved_rate_hz,
    })
}
