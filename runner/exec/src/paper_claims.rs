//! The paper's claims: those of its Section IV (Figs. 4–6 and the HIL claim), each checked on
//! the runs of this batch into a verdict with what was measured. The claims' text, the
//! scenarios they refer to and the pass criteria live in a data file
//! (`reports/paper_claims.yaml`); this module only knows how to measure each kind of check.
//! The report renders the outcomes and draws the claims' plots (stewart-report's `paper`).

use crate::replay::{ReplayDifference, ReplayError};
use serde::Deserialize;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use stewart_scenario::bounds::monotonic::Direction;
use stewart_scenario::format::sig4;
use stewart_scenario::signals::{SignalId, Trace};

/// Where the paper claims are read from when `--paper-claims` is not given.
pub const DEFAULT_CLAIMS_FILE: &str = "reports/paper_claims.yaml";

/// `reports/paper_claims.yaml`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClaimsFile {
    pub claims: Vec<Claim>,
}

/// One claim of the paper and how it is checked.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Claim {
    pub id: String,
    pub title: String,
    /// The paper's words.
    pub paper: String,
    #[serde(default)]
    pub plot: Option<ClaimPlot>,
    /// The controller targets a claim about the board is checked on (the HIL claim: qemu,
    /// serial), each reported on its own; a target other than this batch's is "not run", and
    /// a claim whose scenarios ran on none of them is "not checked on a controller target"
    /// whatever its measurements show (on `sim` the HIL replay differs by 0 by construction).
    #[serde(default)]
    pub targets: Vec<String>,
    pub checks: Vec<CheckSpec>,
}

/// An overlay of one signal of several scenarios, optionally with their difference.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClaimPlot {
    pub signal: String,
    pub scenarios: Vec<String>,
    /// Also plot `first − second`.
    #[serde(default)]
    pub difference: bool,
}

/// One criterion: its text for people and exactly one measurement.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckSpec {
    pub criterion: String,
    pub monotonic: Option<MonotonicCheck>,
    pub change: Option<ChangeCheck>,
    pub difference: Option<DifferenceCheck>,
    pub terminal_rate: Option<TerminalRateCheck>,
    pub replay: Option<ReplayCheck>,
}

/// The signal never moves against `direction` by more than `tolerance` between samples.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MonotonicCheck {
    pub scenario: String,
    pub signal: String,
    pub direction: Direction,
    #[serde(default)]
    pub tolerance: f64,
    #[serde(default)]
    pub from_s: f64,
}

/// Final minus initial value within `[min, max]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChangeCheck {
    pub scenario: String,
    pub signal: String,
    pub min: Option<f64>,
    pub max: Option<f64>,
}

/// `a − b` of one signal at the samples of `a`: max |Δ| ≤ `max_abs` (RMS Δ reported).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DifferenceCheck {
    pub a: String,
    pub b: String,
    pub signal: String,
    pub max_abs: f64,
}

/// Slope of a least-squares line through the signal over the last `last_fraction` of the
/// run, within `[min, max]` (units of the signal per second).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TerminalRateCheck {
    pub scenario: String,
    pub signal: String,
    pub last_fraction: f64,
    pub min: Option<f64>,
    pub max: Option<f64>,
}

/// The run's recorded voltages replayed open loop (see [`crate::replay`]).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReplayCheck {
    pub scenario: String,
    pub max_abs_position_m: f64,
    pub max_abs_angle_rad: f64,
}

/// Whether a claim holds on this batch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ClaimVerdict {
    Holds,
    DoesNotHold,
    NotRun,
    /// A claim about the controller target whose scenarios ran on none of its `targets`.
    NotCheckedOnTarget,
}

