//! Results of a batch: the per-scenario verdict, `summary.json` and the stdout table here;
//! `junit.xml`, `report.md`, `report.html`, the SVG plots, the paper comparison and the
//! regression baseline in the submodules. Nothing here depends on wall time or scheduling
//! order, so the same inputs give byte-identical files.

pub mod baseline;
pub mod batch;
pub mod figures;
pub mod html;
pub mod junit;
pub mod law_comparison;
pub mod markdown;
pub mod paper;
pub mod readback;
pub mod replay;
pub mod svg_plot;
pub mod trace_compare;

use crate::bounds::BoundOutcome;
use crate::metrics::Metrics;
use crate::scenario::schema::Expectation;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// The verdict of one scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Expected to pass and every bound held.
    Pass,
    /// Expected to pass and a bound was violated.
    Fail,
    /// Marked `expect: fail` and a bound was violated, as intended (counts as passed).
    ExpectedFail,
    /// Marked `expect: fail` but every bound held (counts as failed).
    UnexpectedPass,
    /// The scenario could not be run: bad input, a target error or an internal error.
    Error,
}

impl Verdict {
    /// From the expectation and whether every bound held.
    pub fn judge(expect: Expectation, all_bounds_held: bool) -> Verdict {
        match (expect, all_bounds_held) {
            (Expectation::Pass, true) => Verdict::Pass,
            (Expectation::Pass, false) => Verdict::Fail,
            (Expectation::Fail, false) => Verdict::ExpectedFail,
            (Expectation::Fail, true) => Verdict::UnexpectedPass,
        }
    }

    /// Whether the verdict counts as passed for the exit code.
    pub fn is_success(self) -> bool {
        matches!(self, Verdict::Pass | Verdict::ExpectedFail)
    }

    pub fn label(self) -> &'static str {
        match self {
            Verdict::Pass => "pass",
            Verdict::Fail => "FAIL",
            Verdict::ExpectedFail => "expected fail",
            Verdict::UnexpectedPass => "UNEXPECTED PASS",
            Verdict::Error => "ERROR",
        }
    }
}

/// Everything known about one scenario's run (read back from summary.json by
/// `stewart-run merge`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ScenarioReport {
    pub name: String,
    /// The scenario file as given on the command line.
    pub file: String,
    pub description: String,
    pub expect: Expectation,
    pub verdict: Verdict,
    /// Why the run could not be completed (verdict `error`).
    pub error: Option<String>,
    pub target: String,
    pub integrator: String,
    pub plant_step_s: f64,
    pub controller_period_s: f64,
    pub duration_s: f64,
    /// Simulated time actually reached (less than `duration_s` if the plant diverged).
    pub simulated_s: f64,
    pub samples: usize,
    pub bounds: Vec<BoundOutcome>,
    pub metrics: Option<Metrics>,
    /// The sweep this run is a variant of, and its values.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub variant: Option<crate::sweep::VariantInfo>,
    /// The `compare:` task of the scenario and its law (`law_comparison`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub compare: Option<law_comparison::ComparedLaw>,
    /// Faults injected during the run (scenarios with `faults:`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub faults: Option<crate::fault::FaultCounts>,
    /// Link timing: latency and compute-time distributions, retransmissions, misses, the
    /// wire-limited and achieved loop rates (zeros, and no baud or rates, for `sim`).
    pub timing: Option<crate::target::timing::TimingSummary>,
    /// Wall-clock time of the run: printed on stdout, never written to files.
    #[serde(skip)]
    pub wall_time_s: f64,
}

impl ScenarioReport {
    /// Simulated seconds per wall-clock second.
    pub fn real_time_factor(&self) -> f64 {
        if self.wall_time_s > 0.0 {
            self.simulated_s / self.wall_time_s
        } else {
            f64::INFINITY
        }
    }
}

#[derive(Debug, Serialize)]
struct Totals {
    scenarios: usize,
    passed: usize,
    failed: usize,
    errors: usize,
}

/// A paper claim's verdict in `summary.json`.
#[derive(Debug, Serialize)]
struct ClaimSummary<'a> {
    id: &'a str,
    verdict: paper::ClaimVerdict,
    targets: BTreeMap<&'a str, paper::ClaimVerdict>,
}

