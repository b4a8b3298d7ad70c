//! `stewart-run [OPTIONS] <SCENARIO>...`: run scenarios in parallel, record them, judge them.

use crate::cli::exit::{CliError, Outcome};
use crate::cli::output_error::OutputError;
use crate::scenario_args::expand_scenario_args;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;
use stewart_exec::execute::{run_scenario, RunError, RunOptions};
use stewart_exec::observer::{ObserverError, Observers};
use stewart_exec::progress::Progress;
use stewart_exec::progress::ScenarioProgress;
use stewart_exec::run_report::Totals;
use stewart_exec::scheduling::Scheduling;
use stewart_exec::target::{self, TargetOptions, TargetSpec};
use stewart_protocol::Pacing;
use stewart_record::run_recorder::RunRecorder;
use stewart_report::batch_output::BatchOutput;
use stewart_report::{batch as report_batch, verdict_table, ScenarioReport, Verdict};
use stewart_scenario::plant::integrator_name;
use stewart_scenario::scenario::schema::LinkMode;
use stewart_scenario::scenario::Scenario;
use stewart_scenario::sweep::RunItem;
use stewart_viz::live::{LiveOptions, LiveRun};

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

    /// Firmware ELF for the qemu target (default: the one `bash ci/build-firmware.sh` builds,
    /// firmware/qemu-an505/target/thumbv8m.main-none-eabihf/release/stewart-fw-qemu-an505).
    #[arg(long, value_name = "ELF")]
    pub firmware: Option<PathBuf>,

    /// How the plant paces the loop on qemu and serial: `lockstep` (wait for each command;
    /// reproducible bit for bit) or `realtime` (a sample every controller period of wall time,
    /// the newest command applied, late ones counted as misses), in lockstep v1; `pipelined`
    /// (real time in the pipelined full-duplex mode of PROTOCOL.md §13: compact frames, each
    /// command applied one period after its sample) or `pipelined-lockstep` (the same mode and
    /// delay, paced in lockstep: reproducible bit for bit, on sim too). A scenario that declares
    /// `link: {mode: pipelined}` runs in that mode with `lockstep` or `realtime` as its pacing;
    /// `pipelined` and `pipelined-lockstep` force the mode on every scenario (one that declares
    /// `lockstep_v1` is then refused).
    #[arg(long, default_value = "lockstep", value_name = "PACING", value_parser = parse_pacing)]
    pub pacing: PacingChoice,

    /// On serial, run real-time scenarios whose period is shorter than one round trip on the
    /// wire at --baud (refused otherwise): every sample then misses, and the run counts the
    /// misses, the late commands and how far behind the link falls.
    #[arg(long)]
    pub allow_overrun: bool,

    /// Output directory for <scenario>.mcap, summary.json, junit.xml, report.md, report.html
    /// and plots/*.svg.
    #[arg(long, default_value = "runs", value_name = "DIR")]
    pub out: PathBuf,

    /// Scenarios run at once (default: the number of cores; at most the number of runs; qemu
    /// starts one QEMU per running scenario; a serial port runs one at a time); 1 to 1024.
    #[arg(long, short = 'j', value_name = "N", value_parser = clap::value_parser!(u16).range(1..=MAX_JOBS))]
    pub jobs: Option<u16>,

    /// Run only shard K of N (1-based) of the runs sorted by name (sweep variants included),
    /// e.g. `--shard 2/4`; `auto` reads it from STEWART_SHARD=K/N, a Slurm job array
    /// (SLURM_ARRAY_TASK_ID) or a Kubernetes Indexed Job (JOB_COMPLETION_INDEX). The shard
    /// writes shard.json (which batch, which shard, which attempt, finished or not); join the
    /// shards' outputs with `stewart-run merge`.
    #[arg(long, value_name = "K/N|auto", value_parser = crate::shard::parse_shard_arg)]
    pub shard: Option<crate::shard::ShardArg>,

    /// Number of shards for `--shard auto` where the environment does not say
    /// (Kubernetes Indexed Jobs: the Job's `completions`).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub shard_count: Option<u32>,

    /// No progress output on stderr (the verdict table still goes to stdout).
    #[arg(long, short = 'q')]
    pub quiet: bool,

    /// For very large sweeps: write each run's summary entry and JUnit case to disk as it ends
    /// and keep only a slim report per run (flat memory). Writes summary.json, junit.xml and
    /// sweeps.md, not report.md/html (those read every recording back); no --baseline.
    #[arg(long)]
    pub stream_summary: bool,

    /// Do not write MCAP recordings (summary.json and junit.xml are still written); for
    /// benchmarking the simulation alone.
    #[arg(long)]
    pub no_record: bool,

    /// Compare the run with a regression baseline (e.g. reports/baseline.json); exit 1 on
    /// drift beyond its tolerances.
    #[arg(long, value_name = "FILE")]
    pub baseline: Option<PathBuf>,

    /// Rewrite the --baseline file (and its reference traces) from this run instead of
    /// comparing.
    #[arg(long, requires = "baseline")]
    pub update_baseline: bool,

    /// Paper claims to check (default: reports/paper_claims.yaml when it exists).
    #[arg(long, value_name = "FILE")]
    pub paper_claims: Option<PathBuf>,

    /// Stream each scenario to the Rerun viewer while it runs, one recording per scenario:
    /// `--rerun-live` spawns `rerun` (or uses the one on 127.0.0.1:9876),
    /// `--rerun-live=HOST:PORT` connects to a running viewer.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, require_equals = true, default_missing_value = stewart_viz::live::SPAWN)]
    pub rerun_live: Option<String>,

    /// Serve the runs live to Foxglove on ws://127.0.0.1:PORT (default 8765), the same topics as
    /// the MCAP; waits for Foxglove to connect, then runs the scenarios one at a time in real time.
    #[arg(long, value_name = "PORT", num_args = 0..=1, require_equals = true, default_missing_value = "8765")]
    pub foxglove_live: Option<u16>,
}

