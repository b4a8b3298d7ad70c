//! The run loop's one way out to the sinks that watch a run: the MCAP recorder
//! (stewart-record), the live views (stewart-viz) and the progress bar all see the same rows
//! through [`RunObserver`], in the order they were opened.

use crate::fault::FaultEvent;
use stewart_scenario::signals::SampleRow;

/// Why a run stopped before its last sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Cut {
    /// The target failed at an exchange; the rows seen so far are all there is.
    TargetError,
    /// SIGINT or SIGTERM stopped the run after its sample at `t_s`.
    Interrupted { signal: &'static str, t_s: f64 },
}

/// An observer (the recording, a live view) failed: its own error, which names what failed.
#[derive(Debug, Clone)]
pub struct ObserverError(std::sync::Arc<dyn std::error::Error + Send + Sync>);

impl ObserverError {
    pub fn new(error: impl std::error::Error + Send + Sync + 'static) -> Self {
        ObserverError(std::sync::Arc::new(error))
    }
}

impl std::fmt::Display for ObserverError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

impl std::error::Error for ObserverError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.0.source()
    }
}

/// A sink of one run's sample rows.
pub trait RunObserver {
    /// The row of sample `k` and the faults that fired at it.
    fn sample(
        &mut self,
        k: u64,
        row: &SampleRow,
        faults: &[FaultEvent],
    ) -> Result<(), ObserverError>;

    /// The run reached its end: its last sample, or the last one before the plant diverged.
    fn complete(&mut self) -> Result<(), ObserverError> {
        Ok(())
    }

    /// The run was cut short: keep what can be kept. Returns what was kept, appended to the
    /// run's error (`"; recording kept up to t = … s"`), or an empty text.
    fn cut(&mut self, cut: Cut) -> Result<String, ObserverError> {
        let _ = cut;
        Ok(String::new())
    }
}

/// The observers of one run, opened once its target answered the handshake.
pub type Observers<'a> = Vec<Box<dyn RunObserver + 'a>>;

impl RunObserver for &crate::progress::ScenarioProgress {
    fn sample(&mut self, k: u64, _: &SampleRow, _: &[FaultEvent]) -> Result<(), ObserverError> {
        crate::progress::ScenarioProgress::sample(self, k);
        Ok(())
    }
}
