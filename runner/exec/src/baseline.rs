//! The regression baseline `reports/baseline.json`: per scenario the summary metrics of a
//! reference run (flattened to `name.component` keys, e.g. `final_pose.z`, `peak_current_a`) and
//! optional reference traces, with absolute and relative tolerances.
//!
//! A metric passes when `|actual − baseline| ≤ abs + rel·|baseline|`. Tolerances are looked up
//! most specific first: the scenario's `tolerances` (exact name, then `group.*`), the file's
//! `tolerances.metrics` (exact, then `group.*`), then `tolerances.default`. A `null` metric
//! (e.g. a settling time that was never reached) only matches `null`.
//!
//! Findings: drift, or a metric of the baseline missing in the run, is a failure; a scenario
//! or metric new in the run is a warning; a baseline scenario not run in this batch is a note
//! (a failure when its scenario file no longer exists: remove it with `--update-baseline`).
//! `--update-baseline` rewrites the file (sorted keys, fixed float format) keeping tolerances,
//! trace specifications and scenarios that were not run.

use crate::metrics::Metrics;
use crate::run_report::ScenarioReport;
use crate::trace_compare::{self, TraceDeviation};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use stewart_scenario::format::sig4;
use stewart_scenario::signals::{SignalId, Trace, LEG_NUMBERS, POSE_AXES};

/// `abs + rel·|baseline|` is the allowed |actual − baseline|.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tolerance {
    pub abs: f64,
    pub rel: f64,
}

impl Tolerance {
    pub fn allowed(&self, baseline: f64) -> f64 {
        self.abs + self.rel * baseline.abs()
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tolerances {
    pub default: Tolerance,
    /// Per metric name or `group.*` pattern.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub metrics: BTreeMap<String, Tolerance>,
}

/// A whole-signal comparison against a stored CSV (see [`trace_compare`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TraceSpec {
    /// CSV path relative to the baseline file.
    pub file: String,
    pub max_lag_s: f64,
    /// A signal name, e.g. `pose.z`.
    pub signal: String,
    /// Allowed max |run − reference|, in the signal's unit.
    pub tolerance: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaselineScenario {
    /// The scenario file relative to the baseline file.
    pub file: String,
    pub metrics: BTreeMap<String, Option<f64>>,
    /// The target the baseline was recorded on.
    pub target: String,
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub tolerances: BTreeMap<String, Tolerance>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub traces: Vec<TraceSpec>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaselineFile {
    /// Free text for readers of the file.
    #[serde(default)]
    pub about: String,
    pub scenarios: BTreeMap<String, BaselineScenario>,
    pub tolerances: Tolerances,
}

impl Default for BaselineFile {
    fn default() -> Self {
        BaselineFile {
            about: "stewart-run regression baseline: per scenario the summary metrics of a reference run; \
                    a metric passes when |actual - baseline| <= abs + rel*|baseline|. Rewrite with \
                    `stewart-run scenarios/*.yaml --baseline reports/baseline.json --update-baseline`."
                .to_string(),
            scenarios: BTreeMap::new(),
            tolerances: Tolerances {
                default: Tolerance {
                    abs: 1e-9,
                    rel: 1e-6,
                },
                metrics: BTreeMap::new(),
            },
        }
    }
}

/// How much a finding matters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Severity {
    Failure,
    Warning,
    Note,
}

/// What a finding is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FindingKind {
    /// A metric moved beyond its tolerance (failure).
    Drift,
    /// A baseline metric the run does not have (failure).
    MissingMetric,
    /// A baseline scenario whose file is gone (failure).
    ScenarioGone,
    /// A metric the baseline does not have (warning).
    NewMetric,
    /// A scenario the baseline does not have (warning).
    NewScenario,
    /// The baseline was recorded on another target (warning).
    TargetMismatch,
    /// A baseline scenario not selected in this batch (note).
    NotRun,
}

impl FindingKind {
    pub fn severity(self) -> Severity {
        match self {
            FindingKind::Drift | FindingKind::MissingMetric | FindingKind::ScenarioGone => {
                Severity::Failure
            }
            FindingKind::NewMetric | FindingKind::NewScenario | FindingKind::TargetMismatch => {
                Severity::Warning
            }
            FindingKind::NotRun => Severity::Note,
        }
    }
}

/// One result of comparing a run with the baseline that is not a plain pass.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Finding {
    pub kind: FindingKind,
    pub severity: Severity,
    pub scenario: String,
    /// The metric or `trace:<signal>`; empty for scenario-level findings.
    pub metric: String,
    pub baseline: Option<f64>,
    pub actual: Option<f64>,
    /// The allowed |actual − baseline|.
    pub allowed: Option<f64>,
    pub message: String,
}