/// The largest `--jobs`: more threads than this only contend (the pool is also capped at the
/// number of runs).
const MAX_JOBS: i64 = 1024;

/// Scenarios named per message of [`check_wire_limit`].
const NAMES_SHOWN: usize = 5;

/// Before anything runs: `--pacing pipelined` and `pipelined-lockstep` run every scenario of the
/// batch in the pipelined mode, so a scenario that declares `link.mode: lockstep_v1` is refused
/// (one error per file, at its `link.mode`; a sweep's variants at its `sweep:`).
fn check_link_modes(
    args: &RunArgs,
    runs: &crate::shard::ShardRuns,
) -> Result<(), Vec<stewart_scenario::error::InputError>> {
    if !args.pacing.pipelined {
        return Ok(());
    }
    let pacing = target::timing::mode_pacing_name(args.pacing.pacing, true);
    // Per file: its error and how many more of its runs declare it.
    let mut refused: Vec<(stewart_scenario::error::InputError, u64)> = Vec::new();
    for position in 0..runs.len() {
        let item = runs.item(position);
        // The scenarios were checked when planned; a variant that fails here fails its run.
        let Ok(scenario) = item.materialize() else {
            continue;
        };
        let Some(link) = scenario.link.filter(|l| l.mode == LinkMode::LockstepV1) else {
            continue;
        };
        if let Some((_, more)) = refused.iter_mut().find(|(e, _)| e.file == scenario.file) {
            *more += 1;
            continue;
        }
        let who = match item.variant {
            Some(_) => format!("sweep variant `{}`", item.name),
            None => format!("scenario `{}`", item.name),
        };
        let error = stewart_scenario::error::InputError::new(
            &scenario.file,
            format!(
                "{who} declares `link.mode: lockstep_v1`, but `--pacing {pacing}` runs every \
                 scenario of the batch in the pipelined mode (PROTOCOL.md §13)"
            ),
        )
        .at(link.line, link.column)
        .help(
            "run this scenario in a batch of its own with `--pacing lockstep` or `--pacing \
             realtime` (lockstep v1 in either pacing), or declare `link.mode: pipelined` (or \
             remove `link:`) to let --pacing choose its mode",
        );
        refused.push((error, 0));
    }
    if refused.is_empty() {
        return Ok(());
    }
    Err(refused
        .into_iter()
        .map(|(mut error, more)| {
            if more > 0 {
                error
                    .message
                    .push_str(&format!(" (and {more} more of this file's variants)"));
            }
            error
        })
        .collect())
}

