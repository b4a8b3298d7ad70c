//! Progress on stderr: with a terminal, a bar per running scenario plus a total bar
//! (indicatif); without one, one plain line per finished scenario; nothing with `--quiet`.

use crate::run_report::ScenarioReport;
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicUsize, Ordering};

/// How progress is shown.
pub enum Progress {
    Quiet,
    Lines {
        total: usize,
        done: AtomicUsize,
    },
    Bars {
        multi: MultiProgress,
        total: ProgressBar,
    },
}

/// Progress of one running scenario.
pub struct ScenarioProgress {
    bar: Option<ProgressBar>,
    samples: u64,
    /// Update the bar every this many samples (about 1 % of the run).
    every: u64,
}

impl Progress {
    pub fn new(quiet: bool, scenario_count: usize) -> Progress {
        if quiet {
            return Progress::Quiet;
        }
        if !std::io::stderr().is_terminal() {
            return Progress::Lines {
                total: scenario_count,
                done: AtomicUsize::new(0),
            };
        }
        let multi = MultiProgress::with_draw_target(ProgressDrawTarget::stderr());
        let total = multi.add(ProgressBar::new(scenario_count as u64));
        total.set_style(
            ProgressStyle::with_template(
                "{prefix:>28} [{bar:30}] {pos}/{len} scenarios  {elapsed}",
            )
            .expect("static template")
            .progress_chars("=> "),
        );
        total.set_prefix("total");
        Progress::Bars { multi, total }
    }

    /// A scenario starts; `samples` is the number of controller samples it will take.
    pub fn start(&self, name: &str, samples: u64) -> ScenarioProgress {
        let bar = match self {
            Progress::Bars { multi, total } => {
                let bar = multi.insert_before(total, ProgressBar::new(samples));
                bar.set_style(
                    ProgressStyle::with_template("{prefix:>28} [{bar:30}] {percent:>3}%")
                        .expect("static template")
                        .progress_chars("=> "),
                );
                bar.set_prefix(truncate(name, 28));
                Some(bar)
            }
            _ => None,
        };
        ScenarioProgress {
            bar,
            samples,
            every: (samples / 100).max(1),
        }
    }

    /// A scenario has finished.
    pub fn finish(&self, scenario: ScenarioProgress, report: &ScenarioReport) {
        match self {
            Progress::Quiet => {}
            Progress::Lines { total, done } => {
                let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                eprintln!(
                    "[{n}/{total}] {} ... {}",
                    report.name,
                    report.verdict.label()
                );
            }
            Progress::Bars { multi, total } => {
                if let Some(bar) = scenario.bar {
                    bar.finish_and_clear();
                    multi.remove(&bar);
                }
                total.inc(1);
                let _ = multi.println(format!("{:>28} {}", report.verdict.label(), report.name));
            }
        }
    }

    /// All scenarios have finished.
    pub fn close(&self) {
        if let Progress::Bars { total, .. } = self {
            total.finish_and_clear();
        }
    }
}

impl ScenarioProgress {
    /// Sample `k` of the run is done.
    pub fn sample(&self, k: u64) {
        if let Some(bar) = &self.bar {
            if k.is_multiple_of(self.every) || k + 1 >= self.samples {
                bar.set_position(k + 1);
            }
        }
    }
}

fn truncate(name: &str, width: usize) -> String {
    if name.chars().count() <= width {
        name.to_string()
    } else {
        name.chars()
            .take(width - 1)
            .chain(std::iter::once('…'))
            .collect()
    }
}