impl ClaimVerdict {
    pub fn label(self) -> &'static str {
        match self {
            ClaimVerdict::Holds => "holds",
            ClaimVerdict::DoesNotHold => "does not hold",
            ClaimVerdict::NotRun => "not run",
            ClaimVerdict::NotCheckedOnTarget => "not checked on a controller target",
        }
    }

    fn all(verdicts: impl Iterator<Item = ClaimVerdict>) -> ClaimVerdict {
        let mut result = ClaimVerdict::Holds;
        for v in verdicts {
            match v {
                ClaimVerdict::DoesNotHold => return ClaimVerdict::DoesNotHold,
                ClaimVerdict::NotRun | ClaimVerdict::NotCheckedOnTarget => result = v,
                ClaimVerdict::Holds => {}
            }
        }
        result
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct CheckOutcome {
    pub criterion: String,
    pub measured: String,
    pub verdict: ClaimVerdict,
}

#[derive(Debug, Clone, PartialEq)]
pub struct ClaimOutcome {
    pub id: String,
    pub title: String,
    pub paper: String,
    pub checks: Vec<CheckOutcome>,
    pub verdict: ClaimVerdict,
    /// Per listed target: its verdict (this batch's target) or "not run".
    pub targets: Vec<(String, ClaimVerdict)>,
}

/// What the claims need from the runs, gathered scenario by scenario while each recording is
/// in memory (full-resolution signals and replays; nothing else is kept).
#[derive(Debug, Default)]
pub struct ClaimData {
    pub series: BTreeMap<(String, String), Vec<(f64, f64)>>,
    pub replays: BTreeMap<String, Result<ReplayDifference, ReplayError>>,
    /// The target recorded in each scenario's MCAP metadata.
    pub targets: BTreeMap<String, String>,
}

impl ClaimData {
    /// Adds what was gathered from other runs (keyed by scenario name, so runs never collide;
    /// a name gathered twice keeps `other`'s data, as gathering it again would).
    pub fn absorb(&mut self, other: ClaimData) {
        self.series.extend(other.series);
        self.replays.extend(other.replays);
        self.targets.extend(other.targets);
    }
}

/// A paper claims file that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ClaimsError {
    #[error("{}: cannot read the paper claims: {source}", path.display())]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The YAML does not parse; `at` is `:line:column` when known.
    #[error("{}{at}: error: {message}\n  help: see the comment at the top of the file for the keys", path.display())]
    Yaml {
        path: PathBuf,
        at: String,
        message: String,
    },
    #[error("{}: error: claim `{claim}`: unknown signal `{signal}`; valid signals are {}", path.display(), stewart_scenario::signals::valid_signal_summary())]
    Signal {
        path: PathBuf,
        claim: String,
        signal: String,
    },
    #[error("{}: error: claim `{claim}`, check `{criterion}`: give exactly one of monotonic, change, difference, terminal_rate, replay", path.display())]
    CheckKinds {
        path: PathBuf,
        claim: String,
        criterion: String,
    },
}

