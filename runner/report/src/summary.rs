//! `summary.json`, the one writer of it: a whole batch's reports ([`summary_json`]), the streamed
//! sweep ([`crate::batch_output`]) and `stewart-run merge` (entries read back from shards) all
//! write its three parts with the functions here: the head with the totals, the scenario
//! entries, and the tail (sweeps, law comparison, baseline, paper claims). Nested values are
//! indented as one pretty-printed document would indent them, so the parts joined are byte for
//! byte `serde_json::to_string_pretty` of the whole.

use crate::law_comparison::{self, TaskComparison};
use crate::sweep_aggregate::SweepAggregate;
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::Write;
use stewart_exec::baseline::BaselineComparison;
use stewart_exec::paper_claims::{ClaimOutcome, ClaimVerdict};
use stewart_exec::run_report::{ScenarioReport, Totals};
use stewart_scenario::build_info::{GIT_REVISION, TOOL_VERSION};

/// What summary.json says before its scenario list.
#[derive(Debug, Clone, Copy)]
pub struct Head<'a> {
    pub tool_version: &'a str,
    pub git_revision: &'a str,
    pub totals: Totals,
}

impl Head<'static> {
    /// The head of a batch run by this build.
    pub fn of_this_build(totals: Totals) -> Head<'static> {
        Head {
            tool_version: TOOL_VERSION,
            git_revision: GIT_REVISION,
            totals,
        }
    }
}

/// What summary.json says after its scenario list; empty parts are left out.
#[derive(Debug, Clone, Copy, Default)]
pub struct Tail<'a> {
    pub sweeps: &'a [SweepAggregate],
    /// Per `compare:` task, the laws' table (`law_comparison`).
    pub law_comparison: &'a [TaskComparison],
    /// The comparison with `--baseline`.
    pub baseline: Option<&'a BaselineComparison>,
    /// The paper claims' verdicts.
    pub paper: Option<&'a [ClaimOutcome]>,
}

/// summary.json's head (serialised with an empty scenario list, which is then cut open).
#[derive(Serialize)]
struct Frame<'a> {
    tool: &'static str,
    tool_version: &'a str,
    git_revision: &'a str,
    totals: Totals,
    scenarios: [(); 0],
}

/// A paper claim's verdict in `summary.json`.
#[derive(Debug, Serialize)]
struct ClaimSummary<'a> {
    id: &'a str,
    verdict: ClaimVerdict,
    targets: BTreeMap<&'a str, ClaimVerdict>,
}

/// Writes summary.json up to its first scenario entry.
pub fn write_head(out: &mut impl Write, head: &Head) -> std::io::Result<()> {
    let frame = Frame {
        tool: "stewart-run",
        tool_version: head.tool_version,
        git_revision: head.git_revision,
        totals: head.totals,
        scenarios: [],
    };
    let text = serde_json::to_string_pretty(&frame).expect("plain data");
    let marker = "\"scenarios\": []";
    let at = text.find(marker).expect("the frame has a scenario list");
    let open = if head.totals.scenarios == 0 {
        "["
    } else {
        "[\n"
    };
    write!(out, "{}\"scenarios\": {open}", &text[..at])
}

/// One report as it appears inside summary.json's scenario list (indented two levels).
pub fn entry(report: &ScenarioReport) -> String {
    let text = serde_json::to_string_pretty(report).expect("reports are plain data");
    let mut out = String::with_capacity(text.len() + 64);
    for (i, line) in text.lines().enumerate() {
        if i > 0 {
            out.push('\n');
        }
        out.push_str("    ");
        out.push_str(line);
    }
    out
}

/// An entry read back from a summary.json this tool wrote, as it appears in the list again.
pub fn raw_entry(raw: &serde_json::value::RawValue) -> String {
    format!("    {}", raw.get())
}

/// Writes the entry at `position` (0-based) of the scenario list.
pub fn write_entry(out: &mut impl Write, position: u64, entry: &str) -> std::io::Result<()> {
    if position > 0 {
        out.write_all(b",\n")?;
    }
    out.write_all(entry.as_bytes())
}

/// Indents every line after the first by two spaces (a value nested one level deep).
struct Nested<W: Write>(W);

