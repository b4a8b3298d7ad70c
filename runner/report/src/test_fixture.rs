//! The `ScenarioReport` the writers' tests share.

use crate::{ScenarioReport, Verdict};
use stewart_scenario::scenario::schema::Expectation;

/// A report of run `name` with text that needs escaping, an error when `verdict` is `Error`,
/// fault counts, and a sweep variant when `sweep`.
pub fn report(name: &str, verdict: Verdict, sweep: bool) -> ScenarioReport {
    ScenarioReport {
        name: name.to_string(),
        file: format!("scenarios/{name}.yaml"),
        description: "a \"quoted\"\nline".to_string(),
        expect: Expectation::Pass,
        verdict,
        error: (verdict == Verdict::Error).then(|| "target error & <more>".to_string()),
        target: "sim".to_string(),
        integrator: "rk4".to_string(),
        plant_step_s: 1e-4,
        controller_period_s: 1e-3,
        duration_s: 0.5,
        simulated_s: 0.5,
        samples: 501,
        bounds: vec![],
        metrics: None,
        compare: None,
        variant: sweep.then(|| stewart_scenario::sweep::VariantInfo {
            sweep: "s".to_string(),
            index: 0,
            params: [("controller.kp".to_string(), serde_json::json!(100))].into(),
            metric: "peak_current_a".to_string(),
        }),
        timing: None,
        faults: Some(stewart_exec::fault::FaultCounts {
            retransmissions: 2,
            ..Default::default()
        }),
        wall_time_s: 0.25,
    }
}
