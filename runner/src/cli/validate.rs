//! `stewart-run validate <SCENARIO>...`: parse and check scenarios without running them.

use crate::cli::exit::{CliError, Outcome};
use crate::scenario_args::expand_scenario_args;

#[derive(Debug, clap::Args)]
pub struct ValidateArgs {
    /// Scenario files or glob patterns (quote globs to let stewart-run expand them).
    #[arg(required = true, value_name = "SCENARIO")]
    pub scenarios: Vec<String>,
}

/// Each file's errors are reported as it is checked, with its `ok`/`error` line.
pub fn execute(args: &ValidateArgs) -> Result<Outcome, CliError> {
    let files = expand_scenario_args(&args.scenarios)?;
    let mut bad = 0;
    for file in &files {
        // A sweep is checked variant by variant.
        match stewart_scenario::sweep::plan(std::slice::from_ref(file)) {
            Ok(plan) if plan.len() == 1 && plan.item(0).variant.is_none() => {
                let item = plan.item(0);
                outln!("ok    {} ({})", file.display(), item.name);
                if let Ok(scenario) = item.materialize() {
                    stewart_scenario::reference_check::print_report(
                        scenario.reference_report.as_ref(),
                        &scenario.file,
                    );
                }
            }
            Ok(plan) => outln!("ok    {} ({} sweep variants)", file.display(), plan.len()),
            Err(errors) => {
                bad += 1;
                for e in errors {
                    eprintln!("{e}");
                }
                outln!("error {}", file.display());
            }
        }
    }
    // Across files: the scenarios of each `compare:` task run one task.
    if bad == 0 {
        if let Err(errors) = stewart_scenario::sweep::plan(&files)
            .and_then(|items| super::run::check_compare_tasks(&items))
        {
            for e in &errors {
                eprintln!("{e}");
                outln!("error {}", e.file.display());
            }
            bad = errors.len().min(files.len());
        }
    }
    outln!("{} valid, {bad} invalid", files.len() - bad);
    if bad == 0 {
        Ok(Outcome::Passed)
    } else {
        Err(CliError::Reported { count: bad })
    }
}