impl<W: Write> Write for Nested<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        for (i, line) in buf.split(|&b| b == b'\n').enumerate() {
            if i > 0 {
                self.0.write_all(b"\n  ")?;
            }
            self.0.write_all(line)?;
        }
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.0.flush()
    }
}

/// Writes summary.json after its last (of `scenarios`) entry. The sweeps are streamed, not
/// built as one string: a sweep of 100 000 variants has 100 000 points per series.
pub fn write_tail(out: &mut impl Write, scenarios: u64, tail: &Tail) -> std::io::Result<()> {
    out.write_all(if scenarios == 0 { b"]" } else { b"\n  ]" })?;
    fn field<T: Serialize + ?Sized>(
        out: &mut impl Write,
        name: &str,
        value: &T,
    ) -> std::io::Result<()> {
        write!(out, ",\n  \"{name}\": ")?;
        serde_json::to_writer_pretty(Nested(&mut *out), value)?;
        Ok(())
    }
    if !tail.sweeps.is_empty() {
        field(out, "sweeps", tail.sweeps)?;
    }
    if !tail.law_comparison.is_empty() {
        field(out, "law_comparison", tail.law_comparison)?;
    }
    if let Some(baseline) = tail.baseline {
        field(out, "baseline", baseline)?;
    }
    if let Some(claims) = tail.paper {
        let paper: Vec<ClaimSummary> = claims
            .iter()
            .map(|c| ClaimSummary {
                id: &c.id,
                verdict: c.verdict,
                targets: c.targets.iter().map(|(t, v)| (t.as_str(), *v)).collect(),
            })
            .collect();
        field(out, "paper", &paper)?;
    }
    out.write_all(b"\n}\n")
}

/// `summary.json` of a whole batch: totals and every scenario's verdict, bounds and metrics,
/// plus the baseline comparison and the paper claims' verdicts when there are any.
pub fn summary_json(
    reports: &[ScenarioReport],
    baseline: Option<&BaselineComparison>,
    claims: Option<&[ClaimOutcome]>,
) -> String {
    let mut out = Vec::new();
    let head = Head::of_this_build(Totals::of(reports.iter().map(|r| r.verdict)));
    let sweeps = crate::sweep_aggregate::sweeps_of(reports);
    let law_comparison = law_comparison::of_reports(reports);
    let written = write_head(&mut out, &head)
        .and_then(|()| {
            reports
                .iter()
                .zip(0..)
                .try_for_each(|(report, position)| write_entry(&mut out, position, &entry(report)))
        })
        .and_then(|()| {
            write_tail(
                &mut out,
                reports.len() as u64,
                &Tail {
                    sweeps: &sweeps,
                    law_comparison: &law_comparison,
                    baseline,
                    paper: claims,
                },
            )
        });
    written.expect("writing to memory does not fail");
    String::from_utf8(out).expect("serde_json writes UTF-8")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_fixture::report;
    use stewart_exec::run_report::Verdict;

    /// The document in one struct, pretty-printed in one go.
    #[derive(Serialize)]
    struct Whole<'a> {
        tool: &'static str,
        tool_version: &'static str,
        git_revision: &'static str,
        totals: Totals,
        scenarios: &'a [ScenarioReport],
        #[serde(skip_serializing_if = "Vec::is_empty")]
        sweeps: Vec<SweepAggregate>,
    }

    /// The parts joined are the whole document pretty-printed in one go (independently of the
    /// writer's own indentation of nested values).
    #[test]
    fn the_parts_join_to_the_whole_document_pretty_printed() {
        for reports in [
            vec![],
            vec![
                report("a", Verdict::Pass, false),
                report("b__0000", Verdict::Fail, true),
                report("c", Verdict::Error, false),
            ],
        ] {
            let whole = Whole {
                tool: "stewart-run",
                tool_version: TOOL_VERSION,
                git_revision: GIT_REVISION,
                totals: Totals::of(reports.iter().map(|r| r.verdict)),
                scenarios: &reports,
                sweeps: crate::sweep_aggregate::sweeps_of(&reports),
            };
            assert!(reports.is_empty() || !whole.sweeps.is_empty());
            let expected = serde_json::to_string_pretty(&whole).unwrap() + "\n";
            assert_eq!(summary_json(&reports, None, None), expected);
        }
    }
}