/// One trace comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TraceCheck {
    pub scenario: String,
    pub signal: String,
    pub file: String,
    pub tolerance: f64,
    pub max_lag_s: f64,
    pub deviation: Option<TraceDeviation>,
    pub pass: bool,
    /// The measurement alone (max deviation, where, lag).
    pub detail: String,
    /// `<scenario>: trace <signal> vs <file>: <detail>`.
    pub message: String,
}

/// The comparison of a batch with the baseline.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct BaselineComparison {
    /// The baseline file as given on the command line.
    pub file: String,
    pub compared_metrics: usize,
    pub findings: Vec<Finding>,
    pub traces: Vec<TraceCheck>,
    /// Set when the run rewrote the baseline (`--update-baseline`).
    pub updated: bool,
}

impl BaselineComparison {
    pub fn failures(&self) -> impl Iterator<Item = &Finding> {
        self.findings
            .iter()
            .filter(|f| f.severity == Severity::Failure)
    }

    pub fn failures_of<'a>(&'a self, scenario: &'a str) -> impl Iterator<Item = &'a Finding> {
        self.failures().filter(move |f| f.scenario == scenario)
    }

    pub fn has_failures(&self) -> bool {
        self.failures().next().is_some()
    }

    /// Whether the batch fails on the baseline (exit 1): a failing finding (drift, a missing
    /// metric or trace) or a failed trace check. A rewritten baseline never fails.
    pub fn failed(&self) -> bool {
        !self.updated && (self.has_failures() || self.traces.iter().any(|t| !t.pass))
    }
}

/// The flat metric map of a run: `final_pose.z`, `rms_error_leg_m.3`, `settling_time_s.z`,
/// `peak_current_a`, `energy_in_j`, `simulated_s`.
pub fn flatten(report: &ScenarioReport) -> BTreeMap<String, Option<f64>> {
    let mut out = BTreeMap::new();
    out.insert("simulated_s".to_string(), Some(report.simulated_s));
    let Some(m) = &report.metrics else {
        return out;
    };
    let Metrics {
        final_pose,
        rms_error_pose,
        max_error_pose,
        rms_error_leg_m,
        max_error_leg_m,
        settling_time_s,
        overshoot_percent,
        peak_current_a,
        energy_in_j,
    } = m;
    let mut six = |name: &str, names: &[&str; 6], values: &[f64; 6]| {
        for (component, value) in names.iter().zip(values) {
            out.insert(format!("{name}.{component}"), Some(*value));
        }
    };
    six("final_pose", &POSE_AXES, final_pose);
    six("rms_error_pose", &POSE_AXES, rms_error_pose);
    six("max_error_pose", &POSE_AXES, max_error_pose);
    six("rms_error_leg_m", &LEG_NUMBERS, rms_error_leg_m);
    six("max_error_leg_m", &LEG_NUMBERS, max_error_leg_m);
    for (axis, value) in settling_time_s {
        out.insert(format!("settling_time_s.{axis}"), *value);
    }
    for (axis, value) in overshoot_percent {
        out.insert(format!("overshoot_percent.{axis}"), *value);
    }
    out.insert("peak_current_a".to_string(), Some(*peak_current_a));
    out.insert("energy_in_j".to_string(), Some(*energy_in_j));
    out
}

fn lookup(map: &BTreeMap<String, Tolerance>, metric: &str) -> Option<Tolerance> {
    map.get(metric).copied().or_else(|| {
        let group = metric.split_once('.')?.0;
        map.get(&format!("{group}.*")).copied()
    })
}

/// A baseline file that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum BaselineError {
    #[error("{}: cannot read the baseline: {source}{}", path.display(), stewart_scenario::input_file::help_if_missing(source, "\n  help: create it with --update-baseline"))]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}:{}:{}: error: not a valid baseline file: {source}\n  help: fix the JSON, or regenerate it with --update-baseline", path.display(), source.line(), source.column())]
    Json {
        path: PathBuf,
        source: serde_json::Error,
    },
    #[error("{}: error: `{key}` must have finite abs ≥ 0 and rel ≥ 0, got abs {abs} rel {rel}", path.display())]
    Tolerance {
        path: PathBuf,
        key: String,
        abs: f64,
        rel: f64,
    },
    #[error("{}: error: scenarios.{scenario}.traces: unknown signal `{signal}`; valid signals are {}", path.display(), stewart_scenario::signals::valid_signal_summary())]
    TraceSignal {
        path: PathBuf,
        scenario: String,
        signal: String,
    },
    #[error("{}: error: scenarios.{scenario}.traces ({signal}): tolerance and max_lag_s must be ≥ 0", path.display())]
    TraceTolerance {
        path: PathBuf,
        scenario: String,
        signal: String,
    },
}

