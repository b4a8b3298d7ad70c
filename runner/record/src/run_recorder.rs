//! The recording of one run as a [`RunObserver`]: `<out>/<scenario>.mcap`, with the run's
//! metadata, the scenario's URDF and scene, every row and every fault that fired; finished at
//! the run's end or at its cut, so that a stopped run keeps what it recorded.

use crate::error::RecordError;
use crate::scene::SceneGeometry;
use crate::{Recorder, RunMetadata};
use std::path::Path;
use stewart_exec::execute::{RunError, RunOptions};
use stewart_exec::fault::FaultEvent;
use stewart_exec::observer::{Cut, ObserverError, RunObserver};
use stewart_exec::scheduling::Scheduling;
use stewart_model::Geometry;
use stewart_scenario::format::seconds;
use stewart_scenario::plant::integrator_name;
use stewart_scenario::scenario::Scenario;
use stewart_scenario::signals::SampleRow;

/// The MCAP recording of a running scenario.
pub struct RunRecorder {
    /// `None` once finished.
    recorder: Option<Recorder>,
    /// The time of the last recorded row, s.
    last_t_s: Option<f64>,
}

impl RunRecorder {
    /// Creates `<out_dir>/<scenario>.mcap` and writes its header records; `scheduling` is the
    /// run loop thread's in real-time pacing on a hardware target (summary.json's
    /// `timing.scheduling`), `None` otherwise.
    pub fn open(
        scenario: &Scenario,
        out_dir: &Path,
        options: &RunOptions,
        scheduling: Option<Scheduling>,
    ) -> Result<RunRecorder, RunError> {
        let geometry = Geometry::from_params(&scenario.params);
        let metadata = RunMetadata {
            scenario_name: scenario.name.clone(),
            scenario_yaml: scenario.yaml_text.clone(),
            params_json: serde_json::to_string(&scenario.params).unwrap_or_default(),
            integrator: integrator_name(scenario),
            plant_step_s: scenario.plant_step_s,
            controller_period_s: scenario.controller_period_s,
            target: options.target_name.clone(),
            pacing: stewart_exec::target::timing::mode_pacing_name(
                options.pacing,
                options.pipelined,
            )
            .to_string(),
            scheduling: scheduling.map(Scheduling::name),
        };
        let scene = SceneGeometry {
            base_joints_m: geometry.base_joints_m,
            platform_joints_m: geometry.platform_joints_m,
        };
        let path = out_dir.join(format!("{}.mcap", scenario.name));
        let robot_description = crate::robot::urdf(&scenario.params);
        let recorder = Recorder::create(&path, &metadata, scene, &robot_description)
            .map_err(ObserverError::new)?;
        Ok(RunRecorder {
            recorder: Some(recorder),
            last_t_s: None,
        })
    }
}

impl RunObserver for RunRecorder {
    fn sample(
        &mut self,
        _: u64,
        row: &SampleRow,
        faults: &[FaultEvent],
    ) -> Result<(), ObserverError> {
        let Some(recorder) = self.recorder.as_mut() else {
            return Ok(());
        };
        let write_error = |e| ObserverError::new(RecordError::Sample(e));
        recorder.record(row).map_err(write_error)?;
        for event in faults {
            recorder.record_fault(event).map_err(write_error)?;
        }
        self.last_t_s = Some(row[0]);
        Ok(())
    }

    fn complete(&mut self) -> Result<(), ObserverError> {
        match self.recorder.take() {
            Some(recorder) => recorder
                .finish()
                .map_err(|e| ObserverError::new(RecordError::Finish(e))),
            None => Ok(()),
        }
    }

    fn cut(&mut self, cut: Cut) -> Result<String, ObserverError> {
        let Some(recorder) = self.recorder.take() else {
            return Ok(String::new());
        };
        let (finished, kept_s) = match cut {
            Cut::TargetError => (recorder.finish(), self.last_t_s.unwrap_or(0.0)),
            Cut::Interrupted { signal, t_s } => (recorder.finish_interrupted(signal, t_s), t_s),
        };
        Ok(match finished {
            Ok(()) => format!("; recording kept up to t = {} s", seconds(kept_s)),
            Err(e) => format!("; the recording could not be finished: {e}"),
        })
    }
}
