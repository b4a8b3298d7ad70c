//! `report.md`: the batch summary table, the law comparison, the paper section, the baseline comparison and, per
//! scenario, its bounds (actual vs expected) and plots (`plots/*.svg`). Deterministic: no wall
//! times, no absolute paths beyond what the command line gave.

use super::batch_report::BatchReport;
use super::{ScenarioReport, Verdict};
use std::fmt::Write as _;
use stewart_exec::baseline::{FindingKind, Severity};
use stewart_exec::paper_claims::ClaimVerdict;
use stewart_scenario::format::sig4;

/// Escapes `|` so text can sit in a table cell, and keeps it on one line.
pub fn cell(text: &str) -> String {
    text.replace('|', "\\|").replace('\n', " ")
}

/// Number of violated bounds.
pub fn failed_bounds(report: &ScenarioReport) -> usize {
    report.bounds.iter().filter(|b| !b.pass).count()
}

/// The `expect:` of the scenario as a word.
pub fn expected_label(report: &ScenarioReport) -> &'static str {
    match report.expect {
        stewart_scenario::scenario::schema::Expectation::Pass => "pass",
        stewart_scenario::scenario::schema::Expectation::Fail => "fail",
    }
}

/// A bound's measured value as the reports show it. `leg_stroke` shows the span of the leg
/// lengths, from its message (its `actual` in summary.json is the margin to the stroke, which
/// next to "within [0.23, 0.35] m" would read as a leg length).
pub fn actual_label(bound: &stewart_scenario::bounds::BoundOutcome) -> String {
    if bound.name == "leg_stroke" {
        let span = bound
            .message
            .strip_prefix("leg lengths span ")
            .and_then(|rest| rest.split_once(" m, expected"));
        if let Some((span, _)) = span {
            return format!("{span} m");
        }
    }
    bound.actual.map_or("—".to_string(), sig4)
}

/// The baseline column of the summary for one scenario.
/// ` · pacing <name>` for a run paced other than lockstep v1 in lockstep (its summary's
/// `timing.pacing`: `realtime`, `pipelined`, `pipelined-lockstep`); empty for the default.
pub fn pacing_label(report: &ScenarioReport) -> String {
    match &report.timing {
        Some(timing) if timing.pacing != "lockstep" => format!(" · pacing {}", timing.pacing),
        _ => String::new(),
    }
}

pub fn baseline_label(batch: &BatchReport, name: &str) -> String {
    let Some(b) = &batch.baseline else {
        return "—".to_string();
    };
    if b.updated {
        return "updated".to_string();
    }
    let metric_failures = b.failures_of(name).count();
    let trace_failures = b
        .traces
        .iter()
        .filter(|t| t.scenario == name && !t.pass)
        .count();
    let known = !b
        .findings
        .iter()
        .any(|f| f.scenario == name && f.kind == FindingKind::NewScenario);
    match (metric_failures + trace_failures, known) {
        (0, true) => "ok".to_string(),
        (0, false) => "new".to_string(),
        (n, _) => format!("{n} drift(s)"),
    }
}

/// Counts for the headline: passed, failed, errors.
pub fn totals(batch: &BatchReport) -> (usize, usize, usize) {
    let passed = batch
        .reports
        .iter()
        .filter(|r| r.verdict.is_success())
        .count();
    let errors = batch
        .reports
        .iter()
        .filter(|r| r.verdict == Verdict::Error)
        .count();
    (passed, batch.reports.len() - passed - errors, errors)
}

pub fn render(batch: &BatchReport) -> String {
    let mut md = String::new();
    let (passed, failed, errors) = totals(batch);
    let _ = writeln!(md, "# stewart-run report\n");
    let _ = writeln!(
        md,
        "Target `{}` · {} scenario(s): {passed} passed, {failed} failed, {errors} error(s) · stewart-run {}\n",
        batch.target,
        batch.reports.len(),
        env!("CARGO_PKG_VERSION")
    );
    if batch.baseline_failed() {
        let _ = writeln!(
            md,
            "**Baseline: regression detected** (see [Baseline](#baseline)).\n"
        );
    }

    let _ = writeln!(md, "## Summary\n");
    let _ = writeln!(
        md,
        "| scenario | target | verdict | expected | failed bounds | baseline |\n|---|---|---|---|---:|---|"
    );
    for r in batch.reports {
        let _ = writeln!(
            md,
            "| [{0}](#{0}) | {1} | {2} | {3} | {4} | {5} |",
            r.name,
            r.target,
            r.verdict.label(),
            expected_label(r),
            failed_bounds(r),
            baseline_label(batch, &r.name)
        );
    }
    md.push('\n');
    md.push_str(&super::law_comparison::markdown(
        &super::law_comparison::of_reports(batch.reports),
    ));

    render_paper(batch, &mut md);
    render_baseline(batch, &mut md);

    let _ = writeln!(md, "## Scenarios\n");
    for (r, figures) in batch.reports.iter().zip(&batch.figures) {
        let _ = writeln!(md, "### {}\n", r.name);
        let _ = writeln!(
            md,
            "**{}** (expected {}) · `{}` · target {}{} · integrator {} (h = {} s) · controller period {} s · simulated {} s of {} s · {} samples\n",
            r.verdict.label(),
            expected_label(r),
            r.file,
            r.target,
            pacing_label(r),
            r.integrator,
            sig4(r.plant_step_s),
            sig4(r.controller_period_s),
            sig4(r.simulated_s),
            sig4(r.duration_s),
            r.samples
        );
        if !r.description.trim().is_empty() {
            let _ = writeln!(md, "{}\n", r.description.trim());
        }
        if let Some(error) = &r.error {
            let _ = writeln!(md, "Error: {}\n", cell(error));
        }
        if !r.bounds.is_empty() {
            let _ = writeln!(
                md,
                "| bound | actual | expected | result |\n|---|---:|---|---|"
            );
            for b in &r.bounds {
                let _ = writeln!(
                    md,
                    "| {} | {} | {} | {} |",
                    cell(&b.name),
                    actual_label(b),
                    cell(&b.expected),
                    if b.pass { "held" } else { "**violated**" }
                );
            }
            md.push('\n');
        }
        if let Some(note) = &figures.note {
            let _ = writeln!(md, "_{}_\n", cell(note));
        }
        for plot in &figures.plots {
            let _ = writeln!(md, "![{}](plots/{}.svg)\n", plot.title, plot.file_stem);
        }
    }
    md
}

