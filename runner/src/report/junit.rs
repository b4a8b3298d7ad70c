//! `junit.xml` in the common JUnit XML dialect that GitHub Actions reporters, GitLab and
//! Jenkins read: `<testsuites>` → `<testsuite>` → one `<testcase>` per scenario with
//! `classname` = target and `name` = scenario, `time` = the simulated duration (never wall
//! time, so the file is deterministic). Each violated bound and each baseline failure is one
//! `<failure message type>` with actual vs expected; an expected failure passes with a
//! `<system-out>` note; a run that could not complete is an `<error>`.

use super::baseline::BaselineComparison;
use super::svg_plot::xml_escape;
use super::{ScenarioReport, Verdict};
use std::fmt::Write as _;

/// A failure or error element to write.
struct Problem {
    element: &'static str,
    kind: &'static str,
    message: String,
    detail: String,
}

fn problems(report: &ScenarioReport, baseline: Option<&BaselineComparison>) -> Vec<Problem> {
    let mut out = Vec::new();
    match report.verdict {
        Verdict::Fail => {
            for bound in report.bounds.iter().filter(|b| !b.pass) {
                out.push(Problem {
                    element: "failure",
                    kind: "bound",
                    message: bound.message.clone(),
                    detail: format!(
                        "bound {}: actual {}, expected {}",
                        bound.name,
                        bound.actual.map_or("none".to_string(), crate::format::sig4),
                        bound.expected
                    ),
                });
            }
        }
        Verdict::UnexpectedPass => out.push(Problem {
            element: "failure",
            kind: "unexpected_pass",
            message: "marked `expect: fail` but every bound held".to_string(),
            detail: String::new(),
        }),
        Verdict::Error => out.push(Problem {
            element: "error",
            kind: "error",
            message: report.error.clone().unwrap_or_default(),
            detail: String::new(),
        }),
        Verdict::Pass | Verdict::ExpectedFail => {}
    }
    if let Some(baseline) = baseline {
        for finding in baseline.failures_of(&report.name) {
            out.push(Problem {
                element: "failure",
                kind: "baseline",
                message: finding.message.clone(),
                detail: String::new(),
            });
        }
        for trace in baseline
            .traces
            .iter()
            .filter(|t| t.scenario == report.name && !t.pass)
        {
            out.push(Problem {
                element: "failure",
                kind: "baseline_trace",
                message: trace.message.clone(),
                detail: String::new(),
            });
        }
    }
    out
}

/// Seconds with microsecond resolution, as JUnit readers expect a decimal number.
fn seconds(value: f64) -> String {
    format!("{value:.6}")
}

fn write_testcase(
    xml: &mut String,
    classname: &str,
    name: &str,
    file: Option<&str>,
    time_s: f64,
    problems: &[Problem],
    system_out: Option<String>,
) {
    let file = file.map_or(String::new(), |f| format!(r#" file="{}""#, xml_escape(f)));
    let _ = write!(
        xml,
        r#"    <testcase classname="{}" name="{}" time="{}"{file}"#,
        xml_escape(classname),
        xml_escape(name),
        seconds(time_s)
    );
    if problems.is_empty() && system_out.is_none() {
        xml.push_str("/>\n");
        return;
    }
    xml.push_str(">\n");
    for p in problems {
        if p.detail.is_empty() {
            let _ = writeln!(
                xml,
                r#"      <{} message="{}" type="{}"/>"#,
                p.element,
                xml_escape(&p.message),
                p.kind
            );
        } else {
            let _ = writeln!(
                xml,
                r#"      <{0} message="{1}" type="{2}">{3}</{0}>"#,
                p.element,
                xml_escape(&p.message),
                p.kind,
                xml_escape(&p.detail)
            );
        }
    }
    if let Some(text) = system_out {
        let _ = writeln!(xml, "      <system-out>{}</system-out>", xml_escape(&text));
    }
    xml.push_str("    </testcase>\n");
}

/// The whole `junit.xml`.
pub fn junit_xml(reports: &[ScenarioReport], baseline: Option<&BaselineComparison>) -> String {
    let cases: Vec<(&ScenarioReport, Vec<Problem>)> =
        reports.iter().map(|r| (r, problems(r, baseline))).collect();
    // Baseline scenarios that failed without being run (their file is gone).
    let orphans: Vec<_> = baseline
        .map(|b| {
            b.failures()
                .filter(|f| !reports.iter().any(|r| r.name == f.scenario))
                .collect()
        })
        .unwrap_or_default();
    let tests = cases.len() + orphans.len();
    let errors = cases
        .iter()
        .filter(|(_, p)| p.iter().any(|p| p.element == "error"))
        .count();
    let failures = cases
        .iter()
        .filter(|(_, p)| !p.is_empty() && p.iter().all(|p| p.element == "failure"))
        .count()
        + orphans.len();
    let time_s: f64 = reports.iter().map(|r| r.simulated_s).sum();
    let mut xml = String::new();
    xml.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        xml,
        r#"<testsuites name="stewart-run" tests="{tests}" failures="{failures}" errors="{errors}" time="{}">"#,
        seconds(time_s)
    );
    let _ = writeln!(
        xml,
        r#"  <testsuite name="stewart-run" tests="{tests}" failures="{failures}" errors="{errors}" skipped="0" time="{}">"#,
        seconds(time_s)
    );
    for (report, problems) in &cases {
        let system_out = (report.verdict == Verdict::ExpectedFail).then(|| {
            let lines: Vec<&str> = report
                .bounds
                .iter()
                .filter(|b| !b.pass)
                .map(|b| b.message.as_str())
                .collect();
            format!(
                "expected failure (expect: fail), counted as passed; violated bounds:\n{}",
                lines.join("\n")
            )
        });
        write_testcase(
            &mut xml,
            &report.target,
            &report.name,
            Some(&report.file),
            report.simulated_s,
            problems,
            system_out,
        );
    }
    for finding in orphans {
        write_testcase(
            &mut xml,
            "baseline",
            &finding.scenario,
            None,
            0.0,
            &[Problem {
                element: "failure",
                kind: "baseline",
                message: finding.message.clone(),
                detail: String::new(),
            }],
            None,
        );
    }
    xml.push_str("  </testsuite>\n</testsuites>\n");
    xml
}