/// Before anything runs on a serial port: warns about every scenario whose period is shorter
/// than one period's bytes on the wire at `--baud` in its mode (lockstep v1: a sample and a
/// command, 68 bytes of 10 bit times at 8N1, PROTOCOL.md §8; pipelined: the 21-byte compact
/// sample, §13.7). Lockstep then runs slower than the period (same results, one round trip per
/// sample); real time would miss every command, so it is refused (`Err`, exit 2) unless
/// `--allow-overrun`. QEMU's UART is not paced at the baud rate, so only `serial` is checked.
fn check_wire_limit(args: &RunArgs, runs: &crate::shard::ShardRuns) -> Result<(), CliError> {
    if !matches!(args.target, TargetSpec::Serial(_)) {
        return Ok(());
    }
    // The scenarios too short for the wire, in lockstep v1 and in the pipelined mode.
    let mut short: [Vec<(String, f64)>; 2] = [Vec::new(), Vec::new()];
    for position in 0..runs.len() {
        let item = runs.item(position);
        // The scenarios were checked when planned; a variant that fails here fails its run.
        if let Ok(scenario) = item.materialize() {
            let pipelined = args.pacing.pipelined || scenario.declares_pipelined();
            let fastest_us = target::timing::shortest_period_us_in(pipelined, args.baud);
            if scenario.controller_period_s * 1e6 < fastest_us as f64 {
                short[usize::from(pipelined)]
                    .push((item.name.clone(), scenario.controller_period_s));
            }
        }
    }
    let mut refusals = Vec::new();
    for (pipelined, scenarios) in [false, true].into_iter().zip(short) {
        if scenarios.is_empty() {
            continue;
        }
        let short = ShortForWire {
            pipelined,
            baud: args.baud,
            scenarios,
        };
        if let Some(refusal) = wire_limit_finding(args, short) {
            refusals.push(refusal);
        }
    }
    if refusals.is_empty() {
        Ok(())
    } else {
        Err(CliError::WireLimit(refusals))
    }
}

/// The scenarios of one protocol mode whose period is shorter than one period's bytes on the
/// serial wire at `baud`.
#[derive(Debug)]
pub struct ShortForWire {
    pipelined: bool,
    baud: u32,
    /// Name and controller period (s) of each, in run order; at least one.
    scenarios: Vec<(String, f64)>,
}

impl ShortForWire {
    /// The shortest period that fits on the wire, µs.
    fn fastest_us(&self) -> u64 {
        target::timing::shortest_period_us_in(self.pipelined, self.baud)
    }
}

/// `N scenario(s) with a period shorter than … : name (period), …`.
impl std::fmt::Display for ShortForWire {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut names: Vec<String> = self
            .scenarios
            .iter()
            .take(NAMES_SHOWN)
            .map(|(name, period_s)| format!("{name} ({} ms)", period_s * 1e3))
            .collect();
        if self.scenarios.len() > NAMES_SHOWN {
            names.push(format!("and {} more", self.scenarios.len() - NAMES_SHOWN));
        }
        write!(
            f,
            "{} scenario(s) with a period shorter than {} on the wire at {} baud 8N1 \
             ({} bytes = {:.3} ms, at most {:.1} Hz): {}",
            self.scenarios.len(),
            if self.pipelined {
                "one pipelined frame (PROTOCOL.md §13.7)"
            } else {
                "one round trip"
            },
            self.baud,
            target::timing::wire_bytes_per_period(self.pipelined),
            self.fastest_us() as f64 * 1e-3,
            target::timing::wire_limited_rate_hz_in(self.pipelined, self.baud),
            names.join(", ")
        )
    }
}

/// Real-time pacing of scenarios too short for the serial wire: refused (exit 2) unless
/// `--allow-overrun`.
#[derive(Debug, thiserror::Error)]
#[error(
    "error: {0}\n  in real-time pacing every sample would miss its command\n  \
     help: the fastest period that fits is {fastest_us} µs (controller.period_s: \
     {period_s}); or raise --baud, use --pacing lockstep, or pass --allow-overrun to run \
     anyway and count the misses",
    fastest_us = .0.fastest_us(),
    period_s = .0.fastest_us() as f64 * 1e-6
)]
pub struct WireLimitError(ShortForWire);

