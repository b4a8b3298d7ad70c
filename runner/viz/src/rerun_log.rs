//! The one place that turns a sample into Rerun log calls; `replay` (from an MCAP) and
//! `--rerun-live` (while a scenario runs) both use it, so both show the same thing.
//!
//! Entity tree (the blueprint in [`super::blueprint`] lays it out):
//! - `world` — base frame, Z up. `world/base/plate` (static), `world/platform` (transform =
//!   pose, eq. 7's `R` and `P`) with `world/platform/plate`, `world/reference` (transform =
//!   reference pose) with a translucent `world/reference/plate` ghost, `world/legs` (six line
//!   strips `b_i → R·p_i + P`, coloured by |current| from blue (0) to red (stall current)),
//!   `world/reference_legs` (thin translucent strips for the reference pose).
//! - `plots/...` — one entity per plot, each holding several series (`Scalars` instances):
//!   `position`, `attitude` (pose vs reference), `leg_length`, `leg_length_error`, `current`,
//!   `voltage`, `position_error`, `attitude_error`, `timing`.
//! - `run/scenario` — the scenario text and the run metadata.
//!
//! The timeline is [`SIM_TIME`]: simulation time in seconds.

use rerun::RecordingStream;
use stewart_model::Params;
use stewart_record::scene::{quaternion_from_euler, rotate, SceneGeometry};
use stewart_scenario::signals::{SampleRow, SignalGroup, SignalId, LEG_NUMBERS, TIMING_TERMS};

/// The Rerun timeline: simulation time, seconds.
pub const SIM_TIME: &str = "sim_time";

/// Drawn thickness of the plates, metres.
const PLATE_THICKNESS_M: f32 = 0.006;
const LEG_RADIUS_M: f32 = 0.006;
const REFERENCE_LEG_RADIUS_M: f32 = 0.002;

/// A time-series plot: its entity path, its unit and the row columns it shows with their names.
pub struct Plot {
    pub path: &'static str,
    pub title: &'static str,
    series: Vec<(String, usize)>,
}

fn pose_series(axes: std::ops::Range<usize>, reference: bool) -> Vec<(String, usize)> {
    let mut series = Vec::new();
    for group in [SignalGroup::Pose, SignalGroup::Reference] {
        if group == SignalGroup::Reference && !reference {
            continue;
        }
        for axis in axes.clone() {
            let id = SignalId::new(group, axis);
            series.push((id.to_string(), id.column()));
        }
    }
    series
}

fn group_series(group: SignalGroup, components: std::ops::Range<usize>) -> Vec<(String, usize)> {
    components
        .map(|c| {
            let id = SignalId::new(group, c);
            (id.to_string(), id.column())
        })
        .collect()
}

/// Every plot, in the order the blueprint shows them.
pub fn plots() -> Vec<Plot> {
    vec![
        Plot {
            path: "plots/position",
            title: "position vs reference (m)",
            series: pose_series(0..3, true),
        },
        Plot {
            path: "plots/attitude",
            title: "attitude vs reference (rad)",
            series: pose_series(3..6, true),
        },
        Plot {
            path: "plots/leg_length",
            title: "leg lengths (m)",
            series: group_series(SignalGroup::LegLength, 0..LEG_NUMBERS.len()),
        },
        Plot {
            path: "plots/leg_length_error",
            title: "leg length error, reference − measured (m)",
            series: group_series(SignalGroup::LegError, 0..LEG_NUMBERS.len()),
        },
        Plot {
            path: "plots/current",
            title: "motor currents (A)",
            series: group_series(SignalGroup::Current, 0..LEG_NUMBERS.len()),
        },
        Plot {
            path: "plots/voltage",
            title: "motor voltages (V)",
            series: group_series(SignalGroup::Voltage, 0..LEG_NUMBERS.len()),
        },
        Plot {
            path: "plots/position_error",
            title: "position error (m)",
            series: group_series(SignalGroup::Error, 0..3),
        },
        Plot {
            path: "plots/attitude_error",
            title: "attitude error (rad)",
            series: group_series(SignalGroup::Error, 3..6),
        },
        Plot {
            path: "plots/timing",
            title: "controller timing (s)",
            series: group_series(SignalGroup::Timing, 0..TIMING_TERMS.len()),
        },
    ]
}

