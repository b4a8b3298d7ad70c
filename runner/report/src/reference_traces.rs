//! Rewriting the baseline's reference traces (`--update-baseline`): one CSV per trace
//! specification of a scenario, from its run.

use crate::error::ReportError;
use std::path::Path;
use stewart_exec::baseline::{trace_path, BaselineFile};
use stewart_exec::trace_compare;
use stewart_scenario::signals::{SignalId, Trace};

/// Writes the reference CSVs of the scenario's trace specifications from this run.
pub fn write_traces(
    baseline: &BaselineFile,
    baseline_path: &Path,
    scenario: &str,
    trace: &Trace,
) -> Result<(), ReportError> {
    let Some(expected) = baseline.scenarios.get(scenario) else {
        return Ok(());
    };
    for spec in &expected.traces {
        let signal = SignalId::parse(&spec.signal).expect("checked when loading");
        let series: Vec<(f64, f64)> = trace.series(signal).collect();
        let path = trace_path(baseline_path, spec);
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(ReportError::create_dir(dir))?;
        }
        stewart_scenario::atomic_file::write(&path, trace_compare::csv_text(&spec.signal, &series))
            .map_err(ReportError::write(&path))?;
    }
    Ok(())
}
