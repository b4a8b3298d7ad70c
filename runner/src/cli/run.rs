//! `stewart-run [OPTIONS] <SCENARIO>...`: run scenarios in parallel, record them, judge them.

use super::{expand_scenario_args, EXIT_BAD_INPUT, EXIT_FAILED, EXIT_PASSED};
use crate::execute::{integrator_name, run_scenario, RunOptions};
use crate::progress::Progress;
use crate::report::{junit_xml, summary_json, verdict_table, ScenarioReport, Verdict};
use crate::scenario::{self, Scenario};
use crate::target::{self, TargetOptions, TargetSpec};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Scenario files or glob patterns (quote globs to let stewart-run expand them).
    #[arg(required = true, value_name = "SCENARIO")]
    pub scenarios: Vec<String>,

    /// Where the controller runs: `sim` (in-process), `qemu` (the firmware in QEMU's
    /// mps2-an505) or `serial:<path>` (a board, e.g. serial:/dev/ttyACM0).
    #[arg(long, default_value = "sim", value_name = "TARGET", value_parser = parse_target)]
    pub target: TargetSpec,

    /// Baud rate of the serial link (qemu and serial targets).
    #[arg(long, default_value_t = 115_200, value_name = "BAUD")]
    pub baud: u32,

    /// Firmware ELF for the qemu target.
    #[arg(long, value_name = "ELF")]
    pub firmware: Option<PathBuf>,

    /// Output directory for <scenario>.mcap, summary.json and junit.xml.
    #[arg(long, default_value = "runs", value_name = "DIR")]
    pub out: PathBuf,

    /// Scenarios run at once (default: the number of cores; the serial and qemu targets run
    /// one at a time).
    #[arg(long, short = 'j', value_name = "N", value_parser = clap::value_parser!(u16).range(1..))]
    pub jobs: Option<u16>,

    /// Run only shard K of N (1-based) of the sorted scenario list, e.g. `--shard 2/4`.
    #[arg(long, value_name = "K/N", value_parser = parse_shard)]
    pub shard: Option<(usize, usize)>,

    /// No progress output on stderr (the verdict table still goes to stdout).
    #[arg(long, short = 'q')]
    pub quiet: bool,

    /// Do not write MCAP recordings (summary.json and junit.xml are still written); for
    /// benchmarking the simulation alone.
    #[arg(long)]
    pub no_record: bool,

    /// Stream each scenario to the Rerun viewer while it runs, one recording per scenario:
    /// `--rerun-live` spawns `rerun` (or uses the one on 127.0.0.1:9876),
    /// `--rerun-live=HOST:PORT` connects to a running viewer.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, require_equals = true, default_missing_value = crate::viz::live::SPAWN)]
    pub rerun_live: Option<String>,

    /// Serve the runs live to Foxglove on ws://127.0.0.1:PORT (default 8765), the same topics as
    /// the MCAP; waits for Foxglove to connect, then runs the scenarios one at a time in real time.
    #[arg(long, value_name = "PORT", num_args = 0..=1, require_equals = true, default_missing_value = "8765")]
    pub foxglove_live: Option<u16>,
}

fn parse_target(text: &str) -> Result<TargetSpec, String> {
    text.parse()
}

fn parse_shard(text: &str) -> Result<(usize, usize), String> {
    let usage = || format!("`{text}` is not K/N with 1 ≤ K ≤ N, e.g. 1/4");
    let (k, n) = text.split_once('/').ok_or_else(usage)?;
    let k: usize = k.trim().parse().map_err(|_| usage())?;
    let n: usize = n.trim().parse().map_err(|_| usage())?;
    if k == 0 || n == 0 || k > n {
        return Err(usage());
    }
    Ok((k, n))
}

