//! Builds everything the batch reports show, in two parts. Each run's share
//! ([`RunShare::of`]) is built on the worker right after that run: its recording is read back,
//! its plots drawn (decimated), its reference traces checked and what the paper claims need of
//! it taken; then the trace is dropped. At the end, [`build`] joins the shares in run order,
//! compares the metrics with the baseline and checks the claims. Writing the files is
//! [`write_outputs`].

use super::batch_report::{BatchReport, PaperSection, ScenarioFigures};
use super::error::{InputsError, NoClaims, ReportError};
use super::figures::{self, scenario_plots};
use super::paper;
use super::reference_traces;
use super::{html, junit, markdown, summary_json, ScenarioReport};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use stewart_exec::baseline::{self, BaselineComparison, BaselineFile, TraceCheck};
use stewart_exec::paper_claims::{self, ClaimData, ClaimsFile, DEFAULT_CLAIMS_FILE};
use stewart_exec::replay;
use stewart_record::readback;
use stewart_scenario::scenario::Scenario;
use stewart_scenario::signals::SignalId;

/// What the report needs to know besides the runs.
#[derive(Debug)]
pub struct ReportInputs {
    pub out_dir: PathBuf,
    /// The target of this batch as given (`sim`, `qemu`, `serial:/dev/ttyACM0`).
    pub target: String,
    pub baseline: Option<(PathBuf, BaselineFile)>,
    pub update_baseline: bool,
    /// The claims file and its content, or why there is none.
    pub claims: Result<(PathBuf, ClaimsFile), NoClaims>,
}

/// One run's share of the report: only its small products (drawn plots, whose files are
/// written, trace check results, the few full signals the paper claims name), never the trace.
#[derive(Debug, Default)]
pub struct RunShare {
    pub figures: ScenarioFigures,
    /// Its reference-trace checks against the baseline (none when the baseline is rewritten).
    pub traces: Vec<TraceCheck>,
    /// What the paper claims need of this run.
    pub claim_data: ClaimData,
    /// Files that could not be written: its plots, its reference traces (`--update-baseline`).
    pub errors: Vec<ReportError>,
}

/// Every signal the share of run `scenario` reads from its recording besides `t` — the
/// plots', the baseline trace checks' (or the reference traces rewritten), the paper claims'
/// and the replay's, each as its reader states — and so all that the read-back keeps.
pub fn signals_read(scenario: &str, inputs: &ReportInputs) -> Vec<SignalId> {
    let mut signals: Vec<SignalId> = figures::signals_read().collect();
    if let Some((_, file)) = &inputs.baseline {
        signals.extend(baseline::signals_read(file, scenario));
    }
    if let Ok((_, claims)) = &inputs.claims {
        signals.extend(claims.signals_read(scenario));
        if claims.replayed_scenarios().contains(scenario) {
            signals.extend(replay::signals_read());
        }
    }
    signals
}

impl RunShare {
    /// Reads the run's recording `<out>/<name>.mcap` back and builds its share of the report.
    /// `scenario` is the run's resolved scenario (the HIL claim replays its voltages through
    /// a fresh plant of it); `None` when it could not be resolved. An unreadable recording, or
    /// a panic while building, becomes the run's note and never reaches the other runs.
    pub fn of(
        report: &ScenarioReport,
        scenario: Option<&Scenario>,
        inputs: &ReportInputs,
    ) -> RunShare {
        RunShare::isolated(report, inputs, || match scenario {
            Some(scenario) => RunShare::from_recording(report, scenario, inputs),
            None => RunShare::without_recording(
                report,
                "no recording: the scenario could not be resolved",
                inputs,
            ),
        })
    }

