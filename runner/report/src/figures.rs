//! The plots of one scenario, built from its recorded trace and decimated for drawing:
//! pose vs reference per moving axis, leg lengths, currents, voltages and tracking error.

use super::svg_plot::{decimate_min_max, DrawnSvg, LinePlot, LineStyle, Series};
use crate::error::ReportError;
use std::path::Path;
use stewart_scenario::signals::{SignalGroup, SignalId, Trace, POSE_AXES};

/// A plot and the file stem it is written under (`<out>/plots/<stem>.svg`).
#[derive(Debug, Clone, PartialEq)]
pub struct NamedPlot {
    pub file_stem: String,
    pub plot: LinePlot,
}

/// A plot once drawn: its file `<out>/plots/<stem>.svg` is written and only what the reports
/// show of it is kept (its points are not).
#[derive(Debug, Clone, PartialEq)]
pub struct DrawnPlot {
    pub file_stem: String,
    pub title: String,
    /// The `<svg>` element report.html inlines ([`NamedPlot::html_svg_element`]).
    pub svg_element: String,
}

impl NamedPlot {
    /// The `<svg>` element report.html inlines; its clip id `clip-<stem>` is unique there.
    pub fn html_svg_element(&self) -> String {
        self.plot.to_svg_element(&self.clip_id())
    }

    fn clip_id(&self) -> String {
        format!("clip-{}", self.file_stem)
    }

    /// Writes the plot to `<plots_dir>/<stem>.svg`.
    pub fn write_svg(&self, plots_dir: &Path) -> Result<(), ReportError> {
        self.write_drawn(plots_dir, &self.plot.draw())
    }

    fn write_drawn(&self, plots_dir: &Path, drawn: &DrawnSvg) -> Result<(), ReportError> {
        let path = plots_dir.join(format!("{}.svg", self.file_stem));
        stewart_scenario::atomic_file::write(&path, drawn.document())
            .map_err(ReportError::write(&path))
    }

    /// Writes the plot's file and keeps what the reports show of it (drawn once for both).
    pub fn draw(&self, plots_dir: &Path) -> Result<DrawnPlot, ReportError> {
        let drawn = self.plot.draw();
        self.write_drawn(plots_dir, &drawn)?;
        Ok(DrawnPlot {
            file_stem: self.file_stem.clone(),
            title: self.plot.title.clone(),
            svg_element: drawn.element(&self.clip_id()),
        })
    }
}

/// Movement below this (m or rad) counts as "not moving" when choosing what to plot.
const STILL: f64 = 1e-6;

/// The signal groups [`scenario_plots`] reads (which of their signals it draws depends on which
/// axes move).
const GROUPS_READ: [SignalGroup; 6] = [
    SignalGroup::Pose,
    SignalGroup::Reference,
    SignalGroup::Error,
    SignalGroup::LegLength,
    SignalGroup::Current,
    SignalGroup::Voltage,
];

/// Every signal [`scenario_plots`] may read besides `t`.
pub fn signals_read() -> impl Iterator<Item = SignalId> {
    GROUPS_READ.into_iter().flat_map(SignalId::of_group)
}

/// `(t, value)` of one signal, decimated for drawing.
pub fn decimated(trace: &Trace, signal: SignalId) -> Vec<(f64, f64)> {
    let full: Vec<(f64, f64)> = trace.series(signal).collect();
    decimate_min_max(&full)
}

fn span(trace: &Trace, signal: SignalId) -> f64 {
    let (lo, hi) = trace
        .column(signal)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if hi >= lo {
        hi - lo
    } else {
        0.0
    }
}

/// Pose axes whose pose or reference moves; z when none does.
pub fn moving_axes(trace: &Trace) -> Vec<usize> {
    let moving: Vec<usize> = (0..6)
        .filter(|&axis| {
            span(trace, SignalId::new(SignalGroup::Pose, axis)) > STILL
                || span(trace, SignalId::new(SignalGroup::Reference, axis)) > STILL
        })
        .collect();
    if moving.is_empty() {
        vec![2]
    } else {
        moving
    }
}

fn axis_label(group: SignalGroup, axis: usize) -> String {
    format!("{} [{}]", POSE_AXES[axis], group.unit(axis))
}