/// Six distinguishable colours for legs 1–6 / axes, and lighter ones for references.
const PALETTE: [(u8, u8, u8); 6] = [
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
];

fn series_color(plot_index: usize, series_index: usize, series_count: usize) -> rerun::Color {
    // Pose plots: actual axes then reference axes; the reference takes the same hue, lighter.
    let pose_plot = plot_index < 2;
    let (hue, light) = if pose_plot {
        (series_index % 3, series_index >= series_count / 2)
    } else {
        (series_index % PALETTE.len(), false)
    };
    let (r, g, b) = PALETTE[hue];
    if light {
        let lighten = |c: u8| c + (255 - c) / 2;
        rerun::Color::from_rgb(lighten(r), lighten(g), lighten(b))
    } else {
        rerun::Color::from_rgb(r, g, b)
    }
}

/// Colour of a leg carrying `current_a`: blue at 0 A to red at the stall current.
pub fn leg_color(current_a: f64, stall_current_a: f64) -> rerun::Color {
    let s = if stall_current_a > 0.0 && current_a.is_finite() {
        (current_a.abs() / stall_current_a).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mix = |a: f64, b: f64| (a + (b - a) * s).round() as u8;
    rerun::Color::from_rgb(mix(40.0, 230.0), mix(110.0, 40.0), mix(220.0, 30.0))
}

fn radius_m(points: &[[f64; 3]; 6]) -> f32 {
    points
        .iter()
        .map(|p| (p[0] * p[0] + p[1] * p[1]).sqrt())
        .fold(0.0, f64::max) as f32
}

fn pose_of(row: &SampleRow, group: SignalGroup) -> [f64; 6] {
    std::array::from_fn(|i| row[SignalId::new(group, i).column()])
}

/// `b_i → R·p_i + P` for each leg at `pose` (eq. 7), as f32 points for Rerun.
fn leg_strips(geometry: &SceneGeometry, pose: &[f64; 6]) -> Vec<[[f32; 3]; 2]> {
    let q = quaternion_from_euler(pose[3], pose[4], pose[5]);
    geometry
        .base_joints_m
        .iter()
        .zip(&geometry.platform_joints_m)
        .map(|(b, p)| {
            let top = rotate(q, *p);
            [
                [b[0] as f32, b[1] as f32, b[2] as f32],
                [
                    (top[0] + pose[0]) as f32,
                    (top[1] + pose[1]) as f32,
                    (top[2] + pose[2]) as f32,
                ],
            ]
        })
        .collect()
}

fn transform(pose: &[f64; 6]) -> rerun::Transform3D {
    let q = quaternion_from_euler(pose[3], pose[4], pose[5]);
    rerun::Transform3D::from_translation_rotation(
        [pose[0] as f32, pose[1] as f32, pose[2] as f32],
        rerun::Quaternion::from_xyzw(q.map(|c| c as f32)),
    )
}

/// Logs one run into a recording stream: static parts once, then one call per sample.
pub struct RerunLogger {
    geometry: SceneGeometry,
    stall_current_a: f64,
    plots: Vec<Plot>,
}

impl RerunLogger {
    pub fn new(geometry: SceneGeometry, params: &Params) -> Self {
        RerunLogger {
            geometry,
            stall_current_a: params.drive.supply_voltage_v / params.motor.resistance_ohm,
            plots: plots(),
        }
    }

    /// The parts that do not change: coordinates, plates, series names and colours, and the
    /// scenario text (`metadata` as `key: value` lines, the scenario YAML last).
    pub fn log_static(
        &self,
        rec: &RecordingStream,
        metadata: &[(String, String)],
    ) -> rerun::RecordingStreamResult<()> {
        rec.log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
        let base_radius = radius_m(&self.geometry.base_joints_m);
        let platform_radius = radius_m(&self.geometry.platform_joints_m);
        rec.log_static(
            "world/base/plate",
            &rerun::Cylinders3D::from_lengths_and_radii([PLATE_THICKNESS_M], [base_radius])
                .with_centers([[0.0, 0.0, -PLATE_THICKNESS_M / 2.0]])
                .with_colors([rerun::Color::from_rgb(90, 90, 102)]),
        )?;
        rec.log_static(
            "world/platform/plate",
            &rerun::Cylinders3D::from_lengths_and_radii([PLATE_THICKNESS_M], [platform_radius])
                .with_colors([rerun::Color::from_unmultiplied_rgba(51, 128, 204, 230)]),
        )?;
        rec.log_static(
            "world/reference/plate",
            &rerun::Cylinders3D::from_lengths_and_radii([PLATE_THICKNESS_M], [platform_radius])
                .with_colors([rerun::Color::from_unmultiplied_rgba(120, 220, 120, 70)]),
        )?;
        for (plot_index, plot) in self.plots.iter().enumerate() {
            let count = plot.series.len();
            rec.log_static(
                plot.path,
                &rerun::SeriesLines::new()
                    .with_names(plot.series.iter().map(|(name, _)| name.as_str()))
                    .with_colors((0..count).map(|i| series_color(plot_index, i, count))),
            )?;
        }
        let mut text = String::new();
        let mut yaml = None;
        for (key, value) in metadata {
            match key.as_str() {
                "scenario_yaml" => yaml = Some(value.as_str()),
                "params_json" => {}
                _ => text.push_str(&format!("- **{key}**: {value}\n")),
            }
        }
        if let Some(yaml) = yaml {
            text.push_str(&format!("\n```yaml\n{yaml}\n```\n"));
        }
        rec.log_static("run/scenario", &rerun::TextDocument::from_markdown(text))?;
        Ok(())
    }

    /// Logs one controller sample at its simulation time.
    pub fn log_sample(
        &self,
        rec: &RecordingStream,
        row: &SampleRow,
    ) -> rerun::RecordingStreamResult<()> {
        rec.set_duration_secs(SIM_TIME, row[0]);
        let pose = pose_of(row, SignalGroup::Pose);
        let reference = pose_of(row, SignalGroup::Reference);
        rec.log("world/platform", &transform(&pose))?;
        rec.log("world/reference", &transform(&reference))?;
        let colors = (0..6).map(|i| {
            leg_color(
                row[SignalId::new(SignalGroup::Current, i).column()],
                self.stall_current_a,
            )
        });
        rec.log(
            "world/legs",
            &rerun::LineStrips3D::new(leg_strips(&self.geometry, &pose))
                .with_radii([LEG_RADIUS_M])
                .with_colors(colors)
                .with_labels(LEG_NUMBERS.iter().map(|n| format!("leg {n}"))),
        )?;
        rec.log(
            "world/reference_legs",
            &rerun::LineStrips3D::new(leg_strips(&self.geometry, &reference))
                .with_radii([REFERENCE_LEG_RADIUS_M])
                .with_colors([rerun::Color::from_unmultiplied_rgba(120, 220, 120, 90)]),
        )?;
        for plot in &self.plots {
            rec.log(
                plot.path,
                &rerun::Scalars::new(plot.series.iter().map(|(_, column)| row[*column])),
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn leg_strips_end_at_the_leg_lengths() {
        // |R·p_i + P − b_i| is the leg length L_i of eq. 7: compare with the model's IK.
        let params = Params::default();
        let geometry = stewart_model::Geometry::from_params(&params);
        let scene = SceneGeometry {
            base_joints_m: geometry.base_joints_m,
            platform_joints_m: geometry.platform_joints_m,
        };
        let pose = [0.01, -0.02, 0.26, 0.05, -0.03, 0.1];
        let lengths = stewart_model::inverse_kinematics(&geometry, &pose).length_m;
        for (strip, length) in leg_strips(&scene, &pose).iter().zip(lengths) {
            let d: f64 = (0..3)
                .map(|k| f64::from(strip[1][k] - strip[0][k]).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!((d - length).abs() < 1e-6, "{d} vs {length}");
        }
    }

    #[test]
    fn every_plot_series_is_a_distinct_column() {
        let mut columns: Vec<usize> = plots()
            .iter()
            .flat_map(|p| p.series.iter().map(|(_, c)| *c))
            .collect();
        let count = columns.len();
        columns.sort_unstable();
        columns.dedup();
        assert_eq!(columns.len(), count);
    }

    #[test]
    fn leg_colour_runs_from_blue_at_rest_to_red_at_stall() {
        let at_rest = leg_color(0.0, 5.0).to_array();
        let at_stall = leg_color(-5.0, 5.0).to_array();
        assert!(at_rest[2] > at_rest[0]);
        assert!(at_stall[0] > at_stall[2]);
        assert_eq!(leg_color(50.0, 5.0).to_array(), at_stall);
    }
}
