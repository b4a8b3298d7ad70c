//! Builds everything the batch reports show, after the runs: reads each recording back (one at
//! a time, so memory stays that of one run), draws its plots (decimated), checks its reference
//! traces and gathers what the paper claims need; then compares the metrics with the baseline
//! and checks the claims. Writing the files is [`write_outputs`].

use super::baseline::{self, BaselineComparison, BaselineFile};
use super::figures::{scenario_plots, NamedPlot};
use super::paper::{self, ClaimData, ClaimOutcome, ClaimsFile};
use super::{html, junit, markdown, readback, replay, summary_json, ScenarioReport};
use crate::scenario::Scenario;
use std::path::{Path, PathBuf};

/// What the report needs to know besides the runs.
#[derive(Debug)]
pub struct ReportInputs {
    pub out_dir: PathBuf,
    /// The target of this batch as given (`sim`, `qemu`, `serial:/dev/ttyACM0`).
    pub target: String,
    pub baseline: Option<(PathBuf, BaselineFile)>,
    pub update_baseline: bool,
    /// The claims file and its content, or why there is none.
    pub claims: Result<(PathBuf, ClaimsFile), String>,
}

/// Per scenario: its plots, or why it has none.
#[derive(Debug)]
pub struct ScenarioFigures {
    pub plots: Vec<NamedPlot>,
    pub note: Option<String>,
}

/// Everything the markdown and HTML reports show.
#[derive(Debug)]
pub struct BatchReport<'a> {
    pub reports: &'a [ScenarioReport],
    pub target: String,
    /// Aligned with `reports`.
    pub figures: Vec<ScenarioFigures>,
    /// The claims file as given and the claims' outcomes, or why there are none.
    pub paper: Result<(String, Vec<ClaimOutcome>), String>,
    pub baseline: Option<BaselineComparison>,
}

impl BatchReport<'_> {
    /// Whether the baseline comparison failed (drift, missing metric or trace).
    pub fn baseline_failed(&self) -> bool {
        self.baseline
            .as_ref()
            .is_some_and(|b| !b.updated && (b.has_failures() || b.traces.iter().any(|t| !t.pass)))
    }
}

/// Reads the recordings back and builds the report. `scenarios` is aligned with `reports`.
pub fn build<'a>(
    reports: &'a [ScenarioReport],
    scenarios: &[Scenario],
    inputs: &ReportInputs,
) -> Result<BatchReport<'a>, String> {
    let mut figures = Vec::with_capacity(reports.len());
    let mut claim_data = ClaimData::default();
    let mut traces = Vec::new();
    for (report, scenario) in reports.iter().zip(scenarios) {
        let path = inputs.out_dir.join(format!("{}.mcap", report.name));
        let recording = if path.exists() {
            readback::read(&path)
        } else {
            Err("no recording (run without --no-record to get plots and trace checks)".to_string())
        };
        let recording = match recording {
            Ok(r) => r,
            Err(why) => {
                if let (Some((baseline_path, file)), false) =
                    (&inputs.baseline, inputs.update_baseline)
                {
                    traces.extend(baseline::unchecked_traces(
                        file,
                        baseline_path,
                        &report.name,
                        &why,
                    ));
                }
                figures.push(ScenarioFigures {
                    plots: vec![],
                    note: Some(why),
                });
                continue;
            }
        };
        let target = recording
            .metadata
            .get("target")
            .cloned()
            .unwrap_or_else(|| report.target.clone());
        if let Some((baseline_path, file)) = &inputs.baseline {
            if inputs.update_baseline {
                baseline::write_traces(file, baseline_path, &report.name, &recording.trace)?;
            } else {
                traces.extend(baseline::check_traces(
                    file,
                    baseline_path,
                    &report.name,
                    &recording.trace,
                ));
            }
        }
        if let Ok((_, claims)) = &inputs.claims {
            paper::gather(
                claims,
                &mut claim_data,
                &report.name,
                &target,
                &recording.trace,
                || replay::replay(scenario, &recording.trace),
            );
        }
        figures.push(ScenarioFigures {
            plots: scenario_plots(&report.name, &recording.trace),
            note: None,
        });
    }
    let baseline = inputs.baseline.as_ref().map(|(path, file)| {
        let (compared_metrics, findings) = baseline::compare_metrics(file, path, reports);
        BaselineComparison {
            file: path.display().to_string(),
            compared_metrics,
            findings,
            traces,
            updated: inputs.update_baseline,
        }
    });
    let paper = match &inputs.claims {
        Ok((path, claims)) => Ok((
            path.display().to_string(),
            paper::evaluate(claims, &claim_data, &inputs.target),
        )),
        Err(why) => Err(why.clone()),
    };
    Ok(BatchReport {
        reports,
        target: inputs.target.clone(),
        figures,
        paper,
        baseline,
    })
}

