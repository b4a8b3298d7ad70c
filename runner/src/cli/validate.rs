//! `stewart-run validate <SCENARIO>...`: parse and check scenarios without running them.

use super::{expand_scenario_args, EXIT_BAD_INPUT, EXIT_PASSED};
use crate::scenario;

#[derive(Debug, clap::Args)]
pub struct ValidateArgs {
    /// Scenario files or glob patterns (quote globs to let stewart-run expand them).
    #[arg(required = true, value_name = "SCENARIO")]
    pub scenarios: Vec<String>,
}

pub fn execute(args: &ValidateArgs) -> u8 {
    let files = match expand_scenario_args(&args.scenarios) {
        Ok(files) => files,
        Err(message) => {
            eprintln!("error: {message}");
            return EXIT_BAD_INPUT;
        }
    };
    let mut bad = 0;
    for file in &files {
        match scenario::load(file) {
            Ok(s) => {
                println!("ok    {} ({})", file.display(), s.name);
                crate::reference_check::print_report(&s);
            }
            Err(e) => {
                bad += 1;
                eprintln!("{e}");
                println!("error {}", file.display());
            }
        }
    }
    println!("{} valid, {bad} invalid", files.len() - bad);
    if bad == 0 {
        EXIT_PASSED
    } else {
        EXIT_BAD_INPUT
    }
}