impl ClaimsFile {
    /// Reads and checks the claims file; errors name the file, the position and what to do.
    pub fn load(path: &Path) -> Result<ClaimsFile, ClaimsError> {
        let text = stewart_scenario::input_file::read_text(
            path,
            stewart_scenario::input_file::MAX_CLAIMS_BYTES,
            "a paper-claims file",
        )
        .map_err(|source| ClaimsError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        let file: ClaimsFile = serde_saphyr::from_str(&text).map_err(|e| ClaimsError::Yaml {
            path: path.to_path_buf(),
            at: e
                .location()
                .map(|l| format!(":{}:{}", l.line(), l.column()))
                .unwrap_or_default(),
            message: e.without_snippet().to_string(),
        })?;
        for claim in &file.claims {
            let mut signals = claim.checks.iter().filter_map(|c| c.signal_name());
            let plot_signal = claim.plot.as_ref().map(|p| p.signal.as_str());
            if let Some(bad) = plot_signal
                .into_iter()
                .chain(&mut signals)
                .find(|s| SignalId::parse(s).is_none())
            {
                return Err(ClaimsError::Signal {
                    path: path.to_path_buf(),
                    claim: claim.id.clone(),
                    signal: bad.to_string(),
                });
            }
            for check in &claim.checks {
                if check.kinds() != 1 {
                    return Err(ClaimsError::CheckKinds {
                        path: path.to_path_buf(),
                        claim: claim.id.clone(),
                        criterion: check.criterion.clone(),
                    });
                }
            }
        }
        Ok(file)
    }

    /// `(scenario, signal)` pairs whose full series the checks and plots need.
    pub fn needed_series(&self) -> BTreeSet<(String, String)> {
        let mut needed = BTreeSet::new();
        for claim in &self.claims {
            if let Some(plot) = &claim.plot {
                for s in &plot.scenarios {
                    needed.insert((s.clone(), plot.signal.clone()));
                }
            }
            for check in &claim.checks {
                if let Some(r) = &check.replay {
                    // The replay plot overlays z of the run and of the replay.
                    needed.insert((r.scenario.clone(), "pose.z".to_string()));
                }
                for s in check.scenarios() {
                    if let Some(signal) = check.signal_name() {
                        needed.insert((s.to_string(), signal.to_string()));
                    }
                }
            }
        }
        needed
    }

    /// Every signal [`gather`] reads of `scenario` besides `t` (the replay it calls states its
    /// own: [`stewart_exec::replay::signals_read`]).
    pub fn signals_read(&self, scenario: &str) -> Vec<SignalId> {
        self.needed_series()
            .into_iter()
            .filter(|(s, _)| s == scenario)
            .map(|(_, signal)| SignalId::parse(&signal).expect("checked when loading"))
            .collect()
    }

    /// Scenarios whose recorded voltages are replayed open loop.
    pub fn replayed_scenarios(&self) -> BTreeSet<String> {
        self.claims
            .iter()
            .flat_map(|c| c.checks.iter())
            .filter_map(|c| c.replay.as_ref().map(|r| r.scenario.clone()))
            .collect()
    }
}

impl CheckSpec {
    fn kinds(&self) -> usize {
        [
            self.monotonic.is_some(),
            self.change.is_some(),
            self.difference.is_some(),
            self.terminal_rate.is_some(),
            self.replay.is_some(),
        ]
        .iter()
        .filter(|b| **b)
        .count()
    }

    fn signal_name(&self) -> Option<&str> {
        self.monotonic
            .as_ref()
            .map(|c| c.signal.as_str())
            .or(self.change.as_ref().map(|c| c.signal.as_str()))
            .or(self.difference.as_ref().map(|c| c.signal.as_str()))
            .or(self.terminal_rate.as_ref().map(|c| c.signal.as_str()))
    }

    fn scenarios(&self) -> Vec<&str> {
        let mut out = vec![];
        if let Some(c) = &self.monotonic {
            out.push(c.scenario.as_str());
        }
        if let Some(c) = &self.change {
            out.push(c.scenario.as_str());
        }
        if let Some(c) = &self.difference {
            out.extend([c.a.as_str(), c.b.as_str()]);
        }
        if let Some(c) = &self.terminal_rate {
            out.push(c.scenario.as_str());
        }
        if let Some(c) = &self.replay {
            out.push(c.scenario.as_str());
        }
        out
    }
}

/// Takes what the claims need from one scenario's recording.
pub fn gather(
    claims: &ClaimsFile,
    data: &mut ClaimData,
    scenario: &str,
    target: &str,
    trace: &Trace,
    replay: impl FnOnce() -> Result<ReplayDifference, ReplayError>,
) {
    for (s, signal) in claims.needed_series() {
        if s == scenario {
            let id = SignalId::parse(&signal).expect("checked when loading");
            data.series.insert((s, signal), trace.series(id).collect());
        }
    }
    data.targets
        .insert(scenario.to_string(), target.to_string());
    if claims.replayed_scenarios().contains(scenario) {
        data.replays.insert(scenario.to_string(), replay());
    }
}

/// A value with its unit; lengths in mm and speeds in mm/s, which read better at this scale.
fn quantity(value: f64, unit: &str) -> String {
    match unit {
        "m" => format!("{} mm", sig4(value * 1e3)),
        "m/s" => format!("{} mm/s", sig4(value * 1e3)),
        "" => sig4(value),
        _ => format!("{} {unit}", sig4(value)),
    }
}

fn rate_unit(signal: &str) -> String {
    let unit = SignalId::parse(signal).map_or("", |s| s.unit());
    format!("{unit}/s")
}

fn range_text(min: Option<f64>, max: Option<f64>, unit: &str) -> String {
    match (min, max) {
        (Some(lo), Some(hi)) => format!("in [{}, {}]", quantity(lo, unit), quantity(hi, unit)),
        (Some(lo), None) => format!("≥ {}", quantity(lo, unit)),
        (None, Some(hi)) => format!("≤ {}", quantity(hi, unit)),
        (None, None) => "any".to_string(),
    }
}

fn within(value: f64, min: Option<f64>, max: Option<f64>) -> bool {
    min.is_none_or(|m| value >= m) && max.is_none_or(|m| value <= m)
}

/// Least-squares slope of `points`.
fn slope(points: &[(f64, f64)]) -> Option<f64> {
    let n = points.len() as f64;
    if points.len() < 2 {
        return None;
    }
    let (st, sy) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), (t, y)| (a + t, b + y));
    let (mt, my) = (st / n, sy / n);
    let (num, den) = points.iter().fold((0.0, 0.0), |(num, den), (t, y)| {
        (num + (t - mt) * (y - my), den + (t - mt) * (t - mt))
    });
    (den > 0.0).then(|| num / den)
}