/// What [`check_wire_limit`] says of the scenarios `short` of one mode: a warning (printed) in
/// lockstep pacing or with `--allow-overrun`, else the refusal (returned).
fn wire_limit_finding(args: &RunArgs, short: ShortForWire) -> Option<WireLimitError> {
    match args.pacing.pacing {
        Pacing::Lockstep => {
            let shortest_s = short
                .scenarios
                .iter()
                .map(|&(_, period_s)| period_s)
                .fold(f64::INFINITY, f64::min);
            eprintln!(
                "warning: {short}\n  lockstep runs them at most at {:.1} round trips/s \
                 (the same results, only slower than their {} ms period)",
                target::timing::wire_limited_rate_hz_in(short.pipelined, short.baud),
                shortest_s * 1e3
            );
            None
        }
        Pacing::RealTime if args.allow_overrun => {
            eprintln!(
                "warning: {short}\n  --allow-overrun: real time sends them anyway; expect \
                 misses, late commands and a growing backlog"
            );
            None
        }
        Pacing::RealTime => Some(WireLimitError(short)),
    }
}

fn parse_target(text: &str) -> Result<TargetSpec, stewart_exec::target::UnknownTarget> {
    text.parse()
}

/// `--pacing`: the wire's pacing and whether the pipelined mode (PROTOCOL.md §13) is used.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PacingChoice {
    pub pacing: Pacing,
    pub pipelined: bool,
}

fn parse_pacing(text: &str) -> Result<PacingChoice, String> {
    let (pacing, pipelined) = match text {
        "lockstep" => (Pacing::Lockstep, false),
        "realtime" | "real-time" | "real_time" => (Pacing::RealTime, false),
        "pipelined" => (Pacing::RealTime, true),
        "pipelined-lockstep" => (Pacing::Lockstep, true),
        _ => {
            return Err(format!(
                "unknown pacing `{text}`: use `lockstep`, `realtime`, `pipelined` or \
                 `pipelined-lockstep`"
            ))
        }
    };
    Ok(PacingChoice { pacing, pipelined })
}