    /// Runs `build`; a panic in it becomes the run's note, as if it had no recording.
    fn isolated(
        report: &ScenarioReport,
        inputs: &ReportInputs,
        build: impl FnOnce() -> RunShare,
    ) -> RunShare {
        catch_unwind(AssertUnwindSafe(build)).unwrap_or_else(|panic| {
            let what = stewart_scenario::error::panic_message(&*panic);
            RunShare::without_recording(
                report,
                &format!("no report of this run: internal error (panic): {what}"),
                inputs,
            )
        })
    }

    fn from_recording(
        report: &ScenarioReport,
        scenario: &Scenario,
        inputs: &ReportInputs,
    ) -> RunShare {
        let path = inputs.out_dir.join(format!("{}.mcap", report.name));
        if !path.exists() {
            return RunShare::unrecorded(report, inputs);
        }
        let signals = signals_read(&report.name, inputs);
        let recording = match readback::read(&path, signals) {
            Ok(r) => r,
            Err(why) => return RunShare::without_recording(report, &why.to_string(), inputs),
        };
        let mut share = RunShare::default();
        if let Some((baseline_path, file)) = &inputs.baseline {
            if inputs.update_baseline {
                share.errors.extend(
                    reference_traces::write_traces(
                        file,
                        baseline_path,
                        &report.name,
                        &recording.trace,
                    )
                    .err(),
                );
            } else {
                share.traces =
                    baseline::check_traces(file, baseline_path, &report.name, &recording.trace);
            }
        }
        if let Ok((_, claims)) = &inputs.claims {
            let target = recording
                .metadata
                .get("target")
                .map_or(report.target.as_str(), String::as_str);
            paper_claims::gather(
                claims,
                &mut share.claim_data,
                &report.name,
                target,
                &recording.trace,
                || replay::replay(scenario, &recording.trace),
            );
        }
        let plots_dir = inputs.out_dir.join("plots");
        let drawn = stewart_scenario::atomic_file::create_dir(&plots_dir)
            .map_err(ReportError::create_dir(&plots_dir))
            .and_then(|()| {
                scenario_plots(&report.name, &recording.trace)
                    .iter()
                    .map(|plot| plot.draw(&plots_dir))
                    .collect()
            });
        match drawn {
            Ok(plots) => share.figures.plots = plots,
            Err(e) => share.errors.push(e),
        }
        share
    }

    /// The share of a run that was not recorded (`--no-record`): a recording of an earlier
    /// batch in the output directory is not this run's.
    pub fn unrecorded(report: &ScenarioReport, inputs: &ReportInputs) -> RunShare {
        RunShare::without_recording(
            report,
            "no recording (run without --no-record to get plots and trace checks)",
            inputs,
        )
    }

    /// The share of a run without a readable recording (`why`): no plots, and its reference
    /// traces (if the baseline has any) failed as not compared.
    fn without_recording(report: &ScenarioReport, why: &str, inputs: &ReportInputs) -> RunShare {
        let traces = match (&inputs.baseline, inputs.update_baseline) {
            (Some((baseline_path, file)), false) => {
                baseline::unchecked_traces(file, baseline_path, &report.name, why)
            }
            _ => vec![],
        };
        RunShare {
            figures: ScenarioFigures {
                plots: vec![],
                note: Some(why.to_string()),
            },
            traces,
            ..RunShare::default()
        }
    }
}

/// The cross-run part of the report: joins the runs' shares (aligned with `reports`), compares
/// the metrics with the baseline and checks the paper claims. Returns the report and the
/// shares' errors.
pub fn build<'a>(
    reports: &'a [ScenarioReport],
    shares: Vec<RunShare>,
    inputs: &ReportInputs,
) -> (BatchReport<'a>, Vec<ReportError>) {
    let mut figures = Vec::with_capacity(reports.len());
    let mut claim_data = ClaimData::default();
    let mut traces = Vec::new();
    let mut errors = Vec::new();
    for share in shares {
        figures.push(share.figures);
        traces.extend(share.traces);
        claim_data.absorb(share.claim_data);
        errors.extend(share.errors);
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
        Ok((path, claims)) => Ok(PaperSection {
            file: path.display().to_string(),
            claims: paper_claims::evaluate(claims, &claim_data, &inputs.target),
            plots: paper::plots(claims, &claim_data),
        }),
        Err(why) => Err(why.clone()),
    };
    let batch = BatchReport {
        reports,
        target: inputs.target.clone(),
        figures,
        paper,
        baseline,
    };
    (batch, errors)
}

