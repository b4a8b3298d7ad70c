//! The open-loop replay of a run, for the HIL check of the paper (Section IV): the response
//! with the controller on the target equals the response to the same voltages applied
//! directly. The voltages the controller sent (recorded in the run) are applied open loop,
//! sample by sample with the same zero-order hold, to a fresh plant built from the same
//! scenario; the poses are compared sample by sample.

use stewart_scenario::plant::build_plant;
use stewart_scenario::scenario::Scenario;
use stewart_scenario::signals::{SignalGroup, SignalId, Trace};

/// The difference between a closed-loop run and the open-loop replay of its voltages.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayDifference {
    /// max over samples and x, y, z of |pose_run − pose_replay|, m.
    pub max_abs_position_m: f64,
    /// max over samples and roll, pitch, yaw, rad.
    pub max_abs_angle_rad: f64,
    /// Time of the largest position difference, s.
    pub at_t_s: f64,
    pub compared_samples: usize,
    /// `(t, pose)` of the replay, one per compared sample (for plots).
    pub replay_pose: Vec<(f64, [f64; 6])>,
}

/// Why a run could not be replayed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReplayError {
    /// The model refused the scenario's plant.
    #[error(transparent)]
    Plant(#[from] stewart_model::ModelError),
    /// The replay's plant step failed after the sample at `t_s`.
    #[error("the replay diverged at t = {t_s} s: {source}")]
    Diverged {
        t_s: f64,
        source: stewart_model::PlantError,
    },
}

/// Every signal [`replay`] reads besides `t`: the voltages it applies and the poses it
/// compares.
pub fn signals_read() -> impl Iterator<Item = SignalId> {
    [SignalGroup::Voltage, SignalGroup::Pose]
        .into_iter()
        .flat_map(SignalId::of_group)
}

/// Replays the recorded voltages of `trace` through a new plant of `scenario`.
pub fn replay(scenario: &Scenario, trace: &Trace) -> Result<ReplayDifference, ReplayError> {
    let mut plant = build_plant(scenario)?;
    let column = |group, i| -> Vec<f64> { trace.column(SignalId::new(group, i)).collect() };
    let time_s: Vec<f64> = trace.column(SignalId::new(SignalGroup::Time, 0)).collect();
    let voltages_v: Vec<Vec<f64>> = (0..6)
        .map(|leg| column(SignalGroup::Voltage, leg))
        .collect();
    let recorded_pose: Vec<Vec<f64>> = (0..6).map(|axis| column(SignalGroup::Pose, axis)).collect();
    let mut result = ReplayDifference {
        max_abs_position_m: 0.0,
        max_abs_angle_rad: 0.0,
        at_t_s: 0.0,
        compared_samples: 0,
        replay_pose: Vec::with_capacity(time_s.len()),
    };
    for (k, &t_s) in time_s.iter().enumerate() {
        if k > 0 {
            let held_v: [f64; 6] = std::array::from_fn(|leg| voltages_v[leg][k - 1]);
            plant
                .step(&held_v, scenario.controller_period_s)
                .map_err(|source| ReplayError::Diverged {
                    t_s: time_s[k - 1],
                    source,
                })?;
        }
        let pose = plant.outputs().pose;
        for axis in 0..6 {
            let delta = (recorded_pose[axis][k] - pose[axis]).abs();
            if axis < 3 {
                if delta > result.max_abs_position_m {
                    result.max_abs_position_m = delta;
                    result.at_t_s = t_s;
                }
            } else {
                result.max_abs_angle_rad = result.max_abs_angle_rad.max(delta);
            }
        }
        result.compared_samples += 1;
        result.replay_pose.push((t_s, pose));
    }
    Ok(result)
}

#[cfg(test)]
mod tests {
    use super::*;
    use stewart_scenario::signals::{SampleRow, SIGNAL_COUNT};

    /// Rows recorded by stepping the scenario's plant open loop with `voltage_v(k)` at sample k.
    fn open_loop_rows(scenario: &Scenario, voltage_v: impl Fn(usize) -> f64) -> Vec<SampleRow> {
        let mut plant = build_plant(scenario).unwrap();
        (0..200)
            .map(|k| {
                let v = [voltage_v(k); 6];
                let mut row = [0.0; SIGNAL_COUNT];
                row[0] = k as f64 * scenario.controller_period_s;
                let pose = plant.outputs().pose;
                for axis in 0..6 {
                    row[SignalId::new(SignalGroup::Pose, axis).column()] = pose[axis];
                    row[SignalId::new(SignalGroup::Voltage, axis).column()] = v[axis];
                }
                plant.step(&v, scenario.controller_period_s).unwrap();
                row
            })
            .collect()
    }

    fn trace(rows: &[SampleRow]) -> Trace {
        // Only what the replay states it reads: reading anything else panics.
        let mut trace = Trace::keeping(rows.len(), signals_read());
        rows.iter().for_each(|r| trace.push(r));
        trace
    }

    #[test]
    fn the_replay_reproduces_the_run_and_sees_a_voltage_that_was_not_applied() {
        let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenarios/fig4_constant_voltage.yaml");
        let scenario = stewart_scenario::scenario::load(&file).unwrap();
        let mut rows = open_loop_rows(&scenario, |_| 1.0);
        let same = replay(&scenario, &trace(&rows)).unwrap();
        assert_eq!(same.compared_samples, 200);
        assert_eq!(same.max_abs_position_m, 0.0);
        // The plant saw 1 V throughout, but the recording claims 0.9 V from sample 100 on:
        // the replay must leave the recorded poses after t = 0.1 s, and not before.
        for row in rows.iter_mut().skip(100) {
            for leg in 0..6 {
                row[SignalId::new(SignalGroup::Voltage, leg).column()] = 0.9;
            }
        }
        let changed = replay(&scenario, &trace(&rows)).unwrap();
        assert!(changed.max_abs_position_m > 1e-7, "{changed:?}");
        assert!(changed.at_t_s > 0.1, "{}", changed.at_t_s);
        let z = SignalId::new(SignalGroup::Pose, 2).column();
        for ((t_s, pose), row) in changed.replay_pose.iter().zip(&rows).take(101) {
            assert_eq!(pose[2], row[z], "t = {t_s}");
        }
    }
}
