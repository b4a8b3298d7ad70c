//! `stewart-run`: runs YAML scenarios against a Stewart-platform controller (in-process `sim`,
//! the firmware in QEMU, or a board on a serial port), records MCAP and writes a summary.
//!
//! Exit codes: 0 all scenarios passed, 1 a scenario failed its bounds (or an expected failure
//! passed), 2 bad input or a target error, 130/143 interrupted by SIGINT/SIGTERM.

#[macro_use]
extern crate stewart_scenario;

mod cli;
mod out_lock;
mod scenario_args;
mod shard;
mod shard_manifest;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = cli::Cli::parse();
    ExitCode::from(cli::exit::code(cli::dispatch(cli)))
}