#[derive(Debug, Serialize)]
struct Summary<'a> {
    tool: &'static str,
    tool_version: &'static str,
    git_revision: &'static str,
    totals: Totals,
    scenarios: &'a [ScenarioReport],
    #[serde(skip_serializing_if = "Vec::is_empty")]
    sweeps: Vec<crate::sweep::aggregate::SweepAggregate>,
    /// Per `compare:` task, the laws' table (`law_comparison`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    law_comparison: Vec<law_comparison::TaskComparison>,
    /// The comparison with `--baseline` (absent without one).
    #[serde(skip_serializing_if = "Option::is_none")]
    baseline: Option<&'a baseline::BaselineComparison>,
    /// The paper claims' verdicts (absent without a claims file).
    #[serde(skip_serializing_if = "Option::is_none")]
    paper: Option<Vec<ClaimSummary<'a>>>,
}

/// `summary.json`: totals and every scenario's verdict, bounds and metrics, plus the baseline
/// comparison and the paper claims' verdicts when there are any.
pub fn summary_json(
    reports: &[ScenarioReport],
    baseline: Option<&baseline::BaselineComparison>,
    claims: Option<&[paper::ClaimOutcome]>,
) -> String {
    let summary = Summary {
        tool: "stewart-run",
        tool_version: env!("CARGO_PKG_VERSION"),
        git_revision: env!("STEWART_GIT_REVISION"),
        totals: Totals {
            scenarios: reports.len(),
            passed: reports.iter().filter(|r| r.verdict.is_success()).count(),
            failed: reports
                .iter()
                .filter(|r| matches!(r.verdict, Verdict::Fail | Verdict::UnexpectedPass))
                .count(),
            errors: reports
                .iter()
                .filter(|r| r.verdict == Verdict::Error)
                .count(),
        },
        scenarios: reports,
        sweeps: crate::batch_output::sweeps_of(reports),
        law_comparison: law_comparison::of_reports(reports),
        baseline,
        paper: claims.map(|claims| {
            claims
                .iter()
                .map(|c| ClaimSummary {
                    id: &c.id,
                    verdict: c.verdict,
                    targets: c.targets.iter().map(|(t, v)| (t.as_str(), *v)).collect(),
                })
                .collect()
        }),
    };
    let mut text = serde_json::to_string_pretty(&summary).expect("summary is plain data");
    text.push('\n');
    text
}

/// The closing table on stdout: verdict, simulated time, wall time and real-time factor.
pub fn verdict_table(reports: &[ScenarioReport]) -> String {
    let width = reports
        .iter()
        .map(|r| r.name.len())
        .max()
        .unwrap_or(8)
        .max(8);
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:<width$}  {:<15}  {:>9}  {:>9}  {:>10}",
        "scenario", "verdict", "sim [s]", "wall [s]", "real-time×"
    );
    for r in reports {
        let _ = writeln!(
            out,
            "{:<width$}  {:<15}  {:>9.3}  {:>9.3}  {:>10.0}",
            r.name,
            r.verdict.label(),
            r.simulated_s,
            r.wall_time_s,
            r.real_time_factor()
        );
        match r.verdict {
            Verdict::Fail => {
                for b in r.bounds.iter().filter(|b| !b.pass) {
                    let _ = writeln!(out, "    ✗ {}", b.message);
                }
            }
            Verdict::UnexpectedPass => {
                let _ = writeln!(out, "    ✗ marked `expect: fail` but every bound held");
            }
            Verdict::Error => {
                for line in r.error.as_deref().unwrap_or("").lines() {
                    let _ = writeln!(out, "    {line}");
                }
            }
            Verdict::Pass | Verdict::ExpectedFail => {}
        }
    }
    let passed = reports.iter().filter(|r| r.verdict.is_success()).count();
    let errors = reports
        .iter()
        .filter(|r| r.verdict == Verdict::Error)
        .count();
    let simulated: f64 = reports.iter().map(|r| r.simulated_s).sum();
    let wall: f64 = reports.iter().map(|r| r.wall_time_s).sum();
    let _ = writeln!(
        out,
        "{}",
        totals_line(reports.len(), passed, errors, simulated, wall)
    );
    out
}

/// The batch's last line on stdout: counts, simulated and run time, real-time factor; a batch
/// of no runs (an empty shard) says so instead of "-0.000 s … inf×".
pub fn totals_line(
    runs: usize,
    passed: usize,
    errors: usize,
    simulated_s: f64,
    wall_s: f64,
) -> String {
    if runs == 0 {
        return "no runs in this batch (an empty shard?): nothing simulated".to_string();
    }
    let factor = if wall_s > 0.0 {
        format!("{:.0}×", simulated_s / wall_s)
    } else {
        "not measured".to_string()
    };
    format!(
        "{passed} passed, {} failed ({errors} errors); simulated {simulated_s:.3} s in {wall_s:.3} s of run time (real-time factor {factor})",
        runs - passed
    )
}