/// Errors found while the batch still writes its files (a report, the sweep section, the
/// shard manifest) are reported as they are found, and the batch ends with them.
pub fn execute(args: &RunArgs) -> Result<Outcome, CliError> {
    // The batch wall time covers everything from here: reading and checking the scenarios,
    // the runs and the reports.
    let started = Instant::now();
    stewart_exec::interrupt::install();
    let files = expand_scenario_args(&args.scenarios)?;
    // Check everything (every sweep variant too) before running anything, on --jobs threads
    // (checking is pure computation, whatever the target: no more threads than cores).
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let check_jobs = args.jobs.map_or(cores, |n| usize::from(n).min(cores));
    let check_pool = worker_pool(check_jobs)?;
    let plan = check_pool
        .install(|| stewart_scenario::sweep::plan(&files))
        .map_err(CliError::Input)?;
    let (k, n) = match args.shard {
        None => (1, 1),
        Some(shard) => {
            let count = args.shard_count.map(|n| n as usize);
            crate::shard::resolve(shard, count, |name| std::env::var(name).ok())?
        }
    };
    let runs = crate::shard::ShardRuns::new(&plan, k, n);
    if !args.stream_summary {
        check_pool
            .install(|| check_compare_tasks(&plan))
            .map_err(CliError::Input)?;
    }
    let report_inputs = report_batch::load_inputs(
        &args.out,
        &args.target.to_string(),
        args.baseline.as_deref(),
        args.update_baseline,
        args.paper_claims.as_deref(),
    )?;
    if args.stream_summary && args.baseline.is_some() {
        return Err(CliError::StreamSummaryWithBaseline);
    }
    let target_options = TargetOptions {
        spec: args.target.clone(),
        baud: args.baud,
        firmware: args.firmware.clone(),
        log_dir: args.out.clone(),
    };
    check_link_modes(args, &runs).map_err(CliError::Input)?;
    check_wire_limit(args, &runs)?;
    target::check_available(&target_options).map_err(CliError::Target)?;
    std::fs::create_dir_all(&args.out).map_err(|source| CliError::OutDir {
        out: args.out.clone(),
        source,
    })?;
    let _lock = crate::out_lock::lock(&args.out)?;
    // A shard says which batch and shard it is, and when it has finished, for `merge`.
    let manifest_path = args.out.join(crate::shard_manifest::FILE);
    let manifest = args
        .shard
        .map(|_| start_manifest(args, &files, &plan, (k, n), &runs))
        .transpose()
        .map_err(|source| OutputError::Write {
            path: manifest_path.clone(),
            source,
        })?;

    let live =
        stewart_viz::live::LiveOptions::from_args(args.rerun_live.as_deref(), args.foxglove_live)?;
    let jobs = if args.target.is_parallel() && !live.needs_sequential_runs() {
        // No more workers than runs.
        let work = usize::try_from(runs.len()).unwrap_or(usize::MAX).max(1);
        args.jobs.map_or(cores, usize::from).min(work)
    } else {
        if args.jobs.is_some_and(|n| n > 1) && !args.quiet {
            eprintln!(
                "note: --target {} runs one scenario at a time (one serial port); --jobs ignored",
                args.target
            );
        }
        1
    };
    let pool = worker_pool(jobs)?;
    if let Some(signal) = stewart_exec::interrupt::requested() {
        eprintln!(
            "interrupted by {} before any run started; nothing was written to {}",
            signal.name(),
            args.out.display()
        );
        return Ok(Outcome::Interrupted(signal));
    }
    let options = BatchOptions {
        run: RunOptions {
            target_name: args.target.to_string(),
            pacing: args.pacing.pacing,
            baud: args.baud,
            pipelined: args.pacing.pipelined,
        },
        record: !args.no_record,
        out_dir: args.out.clone(),
        live,
    };
    let progress = Progress::new(
        args.quiet,
        usize::try_from(runs.len()).unwrap_or(usize::MAX),
    );
    // Errors of the batch's files, each reported as found while the others are still written.
    let mut late_errors = 0;
    let mut baseline_failed = false;
    // --stream-summary: runs go in run order, each run's summary entry and test case go to
    // disk as it ends and nothing of it stays; otherwise the full reports go to the report
    // writer at the end.
    let (totals, sweeps, table) = if args.stream_summary {
        let output = BatchOutput::create(&args.out).map_err(|source| OutputError::Write {
            path: args.out.clone(),
            source,
        })?;
        let spool_error = Mutex::new(None);
        run_in_order(&pool, jobs, &runs, |position, item| {
            let (report, _) = run_isolated(item, &target_options, &options, &progress);
            if let Err(e) = output.add(position, report) {
                *spool_error.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
            }
        });
        progress.close();
        let finished = match spool_error.into_inner().unwrap_or_else(|p| p.into_inner()) {
            Some(e) => Err(e),
            None => output.finish(),
        };
        let finished = finished.map_err(|source| CliError::StreamedSummary {
            out: args.out.clone(),
            source,
        })?;
        (finished.totals, finished.sweeps, finished.table)
    } else {
        let items: Vec<RunItem> = (0..runs.len()).map(|j| runs.item(j)).collect();
        // Each run's share of the report (readback, plots, trace checks, claim data) is built
        // on its worker right after it; only the cross-run part is left for the end.
        let (reports, shares): (Vec<_>, Vec<_>) = run_longest_first(&pool, jobs, &items, |item| {
            let (report, scenario) = run_isolated(item, &target_options, &options, &progress);
            let share = if options.record {
                report_batch::RunShare::of(&report, scenario.as_deref(), &report_inputs)
            } else {
                report_batch::RunShare::unrecorded(&report, &report_inputs)
            };
            (report, share)
        })
        .into_iter()
        .unzip();
        progress.close();
        match report_batch::report_batch(&reports, shares, &report_inputs) {
            Ok(failed) => baseline_failed = failed,
            Err(e) => report_late(&mut late_errors, e.into()),
        }
        (
            Totals::of(reports.iter().map(|r| r.verdict)),
            stewart_report::sweep_aggregate::sweeps_of(&reports),
            verdict_table(&reports),
        )
    };
    let batch_wall_s = started.elapsed().as_secs_f64();
    if let Err(source) = stewart_report::sweep_aggregate::write_report_section(&args.out, &sweeps) {
        report_late(
            &mut late_errors,
            OutputError::SweepSection {
                out: args.out.clone(),
                source,
            }
            .into(),
        );
    }
    // An interrupted shard is not finished: `merge` must refuse it, not merge a smaller result.
    let finished = late_errors == 0 && stewart_exec::interrupt::requested().is_none();
    if let Some(manifest) = manifest.filter(|_| finished) {
        if let Err(source) = manifest.finish() {
            report_late(
                &mut late_errors,
                OutputError::Write {
                    path: manifest_path,
                    source,
                }
                .into(),
            );
        }
    }
    out!("{table}");
    options.live.finish_batch();
    outln!(
        "batch wall time {batch_wall_s:.3} s with {jobs} job(s); outputs in {}",
        args.out.display()
    );
    if let Some(signal) = stewart_exec::interrupt::requested() {
        let (stopped, not_started) = stewart_exec::interrupt::counts();
        eprintln!(
            "interrupted by {}: {} run(s) finished, {stopped} stopped early (their recordings end, finished, at their last sample), {not_started} not started; {} in {} list them as errors",
            signal.name(),
            totals.scenarios.saturating_sub(stopped + not_started),
            if args.stream_summary {
                "summary.json and junit.xml"
            } else {
                "summary.json, junit.xml, report.md and report.html"
            },
            args.out.display()
        );
        return Ok(Outcome::Interrupted(signal));
    }
    if late_errors > 0 || totals.errors > 0 {
        // The runs' errors are in the verdict table and the batch's files.
        Err(CliError::Reported {
            count: late_errors + totals.errors,
        })
    } else if totals.passed == totals.scenarios && !baseline_failed {
        Ok(Outcome::Passed)
    } else {
        Ok(Outcome::Failed)
    }
}

