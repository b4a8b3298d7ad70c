//! `--stream-summary`: streams a batch's summary.json to disk as runs finish, so that a sweep
//! of 10 000 variants keeps only a slim report per run in memory (verdict, times, the sweep
//! metric, bound details only for runs that did not pass). Each finished run's summary entry
//! goes to a spool file in the output directory; [`BatchOutput::finish`] writes summary.json in
//! name order and junit.xml from the slim reports, byte for byte what `report::summary_json`
//! and `report::junit::junit_xml` write for the full reports (checked by a test), and removes
//! the spool.

use crate::report::junit::junit_xml;
use crate::report::{summary_json, ScenarioReport, Verdict};
use crate::sweep::aggregate::{aggregate, metric_value, SweepAggregate, VariantResult};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

const SUMMARY_SPOOL: &str = ".summary.json.spool";

/// Where a run's summary entry is in the spool: (offset, length).
type Slots = (u64, usize);

struct Spools {
    summary: File,
    summary_len: u64,
    slots: BTreeMap<String, Slots>,
}

pub struct BatchOutput {
    out: PathBuf,
    spools: Mutex<Spools>,
}

/// summary.json's totals (the layout of `report::summary_json`).
#[derive(Serialize)]
struct Totals {
    scenarios: usize,
    passed: usize,
    failed: usize,
    errors: usize,
}

/// summary.json without its scenario entries (the layout of `report::summary_json`; a test
/// checks they agree).
#[derive(Serialize)]
struct Frame {
    tool: &'static str,
    tool_version: &'static str,
    git_revision: &'static str,
    totals: Totals,
    scenarios: [(); 0],
    #[serde(skip_serializing_if = "Vec::is_empty")]
    sweeps: Vec<SweepAggregate>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    law_comparison: Vec<crate::report::law_comparison::TaskComparison>,
}

/// The text before the first scenario entry and after the last one.
fn summary_frame(reports: &[ScenarioReport]) -> (String, String) {
    let frame = Frame {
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
        scenarios: [],
        sweeps: sweeps_of(reports),
        law_comparison: crate::report::law_comparison::of_reports(reports),
    };
    let mut text = serde_json::to_string_pretty(&frame).expect("plain data");
    text.push('\n');
    let marker = "\"scenarios\": []";
    let at = text.find(marker).expect("the frame has a scenario list");
    (
        format!("{}\"scenarios\": [\n", &text[..at]),
        format!("\n  ]{}", &text[at + marker.len()..]),
    )
}

