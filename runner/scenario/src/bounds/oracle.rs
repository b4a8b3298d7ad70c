//! Test oracle helpers: the trace-based evaluation the runner used before it judged runs
//! online (kept verbatim but for the trace accessors), against which the tests prove the online
//! checks give bit-identical verdicts. Each family's [`Family::on_trace`](super::Family) uses
//! them.

use super::{outcome, BoundOutcome, Window};
use crate::format::sig4;
use crate::signals::{SignalId, Trace};

fn contains(window: &Window, t_s: f64) -> bool {
    window.from_s.is_none_or(|from| t_s >= from - 1e-12)
        && window.to_s.is_none_or(|to| t_s <= to + 1e-12)
}

pub fn describe(window: &Window) -> String {
    match (window.from_s, window.to_s) {
        (None, None) => String::new(),
        (from, to) => format!(
            " in [{}, {}] s",
            sig4(from.unwrap_or(0.0)),
            to.map_or("end".to_string(), sig4)
        ),
    }
}

pub fn empty_window(name: String, expected: String, window: Window) -> BoundOutcome {
    let message = format!(
        "{name}: no samples{}, expected {expected}",
        describe(&window)
    );
    outcome(name, None, &expected, false, message)
}

pub fn windowed(
    trace: &Trace,
    signal: SignalId,
    window: Window,
) -> impl Iterator<Item = (f64, f64)> + '_ {
    trace
        .series(signal)
        .filter(move |(t, _)| contains(&window, *t))
}

pub fn final_value(trace: &Trace, signal: SignalId) -> f64 {
    trace.column(signal).last().unwrap_or(f64::NAN)
}

/// The signals and windows of the families' examples, on the synthetic run of `judge`'s tests.
pub mod examples {
    use super::Window;
    use crate::signals::{SignalGroup, SignalId};

    pub const Z: SignalId = SignalId {
        group: SignalGroup::Pose,
        component: 2,
    };
    pub const ROLL: SignalId = SignalId {
        group: SignalGroup::Pose,
        component: 3,
    };
    pub const X: SignalId = SignalId {
        group: SignalGroup::Pose,
        component: 0,
    };
    pub const PITCH: SignalId = SignalId {
        group: SignalGroup::Pose,
        component: 4,
    };
    pub const LEG3: SignalId = SignalId {
        group: SignalGroup::LegLength,
        component: 2,
    };
    pub const MEASURED4: SignalId = SignalId {
        group: SignalGroup::MeasuredLeg,
        component: 3,
    };
    pub const ERROR_Z: SignalId = SignalId {
        group: SignalGroup::Error,
        component: 2,
    };
    pub const CURRENT2: SignalId = SignalId {
        group: SignalGroup::Current,
        component: 1,
    };

    /// A window of a single sample.
    pub const ONE_SAMPLE: Window = Window {
        from_s: Some(0.05),
        to_s: Some(0.05),
    };

    /// The whole run, a part of it and a window after its end.
    pub fn windows() -> [Window; 3] {
        [
            Window::default(),
            Window {
                from_s: Some(0.15),
                to_s: Some(0.3),
            },
            Window {
                from_s: Some(10.0),
                to_s: None,
            },
        ]
    }
}
