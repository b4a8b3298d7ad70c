//! What the markdown and HTML reports render of a batch, built by [`crate::batch::build`].

use super::error::NoClaims;
use super::figures::{DrawnPlot, NamedPlot};
use super::ScenarioReport;
use stewart_exec::baseline::BaselineComparison;
use stewart_exec::paper_claims::ClaimOutcome;

/// Per scenario: its plots (their files written), or why it has none.
#[derive(Debug, Default)]
pub struct ScenarioFigures {
    pub plots: Vec<DrawnPlot>,
    pub note: Option<String>,
}

/// The paper section: the claims file as given, the claims' outcomes and, aligned with them,
/// each claim's plots.
#[derive(Debug)]
pub struct PaperSection {
    pub file: String,
    pub claims: Vec<ClaimOutcome>,
    pub plots: Vec<Vec<NamedPlot>>,
}

impl PaperSection {
    /// Each claim's outcome with its plots.
    pub fn claims_with_plots(&self) -> impl Iterator<Item = (&ClaimOutcome, &[NamedPlot])> {
        self.claims.iter().zip(self.plots.iter().map(Vec::as_slice))
    }
}

/// Everything the markdown and HTML reports show.
#[derive(Debug)]
pub struct BatchReport<'a> {
    pub reports: &'a [ScenarioReport],
    pub target: String,
    /// Aligned with `reports`.
    pub figures: Vec<ScenarioFigures>,
    /// The claims, or why there are none.
    pub paper: Result<PaperSection, NoClaims>,
    pub baseline: Option<BaselineComparison>,
}

impl BatchReport<'_> {
    /// Whether the baseline comparison failed ([`BaselineComparison::failed`]).
    pub fn baseline_failed(&self) -> bool {
        self.baseline
            .as_ref()
            .is_some_and(BaselineComparison::failed)
    }
}