/// Linear interpolation of `series` at `t` (clamped to its ends).
fn interpolate(series: &[(f64, f64)], t: f64) -> Option<f64> {
    let i = series.partition_point(|p| p.0 < t);
    match (i.checked_sub(1).and_then(|j| series.get(j)), series.get(i)) {
        (Some(a), Some(b)) if b.0 > a.0 => Some(a.1 + (b.1 - a.1) * (t - a.0) / (b.0 - a.0)),
        (_, Some(b)) => Some(b.1),
        (Some(a), None) => Some(a.1),
        (None, None) => None,
    }
}

/// `(t, a − b)` at the samples of `a` inside the time span of `b`.
pub fn difference(a: &[(f64, f64)], b: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let end = b.last().map_or(f64::NEG_INFINITY, |p| p.0);
    a.iter()
        .filter(|p| p.0 <= end + 1e-12)
        .filter_map(|&(t, y)| interpolate(b, t).map(|r| (t, y - r)))
        .collect()
}

fn evaluate_check(check: &CheckSpec, data: &ClaimData) -> CheckOutcome {
    let series = |s: &str, signal: &str| data.series.get(&(s.to_string(), signal.to_string()));
    let outcome = |measured: String, verdict| CheckOutcome {
        criterion: check.criterion.clone(),
        measured,
        verdict,
    };
    let not_run = |scenarios: &[&str]| {
        outcome(
            format!(
                "not run: needs scenario {} in this batch",
                scenarios.join(" and ")
            ),
            ClaimVerdict::NotRun,
        )
    };
    let holds = |ok: bool| {
        if ok {
            ClaimVerdict::Holds
        } else {
            ClaimVerdict::DoesNotHold
        }
    };
    if let Some(c) = &check.monotonic {
        let Some(points) = series(&c.scenario, &c.signal) else {
            return not_run(&[&c.scenario]);
        };
        let unit = SignalId::parse(&c.signal).map_or("", |s| s.unit());
        let sign = match c.direction {
            Direction::Increasing => 1.0,
            Direction::Decreasing => -1.0,
        };
        let window: Vec<_> = points.iter().filter(|p| p.0 >= c.from_s - 1e-12).collect();
        // The largest step against the direction, and where.
        let worst = window
            .windows(2)
            .map(|w| (sign * (w[0].1 - w[1].1), w[1].0))
            .fold(
                (f64::NEG_INFINITY, 0.0),
                |a, b| if b.0 > a.0 { b } else { a },
            );
        let first = window.first().map_or(0.0, |p| p.1);
        let last = window.last().map_or(0.0, |p| p.1);
        let against = worst.0.max(0.0);
        return outcome(
            format!(
                "{}: {} from {} to {} over [{}, {}] s; largest step against the direction {}{}",
                c.scenario,
                c.signal,
                quantity(first, unit),
                quantity(last, unit),
                sig4(c.from_s),
                sig4(window.last().map_or(0.0, |p| p.0)),
                quantity(against, unit),
                if against > c.tolerance {
                    format!(" at t = {} s", sig4(worst.1))
                } else {
                    String::new()
                }
            ),
            holds(against <= c.tolerance && window.len() >= 2),
        );
    }
    if let Some(c) = &check.change {
        let Some(points) = series(&c.scenario, &c.signal) else {
            return not_run(&[&c.scenario]);
        };
        let unit = SignalId::parse(&c.signal).map_or("", |s| s.unit());
        let change = points.last().map_or(0.0, |p| p.1) - points.first().map_or(0.0, |p| p.1);
        return outcome(
            format!(
                "{}: {} changed by {} (expected {})",
                c.scenario,
                c.signal,
                quantity(change, unit),
                range_text(c.min, c.max, unit)
            ),
            holds(within(change, c.min, c.max)),
        );
    }
    if let Some(c) = &check.difference {
        let (Some(a), Some(b)) = (series(&c.a, &c.signal), series(&c.b, &c.signal)) else {
            return not_run(&[&c.a, &c.b]);
        };
        let unit = SignalId::parse(&c.signal).map_or("", |s| s.unit());
        let delta = difference(a, b);
        let (max, at) = delta.iter().fold((0.0f64, 0.0), |m, p| {
            if p.1.abs() > m.0 {
                (p.1.abs(), p.0)
            } else {
                m
            }
        });
        let rms = (delta.iter().map(|p| p.1 * p.1).sum::<f64>() / delta.len().max(1) as f64).sqrt();
        let span = delta.last().map_or(0.0, |p| p.0) - delta.first().map_or(0.0, |p| p.0);
        return outcome(
            format!(
                "{} − {}: max |Δ{}| = {} at t = {} s, RMS Δ = {} over {} s ({} samples; limit {})",
                c.a,
                c.b,
                c.signal,
                quantity(max, unit),
                sig4(at),
                quantity(rms, unit),
                sig4(span),
                delta.len(),
                quantity(c.max_abs, unit)
            ),
            holds(!delta.is_empty() && max <= c.max_abs),
        );
    }
    if let Some(c) = &check.terminal_rate {
        let Some(points) = series(&c.scenario, &c.signal) else {
            return not_run(&[&c.scenario]);
        };
        let unit = rate_unit(&c.signal);
        let end = points.last().map_or(0.0, |p| p.0);
        let start = points.first().map_or(0.0, |p| p.0);
        let from = end - c.last_fraction.clamp(0.0, 1.0) * (end - start);
        let tail: Vec<(f64, f64)> = points.iter().copied().filter(|p| p.0 >= from).collect();
        return match slope(&tail) {
            Some(rate) => outcome(
                format!(
                    "{}: d{}/dt = {} (least-squares slope over [{}, {}] s; expected {})",
                    c.scenario,
                    c.signal,
                    quantity(rate, &unit),
                    sig4(from),
                    sig4(end),
                    range_text(c.min, c.max, &unit)
                ),
                holds(within(rate, c.min, c.max)),
            ),
            None => outcome(
                format!("{}: too few samples for a slope", c.scenario),
                ClaimVerdict::DoesNotHold,
            ),
        };
    }
    if let Some(c) = &check.replay {
        let Some(result) = data.replays.get(&c.scenario) else {
            return not_run(&[&c.scenario]);
        };
        let target = data.targets.get(&c.scenario).map_or("?", String::as_str);
        return match result {
            Ok(d) => outcome(
                format!(
                    "{} on target `{target}`: max |Δ position| = {} m (at t = {} s), max |Δ angle| = {} rad over {} samples (limits {} m, {} rad)",
                    c.scenario,
                    sig4(d.max_abs_position_m),
                    sig4(d.at_t_s),
                    sig4(d.max_abs_angle_rad),
                    d.compared_samples,
                    sig4(c.max_abs_position_m),
                    sig4(c.max_abs_angle_rad)
                ),
                holds(
                    d.compared_samples > 1
                        && d.max_abs_position_m <= c.max_abs_position_m
                        && d.max_abs_angle_rad <= c.max_abs_angle_rad,
                ),
            ),
            Err(e) => outcome(
                format!("{} on target `{target}`: {e}", c.scenario),
                ClaimVerdict::DoesNotHold,
            ),
        };
    }
    outcome("no measurement".to_string(), ClaimVerdict::NotRun)
}

