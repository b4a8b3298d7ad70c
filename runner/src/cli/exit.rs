//! How a command ends, and the one place that maps it to the process exit code (ARCHITECTURE.md,
//! "Exit codes"): 0 passed, 1 failed, 2 an error (bad input, a target error, a file that could
//! not be written), 130/143 interrupted.

use std::path::PathBuf;
use stewart_exec::interrupt::Signal;
use stewart_exec::target::LinkError;
use stewart_report::error::{InputsError, ReportError};
use stewart_scenario::error::InputError;
use stewart_viz::live::LiveError;

/// How a command ended when nothing went wrong.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Every scenario passed (an `expect: fail` scenario that failed counts as passed).
    Passed,
    /// A scenario failed a bound or the baseline, an `expect: fail` scenario passed, or
    /// `inspect`'s pose puts a leg outside its stroke.
    Failed,
    /// SIGINT or SIGTERM stopped the batch (its files are written).
    Interrupted(Signal),
}

/// Why a command could not do its job: exit code 2. Each message names the file or option and
/// what to do.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    #[error("error: {0}")]
    ScenarioArgs(#[from] crate::scenario_args::ScenarioArgsError),
    /// Scenario files that do not resolve, one message each.
    #[error("{}", lines(.0))]
    Input(Vec<InputError>),
    #[error("error: cannot start {count} worker threads: {source}")]
    Threads {
        count: usize,
        source: rayon::ThreadPoolBuildError,
    },
    #[error("error: {0}")]
    Shard(#[from] crate::shard::ShardError),
    #[error("{0}")]
    ReportInputs(#[from] InputsError),
    #[error("error: --stream-summary writes summary.json and junit.xml only; the --baseline comparison needs every report at the end\n  help: drop one of them")]
    StreamSummaryWithBaseline,
    /// Real-time scenarios faster than the serial wire, one message per protocol mode (each
    /// says which and what to do).
    #[error("{}", lines(.0))]
    WireLimit(Vec<super::run::WireLimitError>),
    #[error("error: {0}")]
    Target(LinkError),
    #[error("{}: error: {}", out.display(), stewart_scenario::error::out_dir_problem(out, source))]
    OutDir {
        out: PathBuf,
        source: std::io::Error,
    },
    #[error("{0}")]
    Lock(#[from] crate::out_lock::LockError),
    /// An output file that could not be written.
    #[error(transparent)]
    Output(#[from] super::output_error::OutputError),
    #[error("error: {0}")]
    Live(#[from] LiveError),
    #[error("{}: error: cannot write summary.json / junit.xml: {source}", out.display())]
    StreamedSummary {
        out: PathBuf,
        source: std::io::Error,
    },
    /// Report files that could not be written.
    #[error("error: {0}")]
    Report(#[from] ReportError),
    /// `merge`: the shards do not make one batch, or its files cannot be read or written.
    #[error(transparent)]
    Merge(#[from] super::merge::MergeError),
    /// `inspect`: a bad pose, parameter file or workspace option.
    #[error(transparent)]
    Inspect(#[from] super::inspect::InspectError),
    /// `bench`: a bad option or a run that failed.
    #[error("error: {0}")]
    Bench(#[from] super::bench::BenchError),
    /// `replay`: an unreadable recording or an unreachable viewer.
    #[cfg(feature = "rerun")]
    #[error(transparent)]
    Replay(#[from] super::replay::ReplayError),
    /// Errors already reported where they were found, while the command went on: `validate`'s
    /// report of each file, a batch that wrote its other files.
    #[error("{count} error(s), reported above")]
    Reported { count: usize },
}

/// One message per line.
pub(super) fn lines(errors: &[impl std::fmt::Display]) -> String {
    errors
        .iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join("\n")
}

/// Exit code: every scenario passed.
pub const EXIT_PASSED: u8 = 0;
/// Exit code: a scenario failed its bounds (or an `expect: fail` scenario passed).
pub const EXIT_FAILED: u8 = 1;
/// Exit code: bad input (scenario, parameters, options) or a target error.
pub const EXIT_BAD_INPUT: u8 = 2;

/// The exit code of a command's result; an error is printed to stderr here (unless it was
/// reported already).
pub fn code(result: Result<Outcome, CliError>) -> u8 {
    match result {
        Ok(Outcome::Passed) => EXIT_PASSED,
        Ok(Outcome::Failed) => EXIT_FAILED,
        Ok(Outcome::Interrupted(signal)) => signal.exit_code(),
        Err(CliError::Reported { .. }) => EXIT_BAD_INPUT,
        Err(error) => {
            eprintln!("{error}");
            EXIT_BAD_INPUT
        }
    }
}