/// Reports an error of the batch's files at once (the other files are still written) and counts
/// it.
fn report_late(count: &mut usize, error: CliError) {
    eprintln!("{error}");
    *count += 1;
}

/// A pool of `threads` workers.
fn worker_pool(threads: usize) -> Result<rayon::ThreadPool, CliError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|source| CliError::Threads {
            count: threads,
            source,
        })
}

/// Writes the shard's manifest (`running`) into the output directory.
fn start_manifest(
    args: &RunArgs,
    files: &[PathBuf],
    plan: &stewart_scenario::sweep::Plan,
    shard: (usize, usize),
    runs: &crate::shard::ShardRuns,
) -> std::io::Result<crate::shard_manifest::ShardManifest> {
    let batch = crate::shard_manifest::BatchId::of(files, &args.target.to_string(), plan.len())?;
    crate::shard_manifest::ShardManifest::start(&args.out, batch, shard, runs.len(), |name| {
        std::env::var(name).ok()
    })
}

/// Runs this process's runs on `jobs` workers of `pool` in run order (each worker takes the
/// next one), calling `run` with the run's position among them.
fn run_in_order(
    pool: &rayon::ThreadPool,
    jobs: usize,
    runs: &crate::shard::ShardRuns,
    run: impl Fn(u64, &RunItem) + Sync,
) {
    let next = std::sync::atomic::AtomicU64::new(0);
    pool.scope(|scope| {
        for _ in 0..(jobs as u64).min(runs.len()) {
            scope.spawn(|_| loop {
                let position = next.fetch_add(1, Ordering::Relaxed);
                if position >= runs.len() {
                    break;
                }
                run(position, &runs.item(position));
            });
        }
    });
}