fn render_paper(batch: &BatchReport, md: &mut String) {
    let _ = writeln!(md, "## Paper comparison (Section IV, Figs. 4–6, HIL)\n");
    let paper = match &batch.paper {
        Ok(p) => p,
        Err(why) => {
            let _ = writeln!(md, "_{}_\n", cell(&why.to_string()));
            return;
        }
    };
    let _ = writeln!(md, "Claims and criteria from `{}`.\n", paper.file);
    let _ = writeln!(md, "| claim | verdict |\n|---|---|");
    for c in &paper.claims {
        let _ = writeln!(md, "| {} | {} |", cell(&c.title), verdict_md(c.verdict));
    }
    md.push('\n');
    for (c, plots) in paper.claims_with_plots() {
        let _ = writeln!(md, "### {}\n", c.title);
        let _ = writeln!(md, "> {}\n", c.paper.replace('\n', " "));
        let _ = writeln!(md, "| criterion | measured | verdict |\n|---|---|---|");
        for check in &c.checks {
            let _ = writeln!(
                md,
                "| {} | {} | {} |",
                cell(&check.criterion),
                cell(&check.measured),
                verdict_md(check.verdict)
            );
        }
        md.push('\n');
        if !c.targets.is_empty() {
            let _ = writeln!(md, "| target | verdict |\n|---|---|");
            for (target, verdict) in &c.targets {
                let _ = writeln!(md, "| {target} | {} |", verdict_md(*verdict));
            }
            md.push('\n');
        }
        for plot in plots {
            let _ = writeln!(md, "![{}](plots/{}.svg)\n", plot.plot.title, plot.file_stem);
        }
    }
}

fn verdict_md(v: ClaimVerdict) -> String {
    match v {
        ClaimVerdict::Holds => "holds".to_string(),
        ClaimVerdict::DoesNotHold => "**does not hold**".to_string(),
        ClaimVerdict::NotRun => "not run".to_string(),
        ClaimVerdict::NotCheckedOnTarget => "not checked on a controller target".to_string(),
    }
}

fn render_baseline(batch: &BatchReport, md: &mut String) {
    let _ = writeln!(md, "## Baseline\n");
    let Some(b) = &batch.baseline else {
        let _ = writeln!(
            md,
            "_No baseline given (use `--baseline reports/baseline.json`)._\n"
        );
        return;
    };
    if b.updated {
        let _ = writeln!(
            md,
            "Baseline `{}` rewritten from this run (`--update-baseline`).\n",
            b.file
        );
        return;
    }
    let failures = b.failures().count() + b.traces.iter().filter(|t| !t.pass).count();
    let warnings = b
        .findings
        .iter()
        .filter(|f| f.severity == Severity::Warning)
        .count();
    let _ = writeln!(
        md,
        "`{}`: {} metric(s) and {} trace(s) compared, **{failures} failure(s)**, {warnings} warning(s).\n",
        b.file,
        b.compared_metrics,
        b.traces.len()
    );
    for (severity, heading) in [
        (Severity::Failure, "Failures"),
        (Severity::Warning, "Warnings"),
        (Severity::Note, "Notes"),
    ] {
        let lines: Vec<&str> = b
            .findings
            .iter()
            .filter(|f| f.severity == severity)
            .map(|f| f.message.as_str())
            .collect();
        if lines.is_empty() {
            continue;
        }
        let _ = writeln!(md, "{heading}:\n");
        for line in lines {
            let _ = writeln!(md, "- {line}");
        }
        md.push('\n');
    }
    if !b.traces.is_empty() {
        let _ = writeln!(
            md,
            "| scenario | signal | reference | result |\n|---|---|---|---|"
        );
        for t in &b.traces {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} {} |",
                t.scenario,
                t.signal,
                t.file,
                if t.pass { "held:" } else { "**drifted:**" },
                cell(&t.detail)
            );
        }
        md.push('\n');
    }
}

#[cfg(test)]
mod tests {
    use super::actual_label;
    use stewart_scenario::bounds::BoundOutcome;

    #[test]
    fn leg_stroke_shows_the_span_of_the_leg_lengths() {
        let mut bound = BoundOutcome {
            name: "leg_stroke".into(),
            actual: Some(0.05307),
            expected: "within [0.2300, 0.3500] m".into(),
            pass: true,
            message: "leg lengths span [0.2769, 0.2869] m, expected within [0.2300, 0.3500] m"
                .into(),
        };
        assert_eq!(actual_label(&bound), "[0.2769, 0.2869] m");
        bound.name = "max pose.z".into();
        assert_eq!(actual_label(&bound), "0.05307");
    }
}