fn write(path: &Path, text: &str) -> Result<(), ReportError> {
    stewart_scenario::atomic_file::write(path, text).map_err(ReportError::write(path))
}

/// Writes `summary.json`, `junit.xml`, `report.md`, `report.html` and the claims' plots to
/// the output directory, and the baseline file when it is being updated.
pub fn write_outputs(batch: &BatchReport, inputs: &ReportInputs) -> Result<(), ReportError> {
    let out = &inputs.out_dir;
    write(
        &out.join("summary.json"),
        &summary_json(
            batch.reports,
            batch.baseline.as_ref(),
            batch.paper.as_ref().ok().map(|p| p.claims.as_slice()),
        ),
    )?;
    write(
        &out.join("junit.xml"),
        &junit::junit_xml(batch.reports, batch.baseline.as_ref()),
    )?;
    // The scenarios' plots were written with their shares; the claims' plots span runs.
    let plots_dir = out.join("plots");
    stewart_scenario::atomic_file::create_dir(&plots_dir)
        .map_err(ReportError::create_dir(&plots_dir))?;
    if let Ok(paper) = &batch.paper {
        for plot in paper.plots.iter().flatten() {
            plot.write_svg(&plots_dir)?;
        }
    }
    write(&out.join("report.md"), &markdown::render(batch))?;
    write(&out.join("report.html"), &html::render(batch))?;
    if let (true, Some((path, file))) = (inputs.update_baseline, &inputs.baseline) {
        let updated = baseline::updated(file.clone(), path, batch.reports);
        write(path, &updated.to_json())?;
    }
    Ok(())
}