/// Checks every claim on the gathered data. `batch_target` is the target of this batch.
pub fn evaluate(claims: &ClaimsFile, data: &ClaimData, batch_target: &str) -> Vec<ClaimOutcome> {
    claims
        .claims
        .iter()
        .map(|claim| {
            let checks: Vec<CheckOutcome> = claim
                .checks
                .iter()
                .map(|c| evaluate_check(c, data))
                .collect();
            let measured = ClaimVerdict::all(checks.iter().map(|c| c.verdict));
            // Which target the claim's scenarios ran on, from their recordings.
            let recorded_target = claim
                .checks
                .iter()
                .flat_map(|c| c.scenarios())
                .find_map(|s| data.targets.get(s))
                .map_or(batch_target, String::as_str);
            let family = target_kind(recorded_target);
            let on_a_listed_target = claim.targets.iter().any(|t| t == family);
            let verdict = if measured == ClaimVerdict::Holds
                && !claim.targets.is_empty()
                && !on_a_listed_target
            {
                ClaimVerdict::NotCheckedOnTarget
            } else {
                measured
            };
            let targets = claim
                .targets
                .iter()
                .map(|t| {
                    let v = if t == family {
                        verdict
                    } else {
                        ClaimVerdict::NotRun
                    };
                    (t.clone(), v)
                })
                .collect();
            ClaimOutcome {
                id: claim.id.clone(),
                title: claim.title.clone(),
                paper: claim.paper.trim().to_string(),
                checks,
                verdict,
                targets,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slope_of_a_line_and_difference_of_shifted_lines() {
        let line: Vec<(f64, f64)> = (0..=10)
            .map(|k| (k as f64 * 0.1, 2.0 - 0.5 * k as f64 * 0.1))
            .collect();
        assert!((slope(&line).unwrap() + 0.5).abs() < 1e-12);
        let shifted: Vec<(f64, f64)> = line.iter().map(|(t, y)| (*t, y + 0.001)).collect();
        let d = difference(&shifted, &line);
        assert_eq!(d.len(), line.len());
        assert!(d.iter().all(|p| (p.1 - 0.001).abs() < 1e-12));
    }

    #[test]
    fn gathering_reads_only_the_signals_the_claims_state() {
        let claims: ClaimsFile = serde_saphyr::from_str(concat!(
            "claims:\n  - id: all\n    title: t\n    paper: p\n",
            "    plot: {signal: error.roll, scenarios: [a, b], difference: true}\n    checks:\n",
            "      - {criterion: m, monotonic: {scenario: a, signal: current.2, direction: increasing}}\n",
            "      - {criterion: c, change: {scenario: b, signal: leg_length.4}}\n",
            "      - {criterion: d, difference: {a: a, b: b, signal: pose.x, max_abs: 1.0}}\n",
            "      - {criterion: r, terminal_rate: {scenario: a, signal: voltage.3, last_fraction: 0.5}}\n",
            "      - {criterion: h, replay: {scenario: b, max_abs_position_m: 1.0, max_abs_angle_rad: 1.0}}\n",
        ))
        .unwrap();
        let mut data = ClaimData::default();
        for scenario in ["a", "b", "c"] {
            // Only what the claims state is kept: reading anything else panics.
            let mut trace = Trace::keeping(50, claims.signals_read(scenario));
            for k in 0..50 {
                trace.push(&std::array::from_fn(|c| k as f64 * (c + 1) as f64));
            }
            gather(&claims, &mut data, scenario, "sim", &trace, || {
                Err(ReplayError::Plant(
                    stewart_model::ModelError::InvalidPlantStep { plant_step_s: 0.0 },
                ))
            });
        }
        let mut gathered: Vec<(&str, &str)> = data
            .series
            .keys()
            .map(|(s, signal)| (s.as_str(), signal.as_str()))
            .collect();
        gathered.sort_unstable();
        assert_eq!(
            gathered,
            [
                ("a", "current.2"),
                ("a", "error.roll"),
                ("a", "pose.x"),
                ("a", "voltage.3"),
                ("b", "error.roll"),
                ("b", "leg_length.4"),
                ("b", "pose.x"),
                ("b", "pose.z")
            ]
        );
        assert!(data.series.values().all(|s| s.len() == 50));
        assert_eq!(data.replays.keys().collect::<Vec<_>>(), ["b"]);
        assert!(claims.signals_read("c").is_empty());
        let outcome = evaluate(&claims, &data, "sim");
        assert_eq!(outcome[0].checks.len(), 5);
    }

    /// A claim about the controller target holds only where it ran on one: on `sim` it reads
    /// "not checked on a controller target" though every measurement holds.
    #[test]
    fn a_target_claim_run_on_sim_is_not_checked() {
        let claims: ClaimsFile = serde_saphyr::from_str(
            "claims:\n  - id: hil\n    title: t\n    paper: p\n    targets: [qemu, serial]\n    checks:\n      - criterion: rises\n        change: {scenario: s, signal: pose.z, min: 0.001}\n",
        )
        .unwrap();
        let mut data = ClaimData::default();
        data.series.insert(
            ("s".into(), "pose.z".into()),
            vec![(0.0, 0.25), (1.0, 0.252)],
        );
        data.targets.insert("s".into(), "sim".into());
        let outcome = &evaluate(&claims, &data, "sim")[0];
        assert_eq!(outcome.checks[0].verdict, ClaimVerdict::Holds);
        assert_eq!(outcome.verdict, ClaimVerdict::NotCheckedOnTarget);
        assert_eq!(
            outcome.verdict.label(),
            "not checked on a controller target"
        );
        assert_eq!(
            outcome.targets,
            [
                ("qemu".to_string(), ClaimVerdict::NotRun),
                ("serial".to_string(), ClaimVerdict::NotRun)
            ]
        );
        data.targets
            .insert("s".into(), "serial:/dev/ttyACM0".into());
        let outcome = &evaluate(&claims, &data, "serial:/dev/ttyACM0")[0];
        assert_eq!(outcome.verdict, ClaimVerdict::Holds);
        assert_eq!(
            outcome.targets[1],
            ("serial".to_string(), ClaimVerdict::Holds)
        );
    }

    #[test]
    fn a_check_on_a_missing_scenario_is_not_run() {
        let claims: ClaimsFile = serde_saphyr::from_str(
            "claims:\n  - id: f\n    title: t\n    paper: p\n    checks:\n      - criterion: rises\n        change: {scenario: s, signal: pose.z, min: 0.001}\n",
        )
        .unwrap();
        let outcome = evaluate(&claims, &ClaimData::default(), "sim");
        assert_eq!(outcome[0].verdict, ClaimVerdict::NotRun);
        let mut data = ClaimData::default();
        data.series.insert(
            ("s".into(), "pose.z".into()),
            vec![(0.0, 0.25), (1.0, 0.2505)],
        );
        let outcome = evaluate(&claims, &data, "sim");
        assert_eq!(outcome[0].verdict, ClaimVerdict::DoesNotHold, "{outcome:?}");
        data.series.insert(
            ("s".into(), "pose.z".into()),
            vec![(0.0, 0.25), (1.0, 0.252)],
        );
        assert_eq!(
            evaluate(&claims, &data, "sim")[0].verdict,
            ClaimVerdict::Holds
        );
    }
}

/// The kind of a target (`sim`, `qemu`, `serial`) without its argument, for file names.
pub fn target_kind(target: &str) -> &str {
    target.split(':').next().unwrap_or(target)
}

#[cfg(test)]
mod target_kind_tests {
    #[test]
    fn a_serial_port_path_never_reaches_a_file_name() {
        assert_eq!(super::target_kind("serial:/dev/ttyACM0"), "serial");
        assert_eq!(super::target_kind("qemu"), "qemu");
    }
}