fn write(path: &Path, text: &str) -> Result<(), String> {
    std::fs::write(path, text).map_err(|e| format!("{}: cannot write: {e}", path.display()))
}

/// Writes `summary.json`, `junit.xml`, `report.md`, `report.html` and `plots/*.svg` to the
/// output directory, and the baseline file when it is being updated.
pub fn write_outputs(batch: &BatchReport, inputs: &ReportInputs) -> Result<(), String> {
    let out = &inputs.out_dir;
    write(
        &out.join("summary.json"),
        &summary_json(
            batch.reports,
            batch.baseline.as_ref(),
            batch.paper.as_ref().ok().map(|p| p.1.as_slice()),
        ),
    )?;
    write(
        &out.join("junit.xml"),
        &junit::junit_xml(batch.reports, batch.baseline.as_ref()),
    )?;
    let plots_dir = out.join("plots");
    std::fs::create_dir_all(&plots_dir)
        .map_err(|e| format!("{}: cannot create: {e}", plots_dir.display()))?;
    let all_plots = batch.figures.iter().flat_map(|f| f.plots.iter()).chain(
        batch
            .paper
            .as_ref()
            .into_iter()
            .flat_map(|(_, claims)| claims.iter().flat_map(|c| c.plots.iter())),
    );
    for plot in all_plots {
        write(
            &plots_dir.join(format!("{}.svg", plot.file_stem)),
            &plot.plot.to_svg(),
        )?;
    }
    write(&out.join("report.md"), &markdown::render(batch))?;
    write(&out.join("report.html"), &html::render(batch))?;
    if let (true, Some((path, file))) = (inputs.update_baseline, &inputs.baseline) {
        let updated = baseline::updated(file.clone(), path, batch.reports);
        write(path, &updated.to_json())?;
    }
    Ok(())
}

/// Where the paper claims are read from when `--paper-claims` is not given.
pub const DEFAULT_CLAIMS_FILE: &str = "reports/paper_claims.yaml";

/// Reads the baseline and the claims file before anything runs, so that bad input stops the
/// batch early. A missing baseline is an error unless it is being created
/// (`--update-baseline`); a missing default claims file only leaves the paper section empty.
pub fn load_inputs(
    out_dir: &Path,
    target: &str,
    baseline: Option<&Path>,
    update_baseline: bool,
    claims: Option<&Path>,
) -> Result<ReportInputs, String> {
    let baseline = match baseline {
        None => None,
        Some(path) if update_baseline && !path.exists() => {
            Some((path.to_path_buf(), BaselineFile::default()))
        }
        Some(path) => Some((path.to_path_buf(), BaselineFile::load(path)?)),
    };
    let claims = match claims {
        Some(path) => Ok((path.to_path_buf(), ClaimsFile::load(path)?)),
        None => {
            let path = Path::new(DEFAULT_CLAIMS_FILE);
            if path.exists() {
                Ok((path.to_path_buf(), ClaimsFile::load(path)?))
            } else {
                Err(format!(
                    "No paper claims: {DEFAULT_CLAIMS_FILE} not found (run from the repository root or pass --paper-claims)."
                ))
            }
        }
    };
    Ok(ReportInputs {
        out_dir: out_dir.to_path_buf(),
        target: target.to_string(),
        baseline,
        update_baseline,
        claims,
    })
}

/// Builds and writes every report of the batch. Returns whether the baseline comparison
/// failed.
pub fn report_batch(
    reports: &[ScenarioReport],
    scenarios: &[Scenario],
    inputs: &ReportInputs,
) -> Result<bool, String> {
    let batch = build(reports, scenarios, inputs)?;
    write_outputs(&batch, inputs)?;
    if let Some(b) = &batch.baseline {
        for line in b.failures().map(|f| f.message.as_str()).chain(
            b.traces
                .iter()
                .filter(|t| !t.pass)
                .map(|t| t.message.as_str()),
        ) {
            println!("baseline ✗ {line}");
        }
        if b.updated {
            println!("baseline {} updated from this run", b.file);
        } else {
            let failures = b.failures().count() + b.traces.iter().filter(|t| !t.pass).count();
            println!(
                "baseline {}: {} metric(s) and {} trace(s) compared, {failures} failure(s)",
                b.file,
                b.compared_metrics,
                b.traces.len()
            );
        }
    }
    Ok(batch.baseline_failed())
}