/// Reads the baseline and the claims file before anything runs, so that bad input stops the
/// batch early. A missing baseline is an error unless it is being created
/// (`--update-baseline`); a missing default claims file only leaves the paper section empty.
pub fn load_inputs(
    out_dir: &Path,
    target: &str,
    baseline: Option<&Path>,
    update_baseline: bool,
    claims: Option<&Path>,
) -> Result<ReportInputs, InputsError> {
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
                Err(NoClaims)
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

/// Builds and writes every report of the batch from the runs' shares (aligned with
/// `reports`). Returns whether the baseline comparison failed; an error when a file could not
/// be written (the other files are written all the same when a share failed).
pub fn report_batch(
    reports: &[ScenarioReport],
    shares: Vec<RunShare>,
    inputs: &ReportInputs,
) -> Result<bool, ReportError> {
    let (batch, mut errors) = build(reports, shares, inputs);
    if let Err(e) = write_outputs(&batch, inputs) {
        errors.push(e);
    }
    if let Some(b) = &batch.baseline {
        for line in b.failures().map(|f| f.message.as_str()).chain(
            b.traces
                .iter()
                .filter(|t| !t.pass)
                .map(|t| t.message.as_str()),
        ) {
            outln!("baseline ✗ {line}");
        }
        if b.updated {
            outln!("baseline {} updated from this run", b.file);
        } else {
            let failures = b.failures().count() + b.traces.iter().filter(|t| !t.pass).count();
            outln!(
                "baseline {}: {} metric(s) and {} trace(s) compared, {failures} failure(s)",
                b.file,
                b.compared_metrics,
                b.traces.len()
            );
        }
    }
    if errors.is_empty() {
        Ok(batch.baseline_failed())
    } else {
        Err(ReportError::Several(errors))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use stewart_exec::execute::{run_scenario, RunOptions};
    use stewart_exec::observer::RunObserver;
    use stewart_exec::target::sim::SimLink;
    use stewart_record::run_recorder::RunRecorder;
    use stewart_scenario::signals::{SignalGroup, SignalId};

    /// A fresh scratch directory for one test.
    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("stewart-share-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// Runs Fig. 4 (open loop, constant 1 V) on the sim target, recorded into `out`.
    fn recorded_fig4(out: &Path) -> (Scenario, ScenarioReport) {
        let file = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenarios/fig4_constant_voltage.yaml");
        let scenario = stewart_scenario::scenario::load(&file).unwrap();
        let options = RunOptions {
            target_name: "sim".to_string(),
            pacing: stewart_protocol::Pacing::Lockstep,
            baud: 115_200,
            pipelined: false,
        };
        let mut link = SimLink::new(scenario.controller_period_s);
        let report = run_scenario(&scenario, &mut link, &options, |scheduling| {
            let recorder = RunRecorder::open(&scenario, out, &options, scheduling)?;
            Ok(vec![Box::new(recorder) as Box<dyn RunObserver>])
        })
        .unwrap();
        (scenario, report)
    }

    /// Claims on Fig. 4: it rises by ≥ 5 mm, and the open-loop replay of its recorded voltages
    /// gives its poses (an open-loop run is its own replay).
    const CLAIMS: &str = "claims:\n  - id: rises\n    title: t\n    paper: p\n    checks:\n      - criterion: rises\n        change: {scenario: fig4_constant_voltage, signal: pose.z, min: 0.005}\n      - criterion: replays\n        replay: {scenario: fig4_constant_voltage, max_abs_position_m: 1.0e-12, max_abs_angle_rad: 1.0e-12}\n";

    /// A baseline whose scenario `name` has one reference trace of pose.z at `csv`.
    fn baseline_with_trace(name: &str, csv: &str) -> BaselineFile {
        let mut file = BaselineFile::default();
        file.scenarios.insert(
            name.to_string(),
            baseline::BaselineScenario {
                file: "x.yaml".into(),
                metrics: Default::default(),
                target: "sim".into(),
                tolerances: Default::default(),
                traces: vec![baseline::TraceSpec {
                    file: csv.into(),
                    max_lag_s: 0.0,
                    signal: "pose.z".into(),
                    tolerance: 1e-9,
                }],
            },
        );
        file
    }

    #[test]
    fn an_unreadable_recording_is_that_run_s_note_and_the_other_run_keeps_its_report() {
        let out = scratch("unreadable");
        let (scenario, report) = recorded_fig4(&out);
        let mut broken = report.clone();
        broken.name = "broken".into();
        std::fs::write(out.join("broken.mcap"), b"not an mcap file").unwrap();
        let inputs = ReportInputs {
            out_dir: out.clone(),
            target: "sim".into(),
            baseline: Some((
                out.join("baseline.json"),
                baseline_with_trace("broken", "traces/broken_z.csv"),
            )),
            update_baseline: false,
            claims: Ok((
                out.join("claims.yaml"),
                serde_saphyr::from_str(CLAIMS).unwrap(),
            )),
        };
        let shares = vec![
            RunShare::of(&report, Some(&scenario), &inputs),
            RunShare::of(&broken, Some(&scenario), &inputs),
        ];
        let good = &shares[0];
        assert_eq!(good.figures.note, None);
        // Pose z (the only moving axis), leg lengths, currents, voltages, position error.
        let stems: Vec<&str> = good
            .figures
            .plots
            .iter()
            .map(|p| p.file_stem.as_str())
            .collect();
        assert_eq!(
            stems,
            [
                "fig4_constant_voltage_pose_z",
                "fig4_constant_voltage_leg_lengths",
                "fig4_constant_voltage_currents",
                "fig4_constant_voltage_voltages",
                "fig4_constant_voltage_error_position"
            ]
        );
        // Each plot's file is written; report.html gets its element with a unique clip id.
        for plot in &good.figures.plots {
            let file = out.join("plots").join(format!("{}.svg", plot.file_stem));
            let svg = std::fs::read_to_string(&file).unwrap();
            assert!(svg.starts_with("<?xml") && svg.contains("clip-path=\"url(#plot-area)\""));
            let clip = format!("clip-path=\"url(#clip-{})\"", plot.file_stem);
            assert!(plot.svg_element.contains(&clip), "{}", plot.file_stem);
        }
        // The claims keep the full pose.z series: one point per recorded sample.
        let z = &good.claim_data.series[&("fig4_constant_voltage".into(), "pose.z".into())];
        assert_eq!(z.len(), report.samples);
        assert_eq!(good.claim_data.targets["fig4_constant_voltage"], "sim");
        let bad = &shares[1];
        let note = bad.figures.note.as_deref().unwrap();
        assert!(
            note.contains("broken.mcap") && note.contains("not a readable MCAP"),
            "{note}"
        );
        assert!(bad.figures.plots.is_empty() && bad.claim_data.series.is_empty());
        assert_eq!(bad.traces.len(), 1);
        assert!(!bad.traces[0].pass && bad.traces[0].detail.starts_with("not compared"));

        let reports = [report, broken];
        let (batch, errors) = build(&reports, shares, &inputs);
        assert!(errors.is_empty(), "{errors:?}");
        assert_eq!(batch.figures.len(), 2);
        assert_eq!(batch.figures[0].plots.len(), 5);
        assert!(batch.figures[1].note.is_some());
        assert!(
            batch.baseline_failed(),
            "the unchecked trace fails the baseline"
        );
        let claims = &batch.paper.as_ref().unwrap().claims;
        assert_eq!(
            claims[0].verdict,
            paper_claims::ClaimVerdict::Holds,
            "{claims:?}"
        );
        let _ = std::fs::remove_dir_all(&out);
    }

    #[test]
    fn a_share_reads_only_the_signals_its_readers_state() {
        let out = scratch("stated");
        let (scenario, report) = recorded_fig4(&out);
        // Every kind of claim and a reference trace of signals no plot draws: a signal read
        // but not stated would panic, and the panic would become the run's note.
        let claims = concat!(
            "claims:\n  - id: all\n    title: t\n    paper: p\n",
            "    plot: {signal: pose_rate.z, scenarios: [fig4_constant_voltage], difference: true}\n",
            "    checks:\n",
            "      - {criterion: m, monotonic: {scenario: fig4_constant_voltage, signal: leg_rate.1, direction: increasing}}\n",
            "      - {criterion: c, change: {scenario: fig4_constant_voltage, signal: energy.electrical_in}}\n",
            "      - {criterion: d, difference: {a: fig4_constant_voltage, b: fig4_constant_voltage, signal: force.2, max_abs: 0.0}}\n",
            "      - {criterion: r, terminal_rate: {scenario: fig4_constant_voltage, signal: measured_leg.3, last_fraction: 0.5}}\n",
            "      - {criterion: h, replay: {scenario: fig4_constant_voltage, max_abs_position_m: 1.0e-12, max_abs_angle_rad: 1.0e-12}}\n",
        );
        let mut file = baseline_with_trace(&report.name, "traces/z.csv");
        let traces = &mut file.scenarios.get_mut(&report.name).unwrap().traces;
        let mut rate = traces[0].clone();
        rate.signal = "leg_error.5".into();
        rate.file = "traces/leg_error.csv".into();
        traces.push(rate);
        let inputs = |update_baseline| ReportInputs {
            out_dir: out.clone(),
            target: "sim".into(),
            baseline: Some((out.join("baseline.json"), file.clone())),
            update_baseline,
            claims: Ok((
                out.join("claims.yaml"),
                serde_saphyr::from_str(claims).unwrap(),
            )),
        };
        let written = RunShare::of(&report, Some(&scenario), &inputs(true));
        assert_eq!(written.figures.note, None);
        assert!(written.errors.is_empty(), "{:?}", written.errors);
        let inputs = inputs(false);
        let checked = RunShare::of(&report, Some(&scenario), &inputs);
        assert_eq!(checked.figures.note, None);
        assert_eq!(checked.figures.plots.len(), 5);
        assert_eq!(checked.traces.len(), 2);
        assert!(
            checked.traces.iter().all(|t| t.pass),
            "{:?}",
            checked.traces
        );
        assert_eq!(checked.claim_data.series.len(), 6);
        assert!(checked.claim_data.replays["fig4_constant_voltage"].is_ok());
        // And no more than they state: well below the recording's 85 columns.
        let mut columns: Vec<usize> = signals_read(&report.name, &inputs)
            .iter()
            .map(|s| s.column())
            .collect();
        columns.sort_unstable();
        columns.dedup();
        // The plots: 6 groups of 6; the claims: 5 more; the reference traces: 1 more.
        assert_eq!(columns.len(), 36 + 5 + 1);
        let _ = std::fs::remove_dir_all(&out);
    }

    #[test]
    fn a_panic_while_building_a_share_becomes_that_run_s_note() {
        let out = scratch("panic");
        let (_, report) = recorded_fig4(&out);
        let inputs = ReportInputs {
            out_dir: out.clone(),
            target: "sim".into(),
            baseline: Some((
                out.join("baseline.json"),
                baseline_with_trace(&report.name, "z.csv"),
            )),
            update_baseline: false,
            claims: Err(NoClaims),
        };
        let share = RunShare::isolated(&report, &inputs, || panic!("plot of nothing"));
        let note = share.figures.note.as_deref().unwrap();
        assert!(
            note.contains("internal error (panic): plot of nothing"),
            "{note}"
        );
        assert_eq!(share.traces.len(), 1);
        assert!(!share.traces[0].pass);
        let _ = std::fs::remove_dir_all(&out);
    }

    #[test]
    fn a_reference_trace_that_cannot_be_written_is_an_error_and_the_plots_stay() {
        let out = scratch("update");
        let (scenario, report) = recorded_fig4(&out);
        // `blocked` is a file, so `blocked/z.csv` cannot be created.
        std::fs::write(out.join("blocked"), "").unwrap();
        let good_csv = "traces/z.csv";
        let mut file = baseline_with_trace(&report.name, "blocked/z.csv");
        let inputs = |file: BaselineFile| ReportInputs {
            out_dir: out.clone(),
            target: "sim".into(),
            baseline: Some((out.join("baseline.json"), file)),
            update_baseline: true,
            claims: Err(NoClaims),
        };
        let share = RunShare::of(&report, Some(&scenario), &inputs(file.clone()));
        assert_eq!(share.errors.len(), 1, "{share:?}");
        assert!(share.errors[0].to_string().contains("blocked"), "{share:?}");
        assert_eq!(share.figures.plots.len(), 5);
        // Written where it can be: the CSV has the recorded pose.z, one row per sample.
        file.scenarios.get_mut(&report.name).unwrap().traces[0].file = good_csv.into();
        let share = RunShare::of(&report, Some(&scenario), &inputs(file));
        assert!(share.errors.is_empty(), "{share:?}");
        let reference = stewart_exec::trace_compare::read_csv(&out.join(good_csv)).unwrap();
        let recorded =
            readback::read(&out.join("fig4_constant_voltage.mcap"), SignalId::all()).unwrap();
        let z: Vec<(f64, f64)> = recorded
            .trace
            .series(SignalId::new(SignalGroup::Pose, 2))
            .collect();
        assert_eq!(reference.len(), report.samples);
        assert_eq!(reference, z);
        let _ = std::fs::remove_dir_all(&out);
    }
}
