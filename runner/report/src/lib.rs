//! The files and the stdout table of a batch, rendered from its runs' reports: the stdout
//! table here; `summary.json`, `junit.xml`, `report.md`, `report.html`, the SVG plots, the paper
//! comparison and the regression baseline in the submodules. Nothing here depends on wall time or scheduling
//! order, so the same inputs give byte-identical files.

#[macro_use]
extern crate stewart_scenario;

pub mod batch;
pub mod batch_output;
pub mod batch_report;
pub mod error;
pub mod figures;
pub mod html;
pub mod junit;
pub mod law_comparison;
pub mod markdown;
pub mod paper;
pub mod reference_traces;
pub mod summary;
pub mod svg_plot;
pub mod sweep_aggregate;
#[cfg(test)]
mod test_fixture;

use std::fmt::Write as _;
pub use stewart_exec::run_report::{ScenarioReport, Verdict};
pub use summary::summary_json;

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
