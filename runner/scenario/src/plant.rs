//! The plant a resolved scenario describes (stewart-model), built once for the run and once by
//! validation, so that the model's own checks surface before anything runs.

use crate::scenario::Scenario;
use stewart_model::{ModelError, Plant, PlantOptions};

/// Builds the plant for a scenario (also used by validation to surface model checks early).
pub fn build_plant(scenario: &Scenario) -> Result<Plant, ModelError> {
    let options = PlantOptions {
        screw_friction: scenario.screw_friction,
        driver: scenario.driver,
        backlash: scenario.backlash,
        ..PlantOptions::default()
    };
    Plant::with_options(
        &scenario.params,
        scenario.integrator,
        scenario.plant_step_s,
        scenario.initial_pose,
        scenario.initial_pose_rate,
        options,
    )
}

/// The integrator's name as written in scenarios.
pub fn integrator_name(scenario: &Scenario) -> String {
    serde_json::to_value(scenario.integrator)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_else(|| format!("{:?}", scenario.integrator))
}