/// Runs every scenario on `jobs` workers of `pool`, longest first (so that the batch is not
/// left waiting on one long run at the end), and returns what `run` returned in input order.
fn run_longest_first<T: Send>(
    pool: &rayon::ThreadPool,
    jobs: usize,
    scenarios: &[RunItem],
    run: impl Fn(&RunItem) -> T + Sync,
) -> Vec<T> {
    let mut order: Vec<usize> = (0..scenarios.len()).collect();
    order.sort_by(|&a, &b| scenarios[b].cost.total_cmp(&scenarios[a].cost));
    let next = AtomicUsize::new(0);
    let reports: Mutex<Vec<Option<T>>> = Mutex::new((0..scenarios.len()).map(|_| None).collect());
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

/// What every run of the batch shares: how it talks to its target, and what its observers need.
pub struct BatchOptions {
    pub run: RunOptions,
    /// Record each run to `<out>/<scenario>.mcap`.
    pub record: bool,
    pub out_dir: PathBuf,
    pub live: LiveOptions,
}

impl BatchOptions {
    /// The observers of one run (`run`: its options, [`RunOptions::for_scenario`]; `scheduling`:
    /// its loop thread's in real time on a hardware target), in this order: its recording, the
    /// live views, its progress.
    pub fn observers<'a>(
        &'a self,
        scenario: &Scenario,
        run: &RunOptions,
        scheduling: Option<Scheduling>,
        progress: &'a ScenarioProgress,
    ) -> Result<Observers<'a>, RunError> {
        let mut observers: Observers<'a> = Vec::with_capacity(3);
        if self.record {
            observers.push(Box::new(RunRecorder::open(
                scenario,
                &self.out_dir,
                run,
                scheduling,
            )?));
        }
        let live = LiveRun::start(&self.live, scenario, &self.run.target_name)
            .map_err(ObserverError::new)?;
        observers.push(Box::new(live));
        observers.push(Box::new(progress));
        Ok(observers)
    }
}

/// Runs one scenario so that an error or a panic becomes that scenario's `error` verdict and
/// never touches the others. Returns its report and its resolved scenario (`None` when it
/// could not be resolved), for the run's share of the batch report.
fn run_isolated(
    item: &RunItem,
    target: &TargetOptions,
    options: &BatchOptions,
    progress: &Progress,
) -> (ScenarioReport, Option<std::sync::Arc<Scenario>>) {
    if let Some(signal) = stewart_exec::interrupt::requested() {
        stewart_exec::interrupt::note_not_started();
        let mut report = error_report_named(
            &item.name,
            options,
            format!("not run: the batch was interrupted by {}", signal.name()),
        );
        report.variant = item.variant.clone();
        return (report, None);
    }
    // Resolved here and dropped after the run's report share: a sweep holds its variants as
    // small items.
    let scenario = match item.materialize() {
        Ok(scenario) => scenario,
        Err(e) => {
            let progress_bar = progress.start(&item.name, 1);
            let mut report = error_report_named(&item.name, options, e.to_string());
            report.variant = item.variant.clone();
            progress.finish(progress_bar, &report);
            return (report, None);
        }
    };
    stewart_scenario::reference_check::print_warning(
        scenario.reference_report.as_ref(),
        &scenario.file,
    );
    if options.record {
        // A run that fails before it records must not leave an earlier batch's recording
        // under its name for the report to read (not there: nothing to remove).
        let _ = std::fs::remove_file(options.out_dir.join(format!("{}.mcap", scenario.name)));
    }
    let scenario_progress = progress.start(&scenario.name, scenario.period_count() + 1);
    let started = Instant::now();
    let run = options.run.for_scenario(&scenario);
    let result = catch_unwind(AssertUnwindSafe(|| {
        let mut link = target::connect(
            target,
            scenario.controller_period_s,
            run.pipelined.then_some(scenario.params.leg.stroke_min_m),
            &scenario.name,
        )
        .map_err(RunError::Connect)?;
        run_scenario(&scenario, link.as_mut(), &run, |scheduling| {
            options.observers(&scenario, &run, scheduling, &scenario_progress)
        })
    }));
    let mut report = match result {
        Ok(Ok(report)) => report,
        Ok(Err(error)) => error_report(&scenario, options, error.to_string()),
        Err(panic) => {
            let what = stewart_scenario::error::panic_message(&*panic);
            error_report(
                &scenario,
                options,
                format!("internal error (panic): {what}"),
            )
        }
    };
    report.wall_time_s = started.elapsed().as_secs_f64();
    report.variant = item.variant.clone();
    progress.finish(scenario_progress, &report);
    (report, Some(scenario))
}

