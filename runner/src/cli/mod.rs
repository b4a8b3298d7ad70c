//! Command line (ARCHITECTURE.md, "Command line"). One module per subcommand; the default command runs scenarios.

pub mod bench;
pub mod exit;
pub mod inspect;
pub mod merge;
pub mod output_error;
pub mod replay;
pub mod run;
pub mod validate;
pub mod workspace;

use clap::{Parser, Subcommand};

use exit::{CliError, Outcome};

#[derive(Debug, Parser)]
#[command(
    name = "stewart-run",
    version,
    about = "Run Stewart-platform controller scenarios against the digital twin",
    long_about = "Run YAML scenarios against a Stewart-platform controller and record every run.\n\n\
        Each scenario is simulated with the plant model in closed loop with the controller target \
        (default `sim`: the firmware's control code in-process), checked against its bounds and \
        recorded to <out>/<scenario>.mcap. summary.json, junit.xml, report.md, report.html and \
        plots/*.svg (with the paper comparison of reports/paper_claims.yaml) are written to <out>.\n\n\
        Exit codes: 0 all passed (expected failures that fail count as passed), 1 a scenario \
        failed its bounds, an `expect: fail` scenario passed or --baseline found a drift, 2 bad \
        input or a target error, 130/143 interrupted by SIGINT/SIGTERM (the batch's files are \
        written with the stopped runs marked; a second signal exits at once).",
    after_help = "Examples:\n  stewart-run scenarios/*.yaml\n  stewart-run --jobs 2 --out runs 'scenarios/pid_*.yaml'\n  \
        stewart-run scenarios/*.yaml --baseline reports/baseline.json --out runs/sim\n  \
        stewart-run scenarios/*.yaml --baseline reports/baseline.json --update-baseline\n  \
        stewart-run validate scenarios/*.yaml\n  stewart-run inspect --pose 0,0,0.25,0,0,0\n\n\
        Scenario reference: scenarios/README.md",
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    #[command(flatten)]
    pub run: run::RunArgs,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Check scenario files (schema, parameters, initial pose, integrator stability, CSV files)
    /// without running them.
    Validate(validate::ValidateArgs),
    /// Print the model at a pose: leg lengths, Jacobian J, mass matrix M, V·Ẋ, G and the hold
    /// voltages; or, with --workspace, the reachable region (table, JSON, SVG heat map).
    Inspect(inspect::InspectArgs),
    /// Join the output directories of shards (`--shard K/N`) into one summary.json,
    /// junit.xml and sweeps.md; exits with the merged verdicts.
    Merge(merge::MergeArgs),
    /// Show a recorded run (<out>/<scenario>.mcap) in the Rerun viewer, or write it to an .rrd
    /// file: the platform in 3D and plots of pose, legs, currents, voltages, error and timing.
    Replay(replay::ReplayArgs),
    /// Measure the runner: real-time factor per core (1 kHz PID, default plant step), the
    /// recording overhead and the suite's parallel speed-up, as medians with the load average.
    Bench(bench::BenchArgs),
}

/// Runs the selected command; [`exit::code`] makes the exit code of what it returns.
pub fn dispatch(cli: Cli) -> Result<Outcome, CliError> {
    match cli.command {
        Some(Command::Validate(args)) => validate::execute(&args),
        Some(Command::Inspect(args)) => inspect::execute(&args),
        Some(Command::Merge(args)) => merge::execute(&args),
        Some(Command::Replay(args)) => replay::execute(&args),
        Some(Command::Bench(args)) => bench::execute(&args),
        None => run::execute(&cli.run),
    }
}