pub fn execute(args: &RunArgs) -> u8 {
    let mut files = match expand_scenario_args(&args.scenarios) {
        Ok(files) => files,
        Err(message) => {
            eprintln!("error: {message}");
            return EXIT_BAD_INPUT;
        }
    };
    if let Some((k, n)) = args.shard {
        files = files
            .into_iter()
            .enumerate()
            .filter(|(i, _)| i % n == k - 1)
            .map(|(_, f)| f)
            .collect();
    }
    // Check everything before running anything.
    let mut scenarios = Vec::new();
    let mut bad_input = false;
    for file in &files {
        match scenario::load(file) {
            Ok(s) => scenarios.push(s),
            Err(e) => {
                eprintln!("{e}");
                bad_input = true;
            }
        }
    }
    for (i, s) in scenarios.iter().enumerate() {
        if let Some(other) = scenarios[..i].iter().find(|o| o.name == s.name) {
            eprintln!(
                "{}: error: scenario name `{}` is also used by {}\n  help: give one of them another `name:` (it names <out>/<name>.mcap)",
                s.file.display(),
                s.name,
                other.file.display()
            );
            bad_input = true;
        }
    }
    if bad_input {
        return EXIT_BAD_INPUT;
    }
    let target_options = TargetOptions {
        spec: args.target.clone(),
        baud: args.baud,
        firmware: args.firmware.clone(),
    };
    if let Err(e) = target::check_available(&target_options) {
        eprintln!("error: {e}");
        return EXIT_BAD_INPUT;
    }
    if let Err(e) = std::fs::create_dir_all(&args.out) {
        eprintln!(
            "{}: error: cannot create the output directory: {e}",
            args.out.display()
        );
        return EXIT_BAD_INPUT;
    }

    let live = match crate::viz::live::LiveOptions::from_args(
        args.rerun_live.as_deref(),
        args.foxglove_live,
    ) {
        Ok(live) => live,
        Err(message) => {
            eprintln!("error: {message}");
            return EXIT_BAD_INPUT;
        }
    };
    let jobs = if args.target.is_parallel() && !live.needs_sequential_runs() {
        args.jobs.map_or_else(
            || std::thread::available_parallelism().map_or(1, |n| n.get()),
            usize::from,
        )
    } else {
        1
    };
    let pool = match rayon::ThreadPoolBuilder::new().num_threads(jobs).build() {
        Ok(pool) => pool,
        Err(e) => {
            eprintln!("error: cannot start {jobs} worker threads: {e}");
            return EXIT_BAD_INPUT;
        }
    };
    let options = RunOptions {
        out_dir: args.out.clone(),
        record: !args.no_record,
        target_name: args.target.to_string(),
        live,
    };
    let progress = Progress::new(args.quiet, scenarios.len());
    let started = Instant::now();
    let reports = run_longest_first(&pool, jobs, &scenarios, |s| {
        run_isolated(s, &target_options, &options, &progress)
    });
    progress.close();
    let batch_wall_s = started.elapsed().as_secs_f64();

    let mut exit = EXIT_PASSED;
    for (name, text) in [
        ("summary.json", summary_json(&reports)),
        ("junit.xml", junit_xml(&reports)),
    ] {
        let path = args.out.join(name);
        if let Err(e) = std::fs::write(&path, text) {
            eprintln!("{}: error: cannot write: {e}", path.display());
            exit = EXIT_BAD_INPUT;
        }
    }
    print!("{}", verdict_table(&reports));
    options.live.finish_batch();
    println!(
        "batch wall time {batch_wall_s:.3} s with {jobs} job(s); outputs in {}",
        args.out.display()
    );
    if exit != EXIT_PASSED || reports.iter().any(|r| r.verdict == Verdict::Error) {
        EXIT_BAD_INPUT
    } else if reports.iter().all(|r| r.verdict.is_success()) {
        EXIT_PASSED
    } else {
        EXIT_FAILED
    }
}

/// Relative cost of a scenario: plant-step evaluations of the dynamics over the run.
fn estimated_cost(scenario: &Scenario) -> f64 {
    let evaluations_per_step = match scenario.integrator {
        stewart_model::Integrator::Rk4 => 4.0,
        stewart_model::Integrator::Euler | stewart_model::Integrator::Exponential => 1.0,
    };
    scenario.duration_s / scenario.plant_step_s * evaluations_per_step
}

/// Runs every scenario on `jobs` workers of `pool`, longest first (so that the batch is not
/// left waiting on one long run at the end), and returns the reports in input order.
fn run_longest_first(
    pool: &rayon::ThreadPool,
    jobs: usize,
    scenarios: &[Scenario],
    run: impl Fn(&Scenario) -> ScenarioReport + Sync,
) -> Vec<ScenarioReport> {
    let mut order: Vec<usize> = (0..scenarios.len()).collect();
    order.sort_by(|&a, &b| estimated_cost(&scenarios[b]).total_cmp(&estimated_cost(&scenarios[a])));
    let next = AtomicUsize::new(0);
    let reports: Mutex<Vec<Option<ScenarioReport>>> = Mutex::new(vec![None; scenarios.len()]);
    pool.scope(|scope| {
        for _ in 0..jobs.min(scenarios.len()) {
            scope.spawn(|_| {
                while let Some(&index) = order.get(next.fetch_add(1, Ordering::Relaxed)) {
                    let report = run(&scenarios[index]);
                    reports.lock().unwrap_or_else(|e| e.into_inner())[index] = Some(report);
                }
            });
        }
    });
    reports
        .into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .into_iter()
        .map(|r| r.expect("every scenario ran"))
        .collect()
}

/// Runs one scenario so that an error or a panic becomes that scenario's `error` verdict and
/// never touches the others.
fn run_isolated(
    scenario: &Scenario,
    target: &TargetOptions,
    options: &RunOptions,
    progress: &Progress,
) -> ScenarioReport {
    let scenario_progress = progress.start(&scenario.name, scenario.period_count() + 1);
    let started = Instant::now();
    let result = catch_unwind(AssertUnwindSafe(|| {
        let mut link = target::connect(target, scenario.controller_period_s)
            .map_err(|e| crate::execute::RunError(e.to_string()))?;
        run_scenario(scenario, link.as_mut(), options, &scenario_progress)
    }));
    let mut report = match result {
        Ok(Ok(report)) => report,
        Ok(Err(error)) => error_report(scenario, options, error.0),
        Err(panic) => {
            let what = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown panic".to_string());
            error_report(scenario, options, format!("internal error (panic): {what}"))
        }
    };
    report.wall_time_s = started.elapsed().as_secs_f64();
    progress.finish(scenario_progress, &report);
    report
}

fn error_report(scenario: &Scenario, options: &RunOptions, error: String) -> ScenarioReport {
    ScenarioReport {
        name: scenario.name.clone(),
        file: scenario.file.display().to_string(),
        description: scenario.description.clone(),
        expect: scenario.expect,
        verdict: Verdict::Error,
        error: Some(format!("{}: {error}", scenario.file.display())),
        target: options.target_name.clone(),
        integrator: integrator_name(scenario),
        plant_step_s: scenario.plant_step_s,
        controller_period_s: scenario.controller_period_s,
        duration_s: scenario.duration_s,
        simulated_s: 0.0,
        samples: 0,
        bounds: vec![],
        metrics: None,
        wall_time_s: 0.0,
    }
}
