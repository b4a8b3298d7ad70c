//! `--stream-summary`: writes a batch's summary.json and junit.xml as runs finish and keeps
//! nothing per run, so that memory stays flat over 100 000 sweep variants. Finished runs are
//! put back into run order (a small buffer holds those that finish before an earlier one);
//! each entry and test case is appended to a spool file, counted and aggregated
//! ([`SweepAggregator`]), then dropped. [`BatchOutput::finish`] writes the files' heads (the
//! totals are known only then), copies the spools after them and removes the spools: byte for
//! byte what `report::summary_json` and `report::junit::junit_xml` write for the full reports
//! (checked by a test). The stdout table lists only the runs that did not pass.

use crate::junit::junit_xml;
use crate::law_comparison::TaskComparison;
use crate::sweep_aggregate::{aggregate, SweepAggregate, SweepAggregator, VariantResult};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use stewart_exec::run_report::{ScenarioReport, Verdict};
use stewart_scenario::sweep::metric::metric_value;

const SUMMARY_SPOOL: &str = ".summary.json.spool";
const JUNIT_SPOOL: &str = ".junit.xml.spool";

/// summary.json's totals (the layout of `report::summary_json`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Totals {
    pub scenarios: usize,
    pub passed: usize,
    pub failed: usize,
    pub errors: usize,
}

impl Totals {
    pub fn add(&mut self, verdict: Verdict) {
        self.scenarios += 1;
        match verdict {
            Verdict::Pass | Verdict::ExpectedFail => self.passed += 1,
            Verdict::Fail | Verdict::UnexpectedPass => self.failed += 1,
            Verdict::Error => self.errors += 1,
        }
    }
}

/// summary.json's head (the layout of `report::summary_json`; a test checks they agree).
#[derive(Serialize)]
struct Frame {
    tool: &'static str,
    tool_version: &'static str,
    git_revision: &'static str,
    totals: Totals,
    scenarios: [(); 0],
}

/// The text of summary.json up to its first scenario entry.
pub fn summary_head(
    tool_version: &'static str,
    git_revision: &'static str,
    totals: Totals,
) -> String {
    let frame = Frame {
        tool: "stewart-run",
        tool_version,
        git_revision,
        totals,
        scenarios: [],
    };
    let text = serde_json::to_string_pretty(&frame).expect("plain data");
    let marker = "\"scenarios\": []";
    let at = text.find(marker).expect("the frame has a scenario list");
    let open = if totals.scenarios == 0 { "[" } else { "[\n" };
    format!("{}\"scenarios\": {open}", &text[..at])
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

/// Writes the text of summary.json after its last scenario entry: the `sweeps` (streamed, not
/// built as one string: a sweep of 100 000 variants has 100 000 points per series) and the
/// `law_comparison` tables.
pub fn write_summary_tail(
    out: &mut impl Write,
    scenarios: usize,
    sweeps: &[SweepAggregate],
    law_comparison: &[TaskComparison],
) -> std::io::Result<()> {
    out.write_all(if scenarios == 0 { b"]" } else { b"\n  ]" })?;
    if !sweeps.is_empty() {
        out.write_all(b",\n  \"sweeps\": ")?;
        serde_json::to_writer_pretty(Nested(&mut *out), sweeps)?;
    }
    if !law_comparison.is_empty() {
        out.write_all(b",\n  \"law_comparison\": ")?;
        serde_json::to_writer_pretty(Nested(&mut *out), law_comparison)?;
    }
    out.write_all(b"\n}\n")
}

/// The sweep result of one report (None when it is not a sweep variant).
fn variant_result(report: &ScenarioReport) -> Option<VariantResult<'_>> {
    let variant = report.variant.as_ref()?;
    let value = report
        .metrics
        .as_ref()
        .and_then(|m| serde_json::to_value(m).ok())
        .and_then(|m| metric_value(&m, &variant.metric));
    Some(VariantResult {
        name: &report.name,
        passed: report.verdict.is_success(),
        variant,
        value,
    })
}

