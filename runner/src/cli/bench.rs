//! `stewart-run bench`: the runner's three performance figures (README "Benchmarks"),
//! each the median of `--runs` repetitions, with the load average before and after:
//!
//! 1. real-time factor per core: a 1 kHz PID heave step (`scenarios/pid_step_heave.yaml`
//!    stretched to `--duration-s`) with the default plant step, no recording, simulated seconds
//!    per second of CPU time (time preempted by other processes not counted): of the run loop
//!    in this process, and of a whole `stewart-run --jobs 1` process given that file;
//! 2. recording overhead: the same run recorded to MCAP, and the whole suite run one scenario
//!    after the other recorded and not, in wall time and in process CPU time; and, as a user
//!    sees it, the suite's batch wall time (`stewart-run --jobs 2`) with the recordings, plots
//!    and report figures against `--no-record`;
//! 3. parallel speed-up: the suite's batch wall time (`stewart-run --no-record --jobs N`, as
//!    printed by the batch) with `--jobs 1` over `--jobs 2`.

use crate::cli::exit::{CliError, Outcome};
use std::path::{Path, PathBuf};
use std::time::Instant;
use stewart_exec::execute::{run_scenario, RunError, RunOptions};
use stewart_exec::progress::Progress;
use stewart_exec::target::sim::SimLink;
use stewart_protocol::Pacing;
use stewart_scenario::error::InputError;
use stewart_scenario::scenario::Scenario;

#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// Repetitions of every measurement; the figures are their medians.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..))]
    pub runs: u32,

    /// Simulated duration of the real-time-factor run, s.
    #[arg(long, default_value_t = 100.0)]
    pub duration_s: f64,

    /// The scenario of figures 1 and 2 (its duration is replaced by --duration-s).
    #[arg(long, default_value = "scenarios/pid_step_heave.yaml")]
    pub scenario: PathBuf,

    /// The suite of figures 2 and 3 (files or globs).
    #[arg(long, num_args = 1.., default_values = ["scenarios/*.yaml", "scenarios/laws/*.yaml"])]
    pub suite: Vec<String>,

    /// Directory in which a scratch folder `stewart-run-bench-<pid>` takes the recorded runs
    /// and the child batches' outputs (removed at the end); default: the system's temp dir.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// Why `bench` measured nothing: a bad option, a file it cannot read or write, or a run or child