/// The `sweeps` aggregation of `reports` (each report's metrics looked at one at a time).
pub fn sweeps_of(reports: &[ScenarioReport]) -> Vec<SweepAggregate> {
    aggregate(reports.iter().filter_map(|r| {
        let variant = r.variant.as_ref()?;
        let value = r
            .metrics
            .as_ref()
            .and_then(|m| serde_json::to_value(m).ok())
            .and_then(|m| metric_value(&m, &variant.metric));
        Some(VariantResult {
            name: &r.name,
            passed: r.verdict.is_success(),
            variant,
            value,
        })
    }))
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

/// The report kept in memory once the run's entry is on disk.
/// Kept: name, verdict and times (the verdict table), the bounds and error of runs that did
/// not pass (their table lines), of a sweep variant the metrics its sweep aggregates, and of a
/// `compare:` run its metrics (the law comparison).
fn slim(mut report: ScenarioReport) -> ScenarioReport {
    // junit.xml lists the violated bounds of failures and expected failures.
    if report.verdict == Verdict::Pass {
        report.bounds = Vec::new();
    }
    report.description = String::new();
    report.file = String::new();
    report.integrator = String::new();
    report.faults = None;
    match (&report.variant, report.metrics.as_mut()) {
        (Some(variant), Some(metrics)) => {
            if !variant.metric.starts_with("settling_time_s") {
                metrics.settling_time_s.clear();
            }
            if !variant.metric.starts_with("overshoot_percent") {
                metrics.overshoot_percent.clear();
            }
        }
        _ if report.compare.is_some() => {}
        _ => report.metrics = None,
    }
    report
}

fn append(file: &mut File, len: &mut u64, text: &str) -> std::io::Result<u64> {
    let offset = *len;
    file.write_all(text.as_bytes())?;
    *len += text.len() as u64;
    Ok(offset)
}

fn read_slot(
    file: &mut File,
    offset: u64,
    len: usize,
    buffer: &mut Vec<u8>,
) -> std::io::Result<()> {
    buffer.resize(len, 0);
    file.seek(SeekFrom::Start(offset))?;
    file.read_exact(buffer)
}

impl BatchOutput {
    pub fn create(out: &Path) -> std::io::Result<BatchOutput> {
        let open = |name| {
            std::fs::OpenOptions::new()
                .create(true)
                .truncate(true)
                .read(true)
                .write(true)
                .open(out.join(name))
        };
        Ok(BatchOutput {
            out: out.to_path_buf(),
            spools: Mutex::new(Spools {
                summary: open(SUMMARY_SPOOL)?,
                summary_len: 0,
                slots: BTreeMap::new(),
            }),
        })
    }

    /// Puts a finished run's entry on disk and returns the slim report to keep.
    pub fn add(&self, report: ScenarioReport) -> std::io::Result<ScenarioReport> {
        let entry = summary_entry(&report);
        let mut spools = self.spools.lock().unwrap_or_else(|e| e.into_inner());
        let s = &mut *spools;
        let summary_at = append(&mut s.summary, &mut s.summary_len, &entry)?;
        s.slots
            .insert(report.name.clone(), (summary_at, entry.len()));
        Ok(slim(report))
    }

    /// Writes summary.json and junit.xml for `reports` (the slim reports of every run) and
    /// removes the spools.
    pub fn finish(self, reports: &[ScenarioReport]) -> std::io::Result<()> {
        let mut spools = self.spools.into_inner().unwrap_or_else(|e| e.into_inner());
        let mut names: Vec<&String> = spools.slots.keys().collect();
        names.sort();
        let mut buffer = Vec::new();

        if names.is_empty() {
            std::fs::write(
                self.out.join("summary.json"),
                summary_json(reports, None, None),
            )?;
        } else {
            let (head, tail) = summary_frame(reports);
            let mut summary = BufWriter::new(File::create(self.out.join("summary.json"))?);
            summary.write_all(head.as_bytes())?;
            for (i, name) in names.iter().enumerate() {
                let (offset, len) = spools.slots[*name];
                read_slot(&mut spools.summary, offset, len, &mut buffer)?;
                if i > 0 {
                    summary.write_all(b",\n")?;
                }
                summary.write_all(&buffer)?;
            }
            summary.write_all(tail.as_bytes())?;
            summary.flush()?;
        }

        // The slim reports keep everything junit.xml shows.
        std::fs::write(self.out.join("junit.xml"), junit_xml(reports, None))?;
        drop(spools);
        std::fs::remove_file(self.out.join(SUMMARY_SPOOL))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::schema::Expectation;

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
            variant: sweep.then(|| crate::sweep::VariantInfo {
                sweep: "s".to_string(),
                index: 0,
                params: [("controller.kp".to_string(), serde_json::json!(100))].into(),
                metric: "peak_current_a".to_string(),
            }),
            compare: None,
            timing: None,
            faults: Some(crate::fault::FaultCounts {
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
        let mut slim: Vec<ScenarioReport> = [2, 0, 1]
            .iter()
            .map(|&i| output.add(all[i].clone()).unwrap())
            .collect();
        slim.sort_by(|x, y| x.name.cmp(&y.name));
        output.finish(&slim).unwrap();
        let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap();
        assert_eq!(read("summary.json"), summary_json(&all, None, None));
        assert_eq!(read("junit.xml"), junit_xml(&all, None));
        assert!(!dir.join(SUMMARY_SPOOL).exists());
        assert!(slim[0].description.is_empty() && slim[0].bounds.is_empty());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