/// The `sweeps` aggregation of `reports`.
pub fn sweeps_of(reports: &[ScenarioReport]) -> Vec<SweepAggregate> {
    aggregate(reports.iter().filter_map(variant_result))
}

/// One report as it appears inside summary.json's scenario list (indented two levels).
fn summary_entry(report: &ScenarioReport) -> String {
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

/// The `<testcase …/>` or `<testcase …>…</testcase>` elements of a junit.xml written by
/// stewart-run, with their names.
pub fn testcases(xml: &str) -> Vec<(String, String)> {
    let mut cases = Vec::new();
    let mut rest = xml;
    while let Some(start) = rest.find("    <testcase ") {
        let line_end = rest[start..]
            .find('\n')
            .map_or(rest.len(), |e| start + e + 1);
        let end = if rest[start..line_end].trim_end().ends_with("/>") {
            line_end
        } else {
            match rest[start..].find("    </testcase>\n") {
                Some(e) => start + e + "    </testcase>\n".len(),
                None => break,
            }
        };
        let block = &rest[start..end];
        let name = block
            .split(" name=\"")
            .nth(1)
            .and_then(|s| s.split('"').next())
            .unwrap_or_default()
            .to_string();
        cases.push((name, block.to_string()));
        rest = &rest[end..];
    }
    cases
}

/// junit.xml's counts, as `report::junit` counts them: a case with an `<error>` is an error,
/// one with only `<failure>`s a failure; the time is the simulated time summed in run order.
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
    pub fn add(&mut self, case: &str, simulated_s: f64) {
        self.tests += 1;
        if case.contains("<error ") {
            self.errors += 1;
        } else if case.contains("<failure ") {
            self.failures += 1;
        }
        self.time_s += simulated_s;
    }

    /// The text before the first test case and after the last one.
    pub fn frame(&self) -> (String, String) {
        let JunitCounts {
            tests,
            failures,
            errors,
            time_s,
        } = *self;
        (
            format!(
                "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"stewart-run\" tests=\"{tests}\" failures=\"{failures}\" errors=\"{errors}\" time=\"{time_s:.6}\">\n  <testsuite name=\"stewart-run\" tests=\"{tests}\" failures=\"{failures}\" errors=\"{errors}\" skipped=\"0\" time=\"{time_s:.6}\">\n"
            ),
            "  </testsuite>\n</testsuites>\n".to_string(),
        )
    }
}

/// What is written for one finished run, waiting for its turn.
struct Pending {
    entry: String,
    case: String,
    simulated_s: f64,
    verdict: Verdict,
    table_lines: String,
    sweep: Option<(String, stewart_scenario::sweep::VariantInfo, Option<f64>)>,
    /// The summary entry of a `compare:` run, for the law comparison at the end.
    compared: Option<serde_json::Value>,
}

struct State {
    summary: BufWriter<File>,
    junit: BufWriter<File>,
    /// Runs finished before an earlier one, by position.
    waiting: BTreeMap<u64, Pending>,
    /// Position of the next run to write.
    next: u64,
    totals: Totals,
    junit_counts: JunitCounts,
    sweeps: SweepAggregator,
    /// The summary entries of the `compare:` runs (a few per task, not one per sweep variant).
    compared: Vec<serde_json::Value>,
    simulated_s: f64,
    wall_s: f64,
    /// The stdout lines of the runs that did not pass, in run order.
    table: String,
}

pub struct BatchOutput {
    out: PathBuf,
    state: Mutex<State>,
}

/// What [`BatchOutput::finish`] reports back.
pub struct Finished {
    pub totals: Totals,
    pub sweeps: Vec<SweepAggregate>,
    /// The closing stdout table: the runs that did not pass, and the totals line.
    pub table: String,
}

