//! `junit.xml` in the common JUnit XML dialect that GitHub Actions reporters, GitLab and
//! Jenkins read: `<testsuites>` → `<testsuite>` → one `<testcase>` per scenario with
//! `classname` = target and `name` = scenario, `time` = the simulated duration (never wall
//! time, so the file is deterministic). Each violated bound and each baseline failure is one
//! `<failure message type>` with actual vs expected; an expected failure passes with a
//! `<system-out>` note; a run that could not complete is an `<error>`. Elements and attributes
//! are those of the Jenkins `junit-4.xsd` (errors before failures inside a testcase), which the
//! other readers accept too.

use super::svg_plot::xml_escape;
use super::{ScenarioReport, Verdict};
use std::fmt::Write as _;
use stewart_exec::baseline::BaselineComparison;

/// The bound that records a diverged plant (`bounds::hardware::Bound::NoDivergence`).
const DIVERGENCE_BOUND: &str = "no_divergence";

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
            let diverged = report
                .bounds
                .iter()
                .find(|b| b.name == DIVERGENCE_BOUND && !b.pass);
            if let Some(bound) = diverged {
                // The run stopped early: an error, and the bounds it could not evaluate are
                // consequences of it, not failures of their own.
                out.push(Problem {
                    element: "error",
                    kind: "divergence",
                    message: bound.message.clone(),
                    detail: String::new(),
                });
            }
            for bound in report
                .bounds
                .iter()
                .filter(|b| !b.pass && diverged.is_none())
            {
                out.push(Problem {
                    element: "failure",
                    kind: "bound",
                    message: bound.message.clone(),
                    detail: format!(
                        "bound {}: actual {}, expected {}",
                        bound.name,
                        bound
                            .actual
                            .map_or("none".to_string(), stewart_scenario::format::sig4),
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
    time_s: f64,
    problems: &[Problem],
    system_out: Option<String>,
) {
    let _ = write!(
        xml,
        r#"    <testcase classname="{}" name="{}" time="{}""#,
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

/// How a test case counts in the suite's totals.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CaseOutcome {
    Passed,
    /// Only `<failure>`s.
    Failure,
    /// At least one `<error>`.
    Error,
}

/// One `<testcase>` element, written, and what it adds to the suite's counts.
#[derive(Debug, Clone, PartialEq)]
pub struct TestCase {
    pub xml: String,
    pub outcome: CaseOutcome,
    /// The run's simulated time; `None` for a baseline scenario that was not run.
    pub simulated_s: Option<f64>,
}

fn outcome(problems: &[Problem]) -> CaseOutcome {
    if problems.iter().any(|p| p.element == "error") {
        CaseOutcome::Error
    } else if problems.is_empty() {
        CaseOutcome::Passed
    } else {
        CaseOutcome::Failure
    }
}

/// The test case of one run, with its baseline failures when there is a comparison.
pub fn testcase(report: &ScenarioReport, baseline: Option<&BaselineComparison>) -> TestCase {
    let problems = problems(report, baseline);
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
    let mut xml = String::new();
    write_testcase(
        &mut xml,
        &report.target,
        &report.name,
        report.simulated_s,
        &problems,
        system_out,
    );
    TestCase {
        xml,
        outcome: outcome(&problems),
        simulated_s: Some(report.simulated_s),
    }
}

/// The test case of a baseline scenario that failed without being run (its file is gone).
fn orphan_case(scenario: &str, message: &str) -> TestCase {
    let problems = [Problem {
        element: "failure",
        kind: "baseline",
        message: message.to_string(),
        detail: String::new(),
    }];
    let mut xml = String::new();
    write_testcase(&mut xml, "baseline", scenario, 0.0, &problems, None);
    TestCase {
        xml,
        outcome: outcome(&problems),
        simulated_s: None,
    }
}

/// The suite's counts, stated before its first test case.
#[derive(Debug, Clone, Copy)]
pub struct JunitCounts {
    pub tests: usize,
    pub failures: usize,
    pub errors: usize,
    pub time_s: f64,
}

impl Default for JunitCounts {
    fn default() -> Self {
        JunitCounts {
            tests: 0,
            failures: 0,
            errors: 0,
            // What `Iterator::sum` starts from (so an empty batch writes the same `-0.000000`).
            time_s: -0.0,
        }
    }
}

impl JunitCounts {
    pub fn add(&mut self, case: &TestCase) {
        self.tests += 1;
        match case.outcome {
            CaseOutcome::Passed => {}
            CaseOutcome::Failure => self.failures += 1,
            CaseOutcome::Error => self.errors += 1,
        }
        if let Some(simulated_s) = case.simulated_s {
            self.time_s += simulated_s;
        }
    }

    /// The text before the first test case.
    pub fn head(&self) -> String {
        let JunitCounts {
            tests,
            failures,
            errors,
            time_s,
        } = *self;
        let time = seconds(time_s);
        format!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"stewart-run\" tests=\"{tests}\" failures=\"{failures}\" errors=\"{errors}\" time=\"{time}\">\n  <testsuite name=\"stewart-run\" tests=\"{tests}\" failures=\"{failures}\" errors=\"{errors}\" skipped=\"0\" time=\"{time}\">\n"
        )
    }
}

/// The text after the last test case.
pub const TAIL: &str = "  </testsuite>\n</testsuites>\n";

/// The whole `junit.xml`: one test case per run, then one per baseline scenario that failed
/// without being run.
pub fn junit_xml(reports: &[ScenarioReport], baseline: Option<&BaselineComparison>) -> String {
    let mut cases: Vec<TestCase> = reports.iter().map(|r| testcase(r, baseline)).collect();
    if let Some(baseline) = baseline {
        cases.extend(
            baseline
                .failures()
                .filter(|f| !reports.iter().any(|r| r.name == f.scenario))
                .map(|f| orphan_case(&f.scenario, &f.message)),
        );
    }
    let mut counts = JunitCounts::default();
    cases.iter().for_each(|case| counts.add(case));
    let mut xml = counts.head();
    cases.iter().for_each(|case| xml.push_str(&case.xml));
    xml.push_str(TAIL);
    xml
}

#[cfg(test)]
mod tests {
    use super::*;
    use stewart_scenario::bounds::BoundOutcome;
    use stewart_scenario::scenario::schema::Expectation;

    fn report(verdict: Verdict, bounds: Vec<BoundOutcome>) -> ScenarioReport {
        ScenarioReport {
            name: "s<1>".into(),
            file: "s.yaml".into(),
            description: String::new(),
            expect: Expectation::Pass,
            verdict,
            error: None,
            target: "sim".into(),
            integrator: "euler".into(),
            plant_step_s: 1e-4,
            controller_period_s: 1e-3,
            duration_s: 1.0,
            simulated_s: 0.25,
            samples: 251,
            bounds,
            metrics: None,
            variant: None,
            compare: None,
            faults: None,
            timing: None,
            wall_time_s: 3.0,
        }
    }

    fn bound(name: &str, pass: bool, message: &str) -> BoundOutcome {
        BoundOutcome {
            name: name.into(),
            actual: None,
            expected: "x".into(),
            pass,
            message: message.into(),
        }
    }

    #[test]
    fn a_diverged_run_is_one_error_and_time_is_simulated() {
        let r = report(
            Verdict::Fail,
            vec![
                bound(
                    DIVERGENCE_BOUND,
                    false,
                    "the plant diverged: current not finite",
                ),
                bound("final pose.z", false, "final pose.z not evaluated"),
            ],
        );
        let xml = junit_xml(&[r], None);
        assert!(
            xml.contains(
                r#"<error message="the plant diverged: current not finite" type="divergence"/>"#
            ),
            "{xml}"
        );
        assert!(!xml.contains("<failure"), "{xml}");
        assert!(xml.contains(r#"errors="1""#) && xml.contains(r#"failures="0""#));
        assert!(
            xml.contains(r#"name="s&lt;1&gt;" time="0.250000""#),
            "{xml}"
        );
    }
}
