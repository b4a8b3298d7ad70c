//! The plot topics: `sensor_msgs/msg/JointState` messages, which Rerun plots as they are (one
//! time-series view each of `<topic>/position`, `<topic>/velocity` and `<topic>/effort`, series
//! named from `name[]`) and Foxglove can plot too. Each array holds one group of signals, so
//! every view is one plot:
//!
//! | topic | `name[]` | `position` | `velocity` | `effort` |
//! |---|---|---|---|---|
//! | `/pose` | `x` … `yaw`, `x_ref` … `yaw_ref` | pose, then reference (m, rad) | pose rate (m/s, rad/s) | tracking error, reference − pose (m, rad) |
//! | `/legs` | `leg1` … `leg6`, `leg1_ref` … `leg6_ref` | leg length, then reference leg length (m) | leg rate (m/s) | leg length error, reference − measured (m) |
//! | `/motors` | `leg1` … `leg6` | current (A) | voltage (V) | force on the leg (N) |
//!
//! A shorter array takes the first names (`/pose` velocity `x` is the rate of `x`).

use super::ros2;
use stewart_scenario::signals::{SampleRow, SignalGroup, SignalId, LEG_NUMBERS, POSE_AXES};

/// One JointState topic: its name, series names and the row columns of each array.
#[derive(Debug, Clone)]
pub struct PlotTopic {
    pub topic: &'static str,
    pub names: Vec<String>,
    pub position: Vec<usize>,
    pub velocity: Vec<usize>,
    pub effort: Vec<usize>,
}

fn columns(groups: &[SignalGroup]) -> Vec<usize> {
    groups
        .iter()
        .flat_map(|&group| SignalId::of_group(group).map(SignalId::column))
        .collect()
}

fn leg_names(suffix: &str) -> impl Iterator<Item = String> + '_ {
    LEG_NUMBERS.iter().map(move |n| format!("leg{n}{suffix}"))
}

/// `/pose`: the pose against its reference, its rate and the tracking error.
pub fn pose() -> PlotTopic {
    let names = POSE_AXES
        .iter()
        .map(|a| a.to_string())
        .chain(POSE_AXES.iter().map(|a| format!("{a}_ref")))
        .collect();
    PlotTopic {
        topic: "/pose",
        names,
        position: columns(&[SignalGroup::Pose, SignalGroup::Reference]),
        velocity: columns(&[SignalGroup::PoseRate]),
        effort: columns(&[SignalGroup::Error]),
    }
}

/// `/legs`: the leg lengths against their references, their rates and errors.
pub fn legs() -> PlotTopic {
    PlotTopic {
        topic: "/legs",
        names: leg_names("").chain(leg_names("_ref")).collect(),
        position: columns(&[SignalGroup::LegLength, SignalGroup::ReferenceLeg]),
        velocity: columns(&[SignalGroup::LegRate]),
        effort: columns(&[SignalGroup::LegError]),
    }
}

/// `/motors`: current, voltage and force of each leg's motor.
pub fn motors() -> PlotTopic {
    PlotTopic {
        topic: "/motors",
        names: leg_names("").collect(),
        position: columns(&[SignalGroup::Current]),
        velocity: columns(&[SignalGroup::Voltage]),
        effort: columns(&[SignalGroup::Force]),
    }
}

impl PlotTopic {
    /// Appends the JointState of `row` stamped `t_ns`.
    pub fn encode(&self, t_ns: u64, row: &SampleRow, out: &mut Vec<u8>) {
        let pick = |columns: &[usize]| -> Vec<f64> { columns.iter().map(|&c| row[c]).collect() };
        ros2::encode_joint_state(
            t_ns,
            &self.names,
            &pick(&self.position),
            &pick(&self.velocity),
            &pick(&self.effort),
            out,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_array_has_a_name_for_each_value() {
        for plot in [pose(), legs(), motors()] {
            for array in [&plot.position, &plot.velocity, &plot.effort] {
                assert!(
                    !array.is_empty(),
                    "{}: an empty array is an empty view",
                    plot.topic
                );
                assert!(array.len() <= plot.names.len(), "{}", plot.topic);
            }
        }
    }
}