impl BatchOutput {
    pub fn create(out: &Path) -> std::io::Result<BatchOutput> {
        // A new file each time: a spool (or a link planted in its place) is replaced, never
        // written through.
        let open = |name| -> std::io::Result<BufWriter<File>> {
            let path = out.join(name);
            match std::fs::remove_file(&path) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(e),
                _ => {}
            }
            Ok(BufWriter::new(
                std::fs::OpenOptions::new()
                    .create_new(true)
                    .read(true)
                    .write(true)
                    .open(path)?,
            ))
        };
        Ok(BatchOutput {
            out: out.to_path_buf(),
            state: Mutex::new(State {
                summary: open(SUMMARY_SPOOL)?,
                junit: open(JUNIT_SPOOL)?,
                waiting: BTreeMap::new(),
                next: 0,
                totals: Totals::default(),
                junit_counts: JunitCounts::default(),
                sweeps: SweepAggregator::default(),
                compared: Vec::new(),
                simulated_s: 0.0,
                wall_s: 0.0,
                table: String::new(),
            }),
        })
    }

    /// Takes the finished run at `position` (0-based, in run order) and writes it and every
    /// run after it that is waiting.
    pub fn add(&self, position: u64, report: ScenarioReport) -> std::io::Result<()> {
        let xml = junit_xml(std::slice::from_ref(&report), None);
        let case = testcases(&xml)
            .pop()
            .map(|(_, block)| block)
            .unwrap_or_default();
        let mut table_lines = String::new();
        if !report.verdict.is_success() {
            let table = crate::verdict_table(std::slice::from_ref(&report));
            // The per-run lines, without the header and the totals line.
            let lines: Vec<&str> = table.lines().collect();
            for line in &lines[1..lines.len().saturating_sub(1)] {
                table_lines.push_str(line);
                table_lines.push('\n');
            }
        }
        let pending = Pending {
            entry: summary_entry(&report),
            case,
            simulated_s: report.simulated_s,
            verdict: report.verdict,
            table_lines,
            sweep: variant_result(&report)
                .map(|r| (r.name.to_string(), r.variant.clone(), r.value)),
            compared: report
                .compare
                .is_some()
                .then(|| serde_json::to_value(&report).ok())
                .flatten(),
        };
        let mut state = self.state.lock().unwrap_or_else(|e| e.into_inner());
        state.wall_s += report.wall_time_s;
        state.waiting.insert(position, pending);
        while let Some(run) = {
            let next = state.next;
            state.waiting.remove(&next)
        } {
            state.write(run)?;
        }
        Ok(())
    }

    /// Writes summary.json and junit.xml and removes the spools.
    pub fn finish(self) -> std::io::Result<Finished> {
        let state = self.state.into_inner().unwrap_or_else(|e| e.into_inner());
        if !state.waiting.is_empty() {
            return Err(std::io::Error::other(format!(
                "run {} of the batch never finished",
                state.next + 1
            )));
        }
        let State {
            summary,
            junit,
            totals,
            junit_counts,
            sweeps,
            compared,
            simulated_s,
            wall_s,
            table,
            ..
        } = state;
        let sweeps = sweeps.finish();
        let law_comparison = crate::law_comparison::from_summary_entries(&compared);
        let head = summary_head(
            env!("CARGO_PKG_VERSION"),
            stewart_scenario::build_info::GIT_REVISION,
            totals,
        );
        copy_after(&self.out.join("summary.json"), &head, summary, |file| {
            write_summary_tail(file, totals.scenarios, &sweeps, &law_comparison)
        })?;
        let (head, tail) = junit_counts.frame();
        copy_after(&self.out.join("junit.xml"), &head, junit, |file| {
            file.write_all(tail.as_bytes())
        })?;
        std::fs::remove_file(self.out.join(SUMMARY_SPOOL))?;
        std::fs::remove_file(self.out.join(JUNIT_SPOOL))?;
        let mut text = table;
        text.push_str(&crate::totals_line(
            totals.scenarios,
            totals.passed,
            totals.errors,
            simulated_s,
            wall_s,
        ));
        text.push('\n');
        Ok(Finished {
            totals,
            sweeps,
            table: text,
        })
    }
}

