//! What one scenario's run produces: its verdict and everything summary.json says of it.

use crate::metrics::Metrics;
use serde::{Deserialize, Serialize};
use stewart_scenario::bounds::BoundOutcome;
use stewart_scenario::scenario::schema::Expectation;
use stewart_scenario::scenario::Scenario;

/// The verdict of one scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Expected to pass and every bound held.
    Pass,
    /// Expected to pass and a bound was violated.
    Fail,
    /// Marked `expect: fail` and a bound was violated, as intended (counts as passed).
    ExpectedFail,
    /// Marked `expect: fail` but every bound held (counts as failed).
    UnexpectedPass,
    /// The scenario could not be run: bad input, a target error or an internal error.
    Error,
}

impl Verdict {
    /// From the expectation and whether every bound held.
    pub fn judge(expect: Expectation, all_bounds_held: bool) -> Verdict {
        match (expect, all_bounds_held) {
            (Expectation::Pass, true) => Verdict::Pass,
            (Expectation::Pass, false) => Verdict::Fail,
            (Expectation::Fail, false) => Verdict::ExpectedFail,
            (Expectation::Fail, true) => Verdict::UnexpectedPass,
        }
    }

    /// Whether the verdict counts as passed for the exit code.
    pub fn is_success(self) -> bool {
        matches!(self, Verdict::Pass | Verdict::ExpectedFail)
    }

    pub fn label(self) -> &'static str {
        match self {
            Verdict::Pass => "pass",
            Verdict::Fail => "FAIL",
            Verdict::ExpectedFail => "expected fail",
            Verdict::UnexpectedPass => "UNEXPECTED PASS",
            Verdict::Error => "ERROR",
        }
    }
}

/// summary.json's `totals`: the runs of a batch by verdict.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Totals {
    pub scenarios: usize,
    pub passed: usize,
    pub failed: usize,
    pub errors: usize,
}

impl Totals {
    /// Counts one more run.
    pub fn add(&mut self, verdict: Verdict) {
        self.scenarios += 1;
        match verdict {
            Verdict::Pass | Verdict::ExpectedFail => self.passed += 1,
            Verdict::Fail | Verdict::UnexpectedPass => self.failed += 1,
            Verdict::Error => self.errors += 1,
        }
    }

    /// The totals of these verdicts.
    pub fn of(verdicts: impl IntoIterator<Item = Verdict>) -> Totals {
        let mut totals = Totals::default();
        verdicts.into_iter().for_each(|v| totals.add(v));
        totals
    }
}

/// Everything known about one scenario's run (read back from summary.json by
/// `stewart-run merge`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ScenarioReport {
    pub name: String,
    /// The scenario file as given on the command line.
    pub file: String,
    pub description: String,
    pub expect: Expectation,
    pub verdict: Verdict,
    /// Why the run could not be completed (verdict `error`).
    pub error: Option<String>,
    pub target: String,
    pub integrator: String,
    pub plant_step_s: f64,
    pub controller_period_s: f64,
    pub duration_s: f64,
    /// Simulated time actually reached (less than `duration_s` if the plant diverged).
    pub simulated_s: f64,
    pub samples: usize,
    pub bounds: Vec<BoundOutcome>,
    pub metrics: Option<Metrics>,
    /// The sweep this run is a variant of, and its values.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub variant: Option<stewart_scenario::sweep::VariantInfo>,
    /// The `compare:` task of the scenario and its law (`law_comparison`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub compare: Option<ComparedLaw>,
    /// Faults injected during the run (scenarios with `faults:`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub faults: Option<crate::fault::FaultCounts>,
    /// Link timing: latency and compute-time distributions, retransmissions, misses, the
    /// wire-limited and achieved loop rates (zeros, and no baud or rates, for `sim`).
    pub timing: Option<crate::target::timing::TimingSummary>,
    /// Wall-clock time of the run: printed on stdout, never written to files.
    #[serde(skip)]
    pub wall_time_s: f64,
}

impl ScenarioReport {
    /// Simulated seconds per wall-clock second.
    pub fn real_time_factor(&self) -> f64 {
        if self.wall_time_s > 0.0 {
            self.simulated_s / self.wall_time_s
        } else {
            f64::INFINITY
        }
    }
}

/// `compare` of a scenario's summary.json entry: its task and the law (`controller.kind`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ComparedLaw {
    pub task: String,
    pub law: String,
}

impl ComparedLaw {
    /// Of a resolved scenario, `None` without `compare:`.
    pub fn of(scenario: &Scenario) -> Option<ComparedLaw> {
        scenario.compare.as_ref().map(|c| ComparedLaw {
            task: c.task.clone(),
            law: scenario.controller.kind().name().to_string(),
        })
    }
}
