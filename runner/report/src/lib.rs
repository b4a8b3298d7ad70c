//! Results of a batch: the per-scenario verdict, `summary.json` and the stdout table here;
//! `junit.xml`, `report.md`, `report.html`, the SVG plots, the paper comparison and the
//! regression baseline in the submodules. Nothing here depends on wall time or scheduling
//! order, so the same inputs give byte-identical files.

#[macro_use]
extern crate stewart_scenario;

pub mod baseline;
pub mod batch;
pub mod batch_output;
pub mod figures;
pub mod html;
pub mod junit;
pub mod law_comparison;
pub mod markdown;
pub mod paper;
pub mod replay;
pub mod svg_plot;
pub mod sweep_aggregate;
pub mod trace_compare;

use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
pub use stewart_exec::run_report::{ScenarioReport, Verdict};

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
    sweeps: Vec<crate::sweep_aggregate::SweepAggregate>,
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
        git_revision: stewart_scenario::build_info::GIT_REVISION,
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