/// The `compare:` tasks of the batch are each one task (`law_comparison::check_tasks`). Only
/// the scenarios with `compare:` are kept while checking.
pub fn check_compare_tasks(
    plan: &stewart_scenario::sweep::Plan,
) -> Result<(), Vec<stewart_scenario::error::InputError>> {
    use rayon::prelude::*;
    // A scenario file's scenario was resolved when planned; sweep variants are resolved here,
    // in parallel on the current pool.
    let compared: Vec<std::sync::Arc<Scenario>> = (0..plan.len())
        .into_par_iter()
        .filter_map(|index| match plan.item(index).materialize() {
            Ok(scenario) if scenario.compare.is_none() => None,
            Ok(scenario) => Some(Ok(scenario)),
            Err(e) => Some(Err(vec![e])),
        })
        .collect::<Result<_, _>>()?;
    stewart_report::law_comparison::check_tasks(&compared)
}

/// The report of a run whose scenario could not even be resolved.
fn error_report_named(name: &str, options: &BatchOptions, error: String) -> ScenarioReport {
    ScenarioReport {
        name: name.to_string(),
        file: String::new(),
        description: String::new(),
        expect: stewart_scenario::scenario::schema::Expectation::Pass,
        verdict: Verdict::Error,
        error: Some(error),
        target: options.run.target_name.clone(),
        integrator: String::new(),
        plant_step_s: 0.0,
        controller_period_s: 0.0,
        duration_s: 0.0,
        simulated_s: 0.0,
        samples: 0,
        bounds: vec![],
        metrics: None,
        variant: None,
        compare: None,
        faults: None,
        timing: None,
        wall_time_s: 0.0,
    }
}

fn error_report(scenario: &Scenario, options: &BatchOptions, error: String) -> ScenarioReport {
    ScenarioReport {
        name: scenario.name.clone(),
        file: scenario.file.display().to_string(),
        description: scenario.description.clone(),
        expect: scenario.expect,
        verdict: Verdict::Error,
        error: Some(format!("{}: {error}", scenario.file.display())),
        target: options.run.target_name.clone(),
        integrator: integrator_name(scenario),
        plant_step_s: scenario.plant_step_s,
        controller_period_s: scenario.controller_period_s,
        duration_s: scenario.duration_s,
        simulated_s: 0.0,
        samples: 0,
        bounds: vec![],
        metrics: None,
        variant: None,
        compare: stewart_exec::run_report::ComparedLaw::of(scenario),
        faults: None,
        timing: None,
        wall_time_s: 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_wire_limit_refusal_names_the_scenarios_and_the_fastest_period() {
        let lockstep = ShortForWire {
            pipelined: false,
            baud: 115_200,
            scenarios: (1..=6).map(|i| (format!("s{i}"), 0.001)).collect(),
        };
        let pipelined = ShortForWire {
            pipelined: true,
            baud: 115_200,
            scenarios: vec![("p".to_string(), 0.0015)],
        };
        let error = CliError::WireLimit(vec![WireLimitError(lockstep), WireLimitError(pipelined)]);
        let help = "or raise --baud, use --pacing lockstep, or pass --allow-overrun to run anyway and count the misses";
        assert_eq!(
            error.to_string(),
            format!(
                "error: 6 scenario(s) with a period shorter than one round trip on the wire at 115200 baud 8N1 (68 bytes = 5.903 ms, at most 169.4 Hz): s1 (1 ms), s2 (1 ms), s3 (1 ms), s4 (1 ms), s5 (1 ms), and 1 more\n  in real-time pacing every sample would miss its command\n  help: the fastest period that fits is 5903 µs (controller.period_s: 0.005902999999999999); {help}\n\
                 error: 1 scenario(s) with a period shorter than one pipelined frame (PROTOCOL.md §13.7) on the wire at 115200 baud 8N1 (21 bytes = 1.823 ms, at most 548.6 Hz): p (1.5 ms)\n  in real-time pacing every sample would miss its command\n  help: the fastest period that fits is 1823 µs (controller.period_s: 0.001823); {help}"
            )
        );
    }
}