fn six_legs(trace: &Trace, group: SignalGroup, title: String, y_label: &str) -> LinePlot {
    LinePlot {
        title,
        x_label: "t [s]".into(),
        y_label: y_label.into(),
        series: (0..6)
            .map(|leg| Series {
                label: format!("leg {}", leg + 1),
                points: decimated(trace, SignalId::new(group, leg)),
                // Equal legs (a heave) overlap exactly: each dash pattern lets the others show.
                style: LineStyle::Pattern(leg),
                colour: leg,
            })
            .collect(),
    }
}

/// Every plot of one scenario.
pub fn scenario_plots(scenario: &str, trace: &Trace) -> Vec<NamedPlot> {
    let mut plots = Vec::new();
    let axes = moving_axes(trace);
    for &axis in &axes {
        let name = POSE_AXES[axis];
        plots.push(NamedPlot {
            file_stem: format!("{scenario}_pose_{name}"),
            plot: LinePlot {
                title: format!("{scenario}: pose.{name} vs reference"),
                x_label: "t [s]".into(),
                y_label: axis_label(SignalGroup::Pose, axis),
                series: vec![
                    Series {
                        label: format!("pose.{name}"),
                        points: decimated(trace, SignalId::new(SignalGroup::Pose, axis)),
                        style: LineStyle::Solid,
                        colour: 0,
                    },
                    Series {
                        label: format!("reference.{name}"),
                        points: decimated(trace, SignalId::new(SignalGroup::Reference, axis)),
                        style: LineStyle::Dashed,
                        colour: 1,
                    },
                ],
            },
        });
    }
    plots.push(NamedPlot {
        file_stem: format!("{scenario}_leg_lengths"),
        plot: six_legs(
            trace,
            SignalGroup::LegLength,
            format!("{scenario}: leg lengths"),
            "leg length [m]",
        ),
    });
    plots.push(NamedPlot {
        file_stem: format!("{scenario}_currents"),
        plot: six_legs(
            trace,
            SignalGroup::Current,
            format!("{scenario}: motor currents"),
            "current [A]",
        ),
    });
    plots.push(NamedPlot {
        file_stem: format!("{scenario}_voltages"),
        plot: six_legs(
            trace,
            SignalGroup::Voltage,
            format!("{scenario}: commanded voltages"),
            "voltage [V]",
        ),
    });
    for (kind, range, unit) in [("position", 0..3, "m"), ("orientation", 3..6, "rad")] {
        let shown: Vec<usize> = range.filter(|a| axes.contains(a)).collect();
        if shown.is_empty() {
            continue;
        }
        plots.push(NamedPlot {
            file_stem: format!("{scenario}_error_{kind}"),
            plot: LinePlot {
                title: format!("{scenario}: tracking error (reference − pose), {kind}"),
                x_label: "t [s]".into(),
                y_label: format!("error [{unit}]"),
                series: shown
                    .iter()
                    .map(|&axis| Series {
                        label: format!("error.{}", POSE_AXES[axis]),
                        points: decimated(trace, SignalId::new(SignalGroup::Error, axis)),
                        style: LineStyle::Solid,
                        colour: axis,
                    })
                    .collect(),
            },
        });
    }
    plots
}

#[cfg(test)]
mod tests {
    use super::*;
    use stewart_scenario::signals::SIGNAL_COUNT;

    #[test]
    fn the_plots_read_only_the_signals_they_state() {
        // Every axis moves, so every plot is drawn: any signal read but not stated panics.
        let mut trace = Trace::keeping(300, signals_read());
        for k in 0..300 {
            let mut row: [f64; SIGNAL_COUNT] =
                std::array::from_fn(|c| (k as f64 * 0.01 + c as f64).sin() * 1e-3);
            row[0] = k as f64 * 0.001;
            trace.push(&row);
        }
        let plots = scenario_plots("s", &trace);
        let stems: Vec<&str> = plots.iter().map(|p| p.file_stem.as_str()).collect();
        assert_eq!(
            stems,
            [
                "s_pose_x",
                "s_pose_y",
                "s_pose_z",
                "s_pose_roll",
                "s_pose_pitch",
                "s_pose_yaw",
                "s_leg_lengths",
                "s_currents",
                "s_voltages",
                "s_error_position",
                "s_error_orientation"
            ]
        );
    }
}