/// batch that failed. `CliError::Bench` prints it after `error: `.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// `--duration-s` is not a positive number.
    #[error("--duration-s {duration_s} must be a positive number of seconds")]
    BadDuration { duration_s: f64 },
    /// The scratch folder cannot be created.
    #[error("{}: cannot create: {source}", dir.display())]
    CreateScratch {
        dir: PathBuf,
        source: std::io::Error,
    },
    /// The scratch folder cannot be removed at the end.
    #[error("{}: cannot remove: {source}", dir.display())]
    RemoveScratch {
        dir: PathBuf,
        source: std::io::Error,
    },
    /// `--scenario` cannot be read.
    #[error("{}: cannot read: {source}", path.display())]
    ReadScenario {
        path: PathBuf,
        source: std::io::Error,
    },
    /// `--scenario`, or a scenario of the suite, does not resolve.
    #[error("{0}")]
    Scenario(#[from] InputError),
    /// `--scenario` has no top-level `duration_s:` line to replace.
    #[error("{}: no top-level `duration_s:` line to stretch", file.display())]
    NoDuration { file: PathBuf },
    /// The stretched scenario cannot be written to the scratch folder.
    #[error("{}: cannot write: {source}", path.display())]
    WriteScenario {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The path of this executable is unknown.
    #[error("cannot find stewart-run: {0}")]
    FindSelf(#[source] std::io::Error),
    /// A child `stewart-run` did not start.
    #[error("cannot start stewart-run: {0}")]
    StartSelf(#[source] std::io::Error),
    /// The whole-process run of `file` failed; `stderr` is what it printed.
    #[error("{} did not pass (exit {code:?}): {stderr}", file.display())]
    RunFailed {
        file: PathBuf,
        code: Option<i32>,
        stderr: String,
    },
    /// A child batch printed no `batch wall time` line; `stderr` is what it printed.
    #[error("the --jobs {jobs} batch printed no batch wall time (exit {code:?}): {stderr}")]
    NoBatchWallTime {
        jobs: u32,
        code: Option<i32>,
        stderr: String,
    },
    /// The (empty) live views could not be set up.
    #[error("{0}")]
    Live(#[from] stewart_viz::live::LiveError),
    /// An in-process run stopped with an error.
    #[error("{scenario}: {source}")]
    Run { scenario: String, source: RunError },
    /// `--suite` names no scenario files.
    #[error("{0}")]
    SuiteArgs(#[from] crate::scenario_args::ScenarioArgsError),
    /// Scenario files of the suite that do not resolve, one message each.
    #[error("{}", super::exit::lines(.0))]
    Suite(Vec<InputError>),
}

/// CPU time consumed by this process (all its threads), s.
fn process_cpu_s() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; the clock id is a constant Linux supports.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
    if rc != 0 {
        return f64::NAN;
    }
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

/// CPU time consumed by this process's finished children (user + system), s.
fn children_cpu_s() -> f64 {
    // SAFETY: an all-zero rusage is a valid value of the plain-data struct.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: `usage` is a valid, writable rusage; RUSAGE_CHILDREN is a constant Linux supports.
    if unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, &mut usage) } != 0 {
        return f64::NAN;
    }
    let seconds = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    seconds(usage.ru_utime) + seconds(usage.ru_stime)
}

/// `text` with its top-level `duration_s:` set to `duration_s`.
fn with_duration(text: &str, duration_s: f64, file: &Path) -> Result<String, BenchError> {
    let mut found = false;
    let lines: Vec<String> = text
        .lines()
        .map(|line| {
            if line.starts_with("duration_s:") {
                found = true;
                format!("duration_s: {duration_s}")
            } else {
                line.to_string()
            }
        })
        .collect();
    if !found {
        return Err(BenchError::NoDuration {
            file: file.to_path_buf(),
        });
    }
    Ok(lines.join("\n") + "\n")
}

/// CPU time of a whole `stewart-run --no-record --quiet --jobs 1 <file>` process (reading and
/// checking the scenario, the run, the report), s.
fn process_run_cpu_s(file: &Path, out: &Path) -> Result<f64, BenchError> {
    let exe = std::env::current_exe().map_err(BenchError::FindSelf)?;
    let before = children_cpu_s();
    let output = std::process::Command::new(exe)
        .args(["--no-record", "--quiet", "--jobs", "1", "--out"])
        .arg(out)
        .arg(file)
        .output()
        .map_err(BenchError::StartSelf)?;
    if !output.status.success() {
        return Err(BenchError::RunFailed {
            file: file.to_path_buf(),
            code: output.status.code(),
            stderr: String::from_utf8_lossy(&output.stderr).into_owned(),
        });
    }
    Ok(children_cpu_s() - before)
}

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().map(str::to_string))
        .unwrap_or_else(|| "?".to_string())
}

fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

/// Wall and process CPU time of one in-process run, s.
struct Timed {
    wall_s: f64,
    cpu_s: f64,
}

impl Timed {
    const ZERO: Timed = Timed {
        wall_s: 0.0,
        cpu_s: 0.0,
    };

    fn add(&mut self, other: &Timed) {
        self.wall_s += other.wall_s;
        self.cpu_s += other.cpu_s;
    }
}

fn run_once(scenario: &Scenario, record: bool, out: &Path) -> Result<Timed, BenchError> {
    let options = super::run::BatchOptions {
        run: RunOptions {
            target_name: "sim".to_string(),
            pacing: Pacing::Lockstep,
            baud: 115_200,
            pipelined: false,
        },
        record,
        out_dir: out.to_path_buf(),
        live: stewart_viz::live::LiveOptions::from_args(None, None)?,
    };
    let progress = Progress::new(true, 1);
    let scenario_progress = progress.start(&scenario.name, scenario.period_count() + 1);
    let run = options.run.for_scenario(scenario);
    let wall = Instant::now();
    let cpu = process_cpu_s();
    let mut link = SimLink::with_mode(
        scenario.controller_period_s,
        run.pipelined
            .then(|| stewart_protocol::quant::um_from_m(scenario.params.leg.stroke_min_m)),
    );
    run_scenario(scenario, &mut link, &run, |scheduling| {
        options.observers(scenario, &run, scheduling, &scenario_progress)
    })
    .map_err(|source| BenchError::Run {
        scenario: scenario.name.clone(),
        source,
    })?;
    Ok(Timed {
        cpu_s: process_cpu_s() - cpu,
        wall_s: wall.elapsed().as_secs_f64(),
    })
}

/// The suite's scenarios, resolved (sweeps expanded).
fn load_suite(patterns: &[String]) -> Result<Vec<std::sync::Arc<Scenario>>, BenchError> {
    let files = crate::scenario_args::expand_scenario_args(patterns)?;
    let items = stewart_scenario::sweep::plan(&files).map_err(BenchError::Suite)?;
    (0..items.len())
        .map(|index| Ok(items.item(index).materialize()?))
        .collect()
}

/// Batch wall time of `stewart-run [--no-record] --jobs <jobs>` on the suite, as it prints it.
fn batch_wall_s(suite: &[String], jobs: u32, record: bool, out: &Path) -> Result<f64, BenchError> {
    let exe = std::env::current_exe().map_err(BenchError::FindSelf)?;
    let output = std::process::Command::new(exe)
        .args((!record).then_some("--no-record"))
        .args(["--quiet", "--jobs", &jobs.to_string(), "--out"])
        .arg(out)
        .args(suite)
        .output()
        .map_err(BenchError::StartSelf)?;
    let stdout = String::from_utf8_lossy(&output.stdout);
    stdout
        .lines()
        .find_map(|line| {
            line.strip_prefix("batch wall time ")
                .and_then(|rest| rest.split_whitespace().next())
                .and_then(|s| s.parse().ok())
        })
        .ok_or_else(|| BenchError::NoBatchWallTime {
            jobs,
            code: output.status.code(),
            stderr: String::from_utf8_lossy(&output.stderr).into_owned(),
        })
}

pub fn execute(args: &BenchArgs) -> Result<Outcome, CliError> {
    bench(args)?;
    Ok(Outcome::Passed)
}

fn bench(args: &BenchArgs) -> Result<(), BenchError> {
    if !(args.duration_s.is_finite() && args.duration_s > 0.0) {
        return Err(BenchError::BadDuration {
            duration_s: args.duration_s,
        });
    }
    let runs = args.runs as usize;
    let scratch = args
        .out
        .clone()
        .unwrap_or_else(std::env::temp_dir)
        .join(format!("stewart-run-bench-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).map_err(|source| BenchError::CreateScratch {
        dir: scratch.clone(),
        source,
    })?;
    let result = measure(args, runs, &scratch);
    let removed = std::fs::remove_dir_all(&scratch).map_err(|source| BenchError::RemoveScratch {
        dir: scratch.clone(),
        source,
    });
    result.and(removed)
}

fn measure(args: &BenchArgs, runs: usize, scratch: &Path) -> Result<(), BenchError> {
    let load_before = load_average();
    let text = stewart_scenario::input_file::read_text(
        &args.scenario,
        stewart_scenario::input_file::MAX_SCENARIO_BYTES,
        "a scenario file",
    )
    .map_err(|source| BenchError::ReadScenario {
        path: args.scenario.clone(),
        source,
    })?;
    let mut scenario = stewart_scenario::scenario::load_text(&args.scenario, &text)?;
    scenario.duration_s = args.duration_s;
    scenario.name = format!("bench_{}", scenario.name);
    outln!(
        "stewart-run bench: medians of {runs} runs; {} for {} s (integrator {}, plant step {} ms, \
         period {} ms)",
        args.scenario.display(),
        args.duration_s,
        stewart_scenario::plant::integrator_name(&scenario),
        scenario.plant_step_s * 1e3,
        scenario.controller_period_s * 1e3
    );

    // 1 and 2 (one run): alternate unrecorded and recorded so both see the same load.
    let (mut plain_cpu, mut plain_wall, mut rec_cpu, mut rec_wall) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for _ in 0..runs {
        let plain = run_once(&scenario, false, scratch)?;
        let recorded = run_once(&scenario, true, scratch)?;
        plain_cpu.push(plain.cpu_s);
        plain_wall.push(plain.wall_s);
        rec_cpu.push(recorded.cpu_s);
        rec_wall.push(recorded.wall_s);
    }
    let (plain_cpu, plain_wall) = (median(&mut plain_cpu), median(&mut plain_wall));
    let (rec_cpu, rec_wall) = (median(&mut rec_cpu), median(&mut rec_wall));
    let periods = scenario.period_count() as f64;
    outln!(
        "1. real-time factor, no recording: {:.0}x per core (CPU {:.3} s, {:.2} us per period); \
         wall {:.3} s = {:.0}x",
        args.duration_s / plain_cpu,
        plain_cpu,
        plain_cpu / periods * 1e6,
        plain_wall,
        args.duration_s / plain_wall
    );
    outln!(
        "2. recording overhead, one run: {:+.1} % wall ({:.3} s recorded), {:+.1} % CPU \
         ({:.3} s recorded, {:.0}x)",
        (rec_wall / plain_wall - 1.0) * 100.0,
        rec_wall,
        (rec_cpu / plain_cpu - 1.0) * 100.0,
        rec_cpu,
        args.duration_s / rec_cpu
    );

    // 1 (whole process): the same run as a user starts it.
    let stretched = scratch.join("bench_scenario.yaml");
    std::fs::write(
        &stretched,
        with_duration(&text, args.duration_s, &args.scenario)?,
    )
    .map_err(|source| BenchError::WriteScenario {
        path: stretched.clone(),
        source,
    })?;
    let mut whole = (0..runs)
        .map(|_| process_run_cpu_s(&stretched, &scratch.join("process")))
        .collect::<Result<Vec<_>, _>>()?;
    let whole = median(&mut whole);
    outln!(
        "   the whole process (`stewart-run --no-record --jobs 1`: read, check, run, report): \
         {:.0}x per core (CPU {:.3} s, {:.2} us per period)",
        args.duration_s / whole,
        whole,
        whole / periods * 1e6
    );

    // 2 (suite): every scenario one after the other in this thread.
    let suite = load_suite(&args.suite)?;
    let (mut plain_cpu, mut rec_cpu, mut plain_wall, mut rec_wall) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for _ in 0..runs {
        let (mut plain, mut recorded) = (Timed::ZERO, Timed::ZERO);
        for s in &suite {
            plain.add(&run_once(s, false, scratch)?);
            recorded.add(&run_once(s, true, scratch)?);
        }
        plain_cpu.push(plain.cpu_s);
        rec_cpu.push(recorded.cpu_s);
        plain_wall.push(plain.wall_s);
        rec_wall.push(recorded.wall_s);
    }
    let (plain_cpu, rec_cpu) = (median(&mut plain_cpu), median(&mut rec_cpu));
    let (plain_wall, rec_wall) = (median(&mut plain_wall), median(&mut rec_wall));
    outln!(
        "   recording overhead, suite ({} scenarios, one after the other): {:+.1} % wall \
         ({:.3} s vs {:.3} s), {:+.1} % CPU ({:.3} s vs {:.3} s)",
        suite.len(),
        (rec_wall / plain_wall - 1.0) * 100.0,
        rec_wall,
        plain_wall,
        (rec_cpu / plain_cpu - 1.0) * 100.0,
        rec_cpu,
        plain_cpu
    );

    // 2 (batch) and 3: child batches, alternating.
    let batch_out = scratch.join("batch");
    let (mut one, mut two, mut two_recorded) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..runs {
        one.push(batch_wall_s(&args.suite, 1, false, &batch_out)?);
        two.push(batch_wall_s(&args.suite, 2, false, &batch_out)?);
        two_recorded.push(batch_wall_s(&args.suite, 2, true, &batch_out)?);
    }
    let (one, two, two_recorded) = (
        median(&mut one),
        median(&mut two),
        median(&mut two_recorded),
    );
    outln!(
        "   recording and report figures, suite batch wall time (`stewart-run --jobs 2`, with \
         and without --no-record): {:+.1} % ({two_recorded:.3} s vs {two:.3} s)",
        (two_recorded / two - 1.0) * 100.0
    );
    outln!(
        "3. parallel speed-up, suite batch wall time: --jobs 1 {one:.3} s, --jobs 2 {two:.3} s: \
         {:.2}x",
        one / two
    );
    outln!(
        "load average (1 min) before {load_before}, after {}; {} cores",
        load_average(),
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bench_errors_are_printed_after_error() {
        let said = |e: BenchError| CliError::from(e).to_string();
        assert_eq!(
            said(BenchError::BadDuration { duration_s: -1.5 }),
            "error: --duration-s -1.5 must be a positive number of seconds"
        );
        assert_eq!(
            said(with_duration("t: 1\n", 2.0, Path::new("s.yaml")).unwrap_err()),
            "error: s.yaml: no top-level `duration_s:` line to stretch"
        );
        assert_eq!(
            said(BenchError::RunFailed {
                file: PathBuf::from("s.yaml"),
                code: Some(2),
                stderr: "bad\n".to_string(),
            }),
            "error: s.yaml did not pass (exit Some(2)): bad\n"
        );
        assert_eq!(
            said(BenchError::NoBatchWallTime {
                jobs: 2,
                code: None,
                stderr: String::new(),
            }),
            "error: the --jobs 2 batch printed no batch wall time (exit None): "
        );
        let suite = BenchError::Suite(vec![
            InputError::new(Path::new("a.yaml"), "one"),
            InputError::new(Path::new("b.yaml"), "two"),
        ]);
        assert_eq!(said(suite), "error: a.yaml: error: one\nb.yaml: error: two");
    }

    #[test]
    fn the_duration_line_is_replaced() {
        assert_eq!(
            with_duration("name: x\nduration_s: 1.0\n", 100.0, Path::new("s.yaml")).unwrap(),
            "name: x\nduration_s: 100\n"
        );
    }
}