impl BaselineFile {
    /// Reads and checks a baseline file; errors name the file, line and what to do.
    pub fn load(path: &Path) -> Result<BaselineFile, BaselineError> {
        let text = stewart_scenario::input_file::read_text(
            path,
            stewart_scenario::input_file::MAX_BASELINE_BYTES,
            "a baseline file",
        )
        .map_err(|source| BaselineError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        let file: BaselineFile =
            serde_json::from_str(&text).map_err(|source| BaselineError::Json {
                path: path.to_path_buf(),
                source,
            })?;
        let all_tolerances =
            std::iter::once(("tolerances.default".to_string(), file.tolerances.default))
                .chain(
                    file.tolerances
                        .metrics
                        .iter()
                        .map(|(k, t)| (format!("tolerances.metrics.{k}"), *t)),
                )
                .chain(file.scenarios.iter().flat_map(|(s, b)| {
                    b.tolerances
                        .iter()
                        .map(move |(k, t)| (format!("scenarios.{s}.tolerances.{k}"), *t))
                }));
        for (key, t) in all_tolerances {
            if !(t.abs >= 0.0 && t.rel >= 0.0 && t.abs.is_finite() && t.rel.is_finite()) {
                return Err(BaselineError::Tolerance {
                    path: path.to_path_buf(),
                    key,
                    abs: t.abs,
                    rel: t.rel,
                });
            }
        }
        for (name, scenario) in &file.scenarios {
            for trace in &scenario.traces {
                if SignalId::parse(&trace.signal).is_none() {
                    return Err(BaselineError::TraceSignal {
                        path: path.to_path_buf(),
                        scenario: name.clone(),
                        signal: trace.signal.clone(),
                    });
                }
                if !(trace.tolerance >= 0.0 && trace.max_lag_s >= 0.0) {
                    return Err(BaselineError::TraceTolerance {
                        path: path.to_path_buf(),
                        scenario: name.clone(),
                        signal: trace.signal.clone(),
                    });
                }
            }
        }
        Ok(file)
    }

    /// The tolerance of `metric` in `scenario`.
    pub fn tolerance(&self, scenario: &str, metric: &str) -> Tolerance {
        self.scenarios
            .get(scenario)
            .and_then(|s| lookup(&s.tolerances, metric))
            .or_else(|| lookup(&self.tolerances.metrics, metric))
            .unwrap_or(self.tolerances.default)
    }

    /// The file's text: sorted keys, two-space indentation, trailing newline.
    pub fn to_json(&self) -> String {
        let mut text = serde_json::to_string_pretty(self).expect("baseline is plain data");
        text.push('\n');
        text
    }
}

/// Compares the metrics of every report with the baseline.
pub fn compare_metrics(
    baseline: &BaselineFile,
    baseline_path: &Path,
    reports: &[ScenarioReport],
) -> (usize, Vec<Finding>) {
    let mut findings = Vec::new();
    let mut compared = 0;
    let finding = |kind: FindingKind, scenario: &str, metric: &str, message: String| Finding {
        kind,
        severity: kind.severity(),
        scenario: scenario.to_string(),
        metric: metric.to_string(),
        baseline: None,
        actual: None,
        allowed: None,
        message,
    };
    for report in reports {
        let actual = flatten(report);
        let Some(expected) = baseline.scenarios.get(&report.name) else {
            findings.push(finding(
                FindingKind::NewScenario,
                &report.name,
                "",
                format!(
                    "{}: new scenario, not in the baseline (add it with --update-baseline)",
                    report.name
                ),
            ));
            continue;
        };
        if expected.target != report.target {
            findings.push(finding(
                FindingKind::TargetMismatch,
                &report.name,
                "",
                format!(
                    "{}: the baseline was recorded on target `{}`, this run is on `{}` (keep one baseline file per target)",
                    report.name, expected.target, report.target
                ),
            ));
        }
        for (metric, baseline_value) in &expected.metrics {
            compared += 1;
            let tolerance = baseline.tolerance(&report.name, metric);
            let Some(actual_value) = actual.get(metric) else {
                findings.push(finding(
                    FindingKind::MissingMetric,
                    &report.name,
                    metric,
                    format!(
                        "{}: metric {metric} is in the baseline ({}) but missing in the run",
                        report.name,
                        show(*baseline_value)
                    ),
                ));
                continue;
            };
            let drift = match (baseline_value, actual_value) {
                (Some(b), Some(a)) => {
                    let allowed = tolerance.allowed(*b);
                    let delta = (a - b).abs();
                    // NaN compares false: a NaN actual is a drift.
                    let within = delta <= allowed;
                    (!within).then(|| {
                        format!(
                            "{}: {metric} drifted: baseline {}, actual {}, |Δ| {} > tolerance {} (abs {} + rel {}·|baseline|)",
                            report.name,
                            show(Some(*b)),
                            show(Some(*a)),
                            sig4(delta),
                            sig4(allowed),
                            sig4(tolerance.abs),
                            sig4(tolerance.rel)
                        )
                    })
                }
                (None, None) => None,
                (b, a) => Some(format!(
                    "{}: {metric} drifted: baseline {}, actual {}, tolerance {} (abs {} + rel {}·|baseline|)",
                    report.name,
                    show(*b),
                    show(*a),
                    b.map_or("—".to_string(), |b| sig4(tolerance.allowed(b))),
                    sig4(tolerance.abs),
                    sig4(tolerance.rel)
                )),
            };
            if let Some(message) = drift {
                findings.push(Finding {
                    kind: FindingKind::Drift,
                    severity: Severity::Failure,
                    scenario: report.name.clone(),
                    metric: metric.clone(),
                    baseline: *baseline_value,
                    actual: *actual_value,
                    allowed: baseline_value.map(|b| tolerance.allowed(b)),
                    message,
                });
            }
        }
        for metric in actual.keys().filter(|m| !expected.metrics.contains_key(*m)) {
            findings.push(finding(
                FindingKind::NewMetric,
                &report.name,
                metric,
                format!(
                    "{}: metric {metric} is new in the run, not in the baseline",
                    report.name
                ),
            ));
        }
    }
    let base_dir = baseline_path.parent().unwrap_or(Path::new("."));
    for (name, expected) in &baseline.scenarios {
        if reports.iter().any(|r| &r.name == name) {
            continue;
        }
        let file = base_dir.join(&expected.file);
        if file.exists() {
            findings.push(finding(
                FindingKind::NotRun,
                name,
                "",
                format!("{name}: in the baseline, not run in this batch"),
            ));
        } else {
            findings.push(finding(
                FindingKind::ScenarioGone,
                name,
                "",
                format!(
                    "{name}: in the baseline but missing in the run, and its file {} is gone (remove it with --update-baseline)",
                    file.display()
                ),
            ));
        }
    }
    findings.sort_by(|a, b| {
        (a.severity, &a.scenario, &a.metric).cmp(&(b.severity, &b.scenario, &b.metric))
    });
    (compared, findings)
}

/// A metric value at full precision (the shortest text that reads back to the same number).
fn show(value: Option<f64>) -> String {
    value.map_or("null".to_string(), |v| format!("{v:?}"))
}

/// Path of a trace CSV given relative to the baseline file.
pub fn trace_path(baseline_path: &Path, spec: &TraceSpec) -> PathBuf {
    baseline_path
        .parent()
        .unwrap_or(Path::new("."))
        .join(&spec.file)
}

/// Every signal [`check_traces`] and [`write_traces`] read of `scenario` besides `t`.
pub fn signals_read(baseline: &BaselineFile, scenario: &str) -> Vec<SignalId> {
    baseline.scenarios.get(scenario).map_or(vec![], |expected| {
        expected
            .traces
            .iter()
            .map(|spec| SignalId::parse(&spec.signal).expect("checked when loading"))
            .collect()
    })
}

/// Compares the scenario's recorded signals with the baseline's reference traces.
pub fn check_traces(
    baseline: &BaselineFile,
    baseline_path: &Path,
    scenario: &str,
    trace: &Trace,
) -> Vec<TraceCheck> {
    each_trace(baseline, scenario, |spec| {
        let signal = SignalId::parse(&spec.signal).expect("checked when loading");
        let run: Vec<(f64, f64)> = trace.series(signal).collect();
        let path = trace_path(baseline_path, spec);
        let (deviation, pass, detail) = match trace_compare::read_csv(&path) {
            Err(e) => (None, false, e.to_string()),
            Ok(reference) => match trace_compare::compare(&run, &reference, spec.max_lag_s) {
                None => (
                    None,
                    false,
                    format!("no sample of the run overlaps {} in time", path.display()),
                ),
                Some(d) => {
                    let pass = d.max_deviation <= spec.tolerance;
                    let text = trace_compare::describe(&d, signal.unit(), spec.tolerance);
                    (Some(d), pass, text)
                }
            },
        };
        TraceOutcome {
            deviation,
            pass,
            detail,
            shown_file: spec.file.clone(),
        }
    })
}

/// The scenario's trace checks as failures when there is no recording to compare (`why`).
pub fn unchecked_traces(
    baseline: &BaselineFile,
    baseline_path: &Path,
    scenario: &str,
    why: &str,
) -> Vec<TraceCheck> {
    each_trace(baseline, scenario, |spec| TraceOutcome {
        deviation: None,
        pass: false,
        detail: format!("not compared: {why}"),
        shown_file: trace_path(baseline_path, spec).display().to_string(),
    })
}

/// What became of one reference trace: its measurement, verdict and detail, and the name its
/// message gives the file.
struct TraceOutcome {
    deviation: Option<TraceDeviation>,
    pass: bool,
    detail: String,
    shown_file: String,
}

/// One [`TraceCheck`] per reference trace the baseline lists for `scenario` (none when it lists
/// no scenario of that name), each from its `outcome`.
fn each_trace(
    baseline: &BaselineFile,
    scenario: &str,
    mut outcome: impl FnMut(&TraceSpec) -> TraceOutcome,
) -> Vec<TraceCheck> {
    let Some(expected) = baseline.scenarios.get(scenario) else {
        return vec![];
    };
    expected
        .traces
        .iter()
        .map(|spec| {
            let TraceOutcome {
                deviation,
                pass,
                detail,
                shown_file,
            } = outcome(spec);
            TraceCheck {
                scenario: scenario.to_string(),
                signal: spec.signal.clone(),
                file: spec.file.clone(),
                tolerance: spec.tolerance,
                max_lag_s: spec.max_lag_s,
                deviation,
                pass,
                message: format!(
                    "{scenario}: trace {} vs {shown_file}: {detail}",
                    spec.signal
                ),
                detail,
            }
        })
        .collect()
}

/// The baseline after this batch: every scenario that ran (without error) gets this run's
/// metrics and target; tolerances, trace specifications and other scenarios are kept.
pub fn updated(
    mut baseline: BaselineFile,
    baseline_path: &Path,
    reports: &[ScenarioReport],
) -> BaselineFile {
    let base_dir = baseline_path.parent().unwrap_or(Path::new("."));
    for report in reports.iter().filter(|r| r.metrics.is_some()) {
        let file = relative_to(Path::new(&report.file), base_dir);
        let entry = baseline
            .scenarios
            .entry(report.name.clone())
            .or_insert_with(|| BaselineScenario {
                file: file.clone(),
                metrics: BTreeMap::new(),
                target: report.target.clone(),
                tolerances: BTreeMap::new(),
                traces: vec![],
            });
        entry.file = file;
        entry.metrics = flatten(report);
        entry.target = report.target.clone();
    }
    // Scenarios whose files are gone are dropped.
    baseline
        .scenarios
        .retain(|_, s| base_dir.join(&s.file).exists());
    baseline
}

/// `path` relative to `base` (both relative to the working directory or both absolute), with
/// `/` separators; falls back to `path` as given.
fn relative_to(path: &Path, base: &Path) -> String {
    let parts = |p: &Path| -> Option<Vec<String>> {
        Some(
            std::path::absolute(p)
                .ok()?
                .components()
                .map(|c| c.as_os_str().to_string_lossy().into_owned())
                .collect(),
        )
    };
    let (Some(p), Some(b)) = (parts(path), parts(base)) else {
        return path.display().to_string();
    };
    let common = p.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let mut out: Vec<String> = vec!["..".to_string(); b.len() - common];
    out.extend(p[common..].iter().cloned());
    out.join("/")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A missing baseline says how to create it; a file too large says only its limit (it
    /// exists: writing it anew is not the answer).
    #[test]
    fn only_a_missing_baseline_is_told_to_create_it() {
        let missing = BaselineFile::load(Path::new("/nonexistent/baseline.json"))
            .unwrap_err()
            .to_string();
        assert!(
            missing.ends_with("help: create it with --update-baseline"),
            "{missing}"
        );
        let sparse =
            std::env::temp_dir().join(format!("stewart-huge-baseline-{}", std::process::id()));
        std::fs::File::create(&sparse)
            .unwrap()
            .set_len(stewart_scenario::input_file::MAX_BASELINE_BYTES + 1)
            .unwrap();
        let too_large = BaselineFile::load(&sparse).unwrap_err().to_string();
        std::fs::remove_file(&sparse).unwrap();
        assert!(too_large.contains("larger than 1024 MiB"), "{too_large}");
        assert!(!too_large.contains("--update-baseline"), "{too_large}");
    }

    #[test]
    fn tolerance_lookup_goes_from_specific_to_default() {
        let mut file = BaselineFile::default();
        file.tolerances.metrics.insert(
            "settling_time_s.*".into(),
            Tolerance {
                abs: 1e-3,
                rel: 0.0,
            },
        );
        file.scenarios.insert(
            "a".into(),
            BaselineScenario {
                file: "a.yaml".into(),
                metrics: BTreeMap::new(),
                target: "sim".into(),
                tolerances: BTreeMap::from([(
                    "settling_time_s.z".into(),
                    Tolerance {
                        abs: 2e-3,
                        rel: 0.0,
                    },
                )]),
                traces: vec![],
            },
        );
        assert_eq!(file.tolerance("a", "settling_time_s.z").abs, 2e-3);
        assert_eq!(file.tolerance("a", "settling_time_s.x").abs, 1e-3);
        assert_eq!(file.tolerance("b", "settling_time_s.z").abs, 1e-3);
        assert_eq!(file.tolerance("b", "energy_in_j"), file.tolerances.default);
        // abs + rel·|baseline|
        assert!((Tolerance { abs: 1.0, rel: 0.1 }.allowed(-20.0) - 3.0).abs() < 1e-12);
    }

    #[test]
    fn trace_checks_read_only_the_signals_they_state() {
        let dir = std::env::temp_dir().join(format!("stewart-baseline-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let spec = |signal: &str| TraceSpec {
            file: format!("traces/{signal}.csv"),
            max_lag_s: 0.0,
            signal: signal.into(),
            tolerance: 1e-12,
        };
        let mut file = BaselineFile::default();
        file.scenarios.insert(
            "a".into(),
            BaselineScenario {
                file: "a.yaml".into(),
                metrics: BTreeMap::new(),
                target: "sim".into(),
                tolerances: BTreeMap::new(),
                traces: vec![spec("force.4"), spec("leg_rate.2")],
            },
        );
        let stated = signals_read(&file, "a");
        assert_eq!(stated.len(), 2);
        assert!(signals_read(&file, "b").is_empty());
        // Only what the checks state is kept: reading anything else panics.
        // Column 0 is t: every column rises with k; `moved` shifts force.4 alone.
        let trace_with = |moved: f64| {
            let force4 = SignalId::parse("force.4").unwrap().column();
            let mut trace = Trace::keeping(40, stated.iter().copied());
            for k in 0..40 {
                trace.push(&std::array::from_fn(|c| {
                    (k * (c + 1)) as f64 * 1e-3 + if c == force4 { moved } else { 0.0 }
                }));
            }
            trace
        };
        let path = dir.join("baseline.json");
        // The references are this run's own signals (as --update-baseline writes them).
        let reference = trace_with(0.0);
        for spec in &file.scenarios["a"].traces {
            let signal = SignalId::parse(&spec.signal).unwrap();
            let series: Vec<(f64, f64)> = reference.series(signal).collect();
            let csv = trace_path(&path, spec);
            std::fs::create_dir_all(csv.parent().unwrap()).unwrap();
            std::fs::write(&csv, trace_compare::csv_text(&spec.signal, &series)).unwrap();
        }
        let checks = check_traces(&file, &path, "a", &trace_with(0.0));
        assert_eq!(checks.len(), 2);
        assert!(checks.iter().all(|c| c.pass), "{checks:?}");
        // Each check compares its own signal: moving force.4 fails that check only.
        let checks = check_traces(&file, &path, "a", &trace_with(1.0));
        let verdicts: Vec<(&str, bool)> =
            checks.iter().map(|c| (c.signal.as_str(), c.pass)).collect();
        assert_eq!(verdicts, [("force.4", false), ("leg_rate.2", true)]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn relative_paths_climb_out_of_the_baseline_folder() {
        assert_eq!(
            relative_to(Path::new("scenarios/fig4.yaml"), Path::new("reports")),
            "../scenarios/fig4.yaml"
        );
    }
}