impl State {
    fn write(&mut self, run: Pending) -> std::io::Result<()> {
        if self.next > 0 {
            self.summary.write_all(b",\n")?;
        }
        self.summary.write_all(run.entry.as_bytes())?;
        self.junit.write_all(run.case.as_bytes())?;
        self.totals.add(run.verdict);
        self.junit_counts.add(&run.case, run.simulated_s);
        self.simulated_s += run.simulated_s;
        self.table.push_str(&run.table_lines);
        if let Some(entry) = run.compared {
            self.compared.push(entry);
        }
        if let Some((name, variant, value)) = &run.sweep {
            self.sweeps.add(VariantResult {
                name,
                passed: run.verdict.is_success(),
                variant,
                value: *value,
            });
        }
        self.next += 1;
        Ok(())
    }
}

/// Replaces `path` with `head`, the spool's contents and what `tail` writes.
fn copy_after(
    path: &Path,
    head: &str,
    spool: BufWriter<File>,
    tail: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let mut spool = spool.into_inner().map_err(|e| e.into_error())?;
    spool.seek(SeekFrom::Start(0))?;
    stewart_scenario::atomic_file::write_with(path, |file| {
        file.write_all(head.as_bytes())?;
        std::io::copy(&mut spool, file)?;
        tail(file)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::summary_json;
    use stewart_scenario::scenario::schema::Expectation;

    fn report(name: &str, verdict: Verdict, sweep: bool) -> ScenarioReport {
        ScenarioReport {
            name: name.to_string(),
            file: format!("scenarios/{name}.yaml"),
            description: "a \"quoted\"\nline".to_string(),
            expect: Expectation::Pass,
            verdict,
            error: (verdict == Verdict::Error).then(|| "target error & <more>".to_string()),
            target: "sim".to_string(),
            integrator: "rk4".to_string(),
            plant_step_s: 1e-4,
            controller_period_s: 1e-3,
            duration_s: 0.5,
            simulated_s: 0.5,
            samples: 501,
            bounds: vec![],
            metrics: None,
            compare: None,
            variant: sweep.then(|| stewart_scenario::sweep::VariantInfo {
                sweep: "s".to_string(),
                index: 0,
                params: [("controller.kp".to_string(), serde_json::json!(100))].into(),
                metric: "peak_current_a".to_string(),
            }),
            timing: None,
            faults: Some(stewart_exec::fault::FaultCounts {
                retransmissions: 2,
                ..Default::default()
            }),
            wall_time_s: 0.25,
        }
    }

    #[test]
    fn streamed_files_equal_the_in_memory_writers() {
        let dir = std::env::temp_dir().join(format!("stewart-batch-output-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let all = vec![
            report("a", Verdict::Pass, true),
            report("b", Verdict::Error, false),
            report("c", Verdict::Fail, true),
        ];
        let output = BatchOutput::create(&dir).unwrap();
        // Finished out of order, as on a worker pool.
        for i in [2, 0, 1] {
            output.add(i as u64, all[i].clone()).unwrap();
        }
        let finished = output.finish().unwrap();
        let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap();
        assert_eq!(read("summary.json"), summary_json(&all, None, None));
        assert_eq!(read("junit.xml"), junit_xml(&all, None));
        assert!(!dir.join(SUMMARY_SPOOL).exists() && !dir.join(JUNIT_SPOOL).exists());
        assert_eq!(finished.totals.scenarios, 3);
        assert_eq!((finished.totals.passed, finished.totals.errors), (1, 1));
        assert_eq!(finished.sweeps[0].variants, 2);
        // Only the runs that did not pass are listed on stdout.
        assert!(finished.table.contains("b ") && finished.table.contains("c "));
        assert!(!finished.table.lines().any(|l| l.starts_with("a ")));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_empty_batch_streams_the_empty_summary() {
        let dir = std::env::temp_dir().join(format!("stewart-batch-empty-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        BatchOutput::create(&dir).unwrap().finish().unwrap();
        let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap();
        assert_eq!(read("summary.json"), summary_json(&[], None, None));
        assert_eq!(read("junit.xml"), junit_xml(&[], None));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
