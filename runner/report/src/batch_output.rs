//! `--stream-summary`: writes a batch's summary.json and junit.xml as runs finish and keeps
//! nothing per run, so that memory stays flat over 100 000 sweep variants. Finished runs are
//! put back into run order (a small buffer holds those that finish before an earlier one);
//! each entry and test case is appended to a spool file, counted and aggregated
//! ([`SweepAggregator`]), then dropped. [`BatchOutput::finish`] writes the files' heads (the
//! totals are known only then), copies the spools after them and removes the spools. The parts
//! are written by the one writer of each file ([`crate::summary`], [`crate::junit`]), so the
//! files are byte for byte those of the full reports (checked by a test). The stdout table lists only the runs that did not pass.

use crate::junit::{self, JunitCounts, TestCase};
use crate::summary::{self, Head, Tail};
use crate::sweep_aggregate::{variant_result, SweepAggregate, SweepAggregator, VariantResult};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use stewart_exec::run_report::{ScenarioReport, Totals, Verdict};

const SUMMARY_SPOOL: &str = ".summary.json.spool";
const JUNIT_SPOOL: &str = ".junit.xml.spool";

/// What is written for one finished run, waiting for its turn.
struct Pending {
    entry: String,
    case: TestCase,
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
        let case = junit::testcase(&report, None);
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
            entry: summary::entry(&report),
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
        copy_after(
            &self.out.join("summary.json"),
            |file| summary::write_head(file, &Head::of_this_build(totals)),
            summary,
            |file| {
                let tail = Tail {
                    sweeps: &sweeps,
                    law_comparison: &law_comparison,
                    ..Tail::default()
                };
                summary::write_tail(file, totals.scenarios as u64, &tail)
            },
        )?;
        copy_after(
            &self.out.join("junit.xml"),
            |file| file.write_all(junit_counts.head().as_bytes()),
            junit,
            |file| file.write_all(junit::TAIL.as_bytes()),
        )?;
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
        summary::write_entry(&mut self.summary, self.next, &run.entry)?;
        self.junit.write_all(run.case.xml.as_bytes())?;
        self.totals.add(run.verdict);
        self.junit_counts.add(&run.case);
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

/// Replaces `path` with what `head` writes, the spool's contents and what `tail` writes.
fn copy_after(
    path: &Path,
    head: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
    spool: BufWriter<File>,
    tail: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let mut spool = spool.into_inner().map_err(|e| e.into_error())?;
    spool.seek(SeekFrom::Start(0))?;
    stewart_scenario::atomic_file::write_with(path, |file| {
        head(file)?;
        std::io::copy(&mut spool, file)?;
        tail(file)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::junit::junit_xml;
    use crate::summary_json;
    use crate::test_fixture::report;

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
